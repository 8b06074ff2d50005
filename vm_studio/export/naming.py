"""Safe Python identifiers for exported blocks, derived from muscle names.

A muscle name is free text ("Biceps brachii (long head)", "Flexor ü", "class", "2nd lumbrical").
An exported block needs a module name (the file ``<module>.py`` inside the export folder, imported as
``DIR.<module>``) and a class name inside that module. The rules are deterministic, so a rebuild of the
same database produces the same names and replaces the blocks in place:

module_name
    1. Unicode NFKD normalisation, then combining marks are dropped and the rest is transliterated to
       ASCII where possible ("ü" -> "u", "ß" -> "ss", "æ" -> "ae"); a letter or digit with no ASCII
       form becomes its code point ("日本" -> ``u65e5_u672c``); other characters become separators.
    2. Lower case; every run of characters outside ``[a-z0-9]`` becomes one ``_``; leading and trailing
       ``_`` are removed.
    3. Empty result -> ``"muscle"``; a leading digit gets the prefix ``m_`` ("2nd lumbrical" ->
       ``m_2nd_lumbrical``).
    4. A Python keyword or soft keyword ("class", "match", "type") or a name reserved by the generated
       package (:data:`RESERVED_MODULE_NAMES`) gets a trailing ``_`` ("class" -> ``class_``).

class_name
    The module name's words, each starting with a capital ("biceps_long" -> ``BicepsLong``); a word that
    starts with a digit keeps its underscore (``m_2nd`` -> ``M_2nd``) so different module names never give
    the same class name. A result that is a keyword ("None", "True", "False") or a reserved name gets a
    trailing ``_``.

Two different muscle names can still give the same module name ("Biceps long" and "biceps_long"). That
is a name clash: the exporter refuses with a message naming both muscles (no silent ``_2`` suffixes,
which would depend on row order and break rebuild-by-name). :func:`find_clashes` lists them.
"""

from __future__ import annotations

import keyword
import re
import unicodedata
from collections.abc import Iterable

__all__ = [
    "RESERVED_CLASS_NAMES",
    "RESERVED_MODULE_NAMES",
    "class_name",
    "find_clashes",
    "module_name",
]

#: Module names used by the generated package itself (files and attributes of its ``__init__``).
RESERVED_MODULE_NAMES = frozenset(
    {"__init__", "__main__", "_vm_core", "_vm_cli", "vm_studio_manifest", "blocks", "get_block"}
)

#: Names defined at module level in every generated block module (a class may not shadow them).
RESERVED_CLASS_NAMES = frozenset({"PARAMETERS", "MUSCLE_NAME", "MODULE_NAME", "main"})

# Letters NFKD does not decompose into ASCII plus combining marks.
_SPECIAL_ASCII = {
    "ß": "ss",
    "æ": "ae",
    "Æ": "AE",
    "œ": "oe",
    "Œ": "OE",
    "ø": "o",
    "Ø": "O",
    "đ": "d",
    "Đ": "D",
    "ł": "l",
    "Ł": "L",
    "þ": "th",
    "Þ": "TH",
    "ð": "d",
    "Ð": "D",
    "ı": "i",
}

_NON_IDENT = re.compile(r"[^a-z0-9]+")


def _is_keyword(name: str) -> bool:
    return keyword.iskeyword(name) or keyword.issoftkeyword(name)


def _to_ascii(text: str) -> str:
    out = []
    for char in unicodedata.normalize("NFKD", text):
        if unicodedata.combining(char):
            continue
        char = _SPECIAL_ASCII.get(char, char)
        if char.isascii():
            out.append(char)
        elif char.isalnum():  # a letter or digit with no ASCII form: keep it, as its code point
            out.append(f" u{ord(char):04x} ")
        else:
            out.append(" ")
    return "".join(out)


def module_name(muscle_name: str) -> str:
    """Safe, deterministic Python module name for a muscle name (rules in the module docstring).

    Parameters
    ----------
    muscle_name : str
        The muscle's name as entered in the muscle database (any text).

    Returns
    -------
    str
        A lower-case identifier that is not a keyword and not a reserved name, e.g.
        ``"Biceps brachii (long)"`` -> ``"biceps_brachii_long"``.
    """
    name = _NON_IDENT.sub("_", _to_ascii(str(muscle_name)).lower()).strip("_")
    if not name:
        name = "muscle"
    if name[0].isdigit():
        name = "m_" + name
    if _is_keyword(name) or name in RESERVED_MODULE_NAMES:
        name += "_"
    return name


def class_name(muscle_name: str) -> str:
    """Safe Python class name for a muscle name, derived from :func:`module_name`.

    Examples: ``"biceps long"`` -> ``"BicepsLong"``, ``"2nd lumbrical"`` -> ``"M_2ndLumbrical"``,
    ``"None"`` -> ``"None_"``.
    """
    words = [w for w in module_name(muscle_name).split("_") if w]
    parts: list[str] = []
    for word in words:
        if word[0].isdigit():
            parts.append("_" + word)
        else:
            parts.append(word[0].upper() + word[1:])
    name = "".join(parts).lstrip("_") or "Muscle"
    if name[0].isdigit():  # pragma: no cover - module_name never starts with a digit
        name = "M" + name
    if _is_keyword(name) or name in RESERVED_CLASS_NAMES:
        name += "_"
    return name


def find_clashes(muscle_names: Iterable[str]) -> dict[str, list[str]]:
    """Module names shared by more than one muscle: ``{module_name: [muscle names, in order]}``.

    Identical muscle names count as a clash too (two rows with the same name cannot both be exported).
    """
    seen: dict[str, list[str]] = {}
    for name in muscle_names:
        seen.setdefault(module_name(name), []).append(name)
    return {mod: names for mod, names in seen.items() if len(names) > 1}
