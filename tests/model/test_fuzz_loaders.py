"""Fuzz test of the loaders and of ``vm-studio check`` (reliability issue).

Hypothesis produces

(a) random YAML-ish text (YAML punctuation, tags, anchors, schema keys, hostile numbers, random unicode;
    with or without a VM Studio header),
(b) mutations of the shipped database texts and of clipboard texts (a value replaced by a random
    scalar / list / mapping, a line deleted, duplicated, swapped, re-indented or truncated, a key renamed,
    random unicode inserted, a number rewritten; or one value replaced by an explicitly tagged node such
    as ``!!bool x`` or a plain scalar YAML converts, such as ``2001-13-45``),
(c) random structured documents dumped with ``yaml.safe_dump``, both free-form and as structural
    mutations of the parsed shipped databases (a leaf replaced, a key deleted or added, a list item
    duplicated),

and feeds them to :func:`storage.loads_fiber_db`, :func:`storage.loads_muscle_db` and
:func:`storage.loads_clipboard`; whatever loads goes on to :func:`validation.validate_fiber_db` /
:func:`validation.validate_muscle_db`. The only exception allowed from a loader is
:class:`vm_studio.model.errors.VMFileError`; validation must not raise at all. A last test writes the
text to a file and runs ``vm-studio check`` in-process: exit 0/1 with the summary line, or exit 2 with one
``vm-studio: error:`` line; nothing may escape ``main``.

Size: ``VM_FUZZ_EXAMPLES`` examples in total over the module (default 2,200, about a minute on one
core). By hand, with at least 100,000 examples::

    VM_FUZZ_EXAMPLES=100000 python3 -m pytest tests/model/test_fuzz_loaders.py -q -p no:cacheprovider

(add ``VM_FUZZ_SEED=<n>`` to repeat a run; hypothesis prints the falsifying example and a
``@reproduce_failure`` line on failure). The example database is off, so no ``.hypothesis`` folder is
written into the repository.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil

import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st

from vm_studio.cli import main
from vm_studio.model import schema, storage, validation
from vm_studio.model.errors import VMFileError
from vm_studio.model.fibertypes import FiberTypeDatabase, default_globals
from vm_studio.model.muscles import MuscleDatabase

from .conftest import DATABASES

TOTAL_EXAMPLES = int(os.environ.get("VM_FUZZ_EXAMPLES", "2200"))
FUZZ_SEED = os.environ.get("VM_FUZZ_SEED")

# Shares of the examples per test (sum 1).
SHARES = {
    "yamlish": 0.22,
    "mutated": 0.27,
    "tagged": 0.10,
    "structured": 0.14,
    "structural_mutation": 0.17,
    "check": 0.10,
}


def fuzz_settings(name: str):
    n = max(1, round(TOTAL_EXAMPLES * SHARES[name]))
    decorated = settings(
        max_examples=n,
        deadline=None,
        database=None,
        derandomize=FUZZ_SEED is None,  # the same examples on every run unless VM_FUZZ_SEED is given
        phases=[Phase.explicit, Phase.generate, Phase.shrink],  # no example database, no patch files
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.data_too_large,
            HealthCheck.filter_too_much,
            HealthCheck.large_base_example,
        ],
    )
    if FUZZ_SEED is None:
        return decorated
    return lambda f: seed(int(FUZZ_SEED))(decorated(f))


# ============================================================================ sources
HUMAN_TEXT = (DATABASES / "human.yaml").read_text(encoding="utf-8")
FELINE_TEXT = (DATABASES / "feline.yaml").read_text(encoding="utf-8")
ARM_TEXT = (DATABASES / "human_arm.yaml").read_text(encoding="utf-8")
HINDLIMB_TEXT = (DATABASES / "feline_hindlimb.yaml").read_text(encoding="utf-8")

HUMAN_DB = storage.loads_fiber_db(HUMAN_TEXT)
FELINE_DB = storage.loads_fiber_db(FELINE_TEXT)
_ARM_DB = storage.loads_muscle_db(ARM_TEXT, fiber_db=HUMAN_DB)
_HINDLIMB_DB = storage.loads_muscle_db(HINDLIMB_TEXT, fiber_db=FELINE_DB)


def _small_fiber_text() -> str:
    db = HUMAN_DB.copy()
    del db.types[1:]
    return storage.dumps_fiber_db(db)


def _small_muscle_text() -> str:
    db = _ARM_DB.copy()
    del db.muscles[2:]
    db.comments = ""
    for m in db.muscles:
        m.comments = ""
    return storage.dumps_muscle_db(db)


# (loader kind, text). The small texts keep the structure of the shipped files at a fraction of the
# parse time, so more mutations run per second.
SOURCES: list[tuple[str, str]] = [
    ("fiber", HUMAN_TEXT),
    ("fiber", FELINE_TEXT),
    ("fiber", _small_fiber_text()),
    ("fiber", _small_fiber_text()),
    ("muscle", ARM_TEXT),
    ("muscle", HINDLIMB_TEXT),
    ("muscle", _small_muscle_text()),
    ("muscle", _small_muscle_text()),
    ("clipboard", storage.dumps_fiber_types(HUMAN_DB.types[:2], 2.7)),
    ("clipboard", storage.dumps_muscles(_ARM_DB.muscles[:2])),
]

KEYS = sorted(
    {p.key for p in schema.FIRST_LEVEL + schema.COEFFICIENTS + schema.GLOBALS + schema.MUSCLE_COLUMNS}
    | {
        "format",
        "version",
        "globals",
        "fiber_types",
        "coefficients",
        "comments",
        "muscles",
        "composition",
        "fraction",
        "n_units",
        "method",
        "geometric_g",
        "unit_pcsa",
        "fiber_type_database",
        "recruitment_mode",
        "default_apportion",
        "default_geometric_g",
        "kind",
        "items",
        "sarcomere_length_um",
    }
)
WORDS = [
    "vm-studio-fiber-types",
    "vm-studio-muscles",
    "vm-studio-clipboard",
    "fiber_types",
    "muscles",
    "natural",
    "fes",
    "manual",
    "geometric",
    "equal",
    "default",
    "S",
    "F",
    "SS",
    "human.yaml",
    "feline.yaml",
    "/dev/zero",
    "..",
    "/",
    "human_arm.yaml",
]
HOSTILE_SCALARS = [
    "",
    "~",
    "null",
    ".nan",
    ".NaN",
    ".inf",
    "-.inf",
    "1e308",
    "-1e308",
    "1e-300",
    "5e-324",
    "0",
    "-0",
    "0.0",
    "1e309",
    "9" * 1001,
    "1" * 999,
    "0." + "1" * 1000,
    "0x1F",
    "0o17",
    "0b101",
    "1_000",
    "1:30",
    "true",
    "no",
    "yes",
    "on",
    "'x'",
    '"\\u0000"',
    '"\\x85"',
    "[]",
    "{}",
    "[1, 2]",
    "{a: 1}",
    "&a 1",
    "*a",
    "!!python/object:os.system",
    "!!python/object/apply:os.system ['true']",
    "!!binary aGk=",
    "!!str 1",
    "!!int x",
    "!!float x",
    "!!map [1]",
    "!!set {a, b}",
    "!!omap [a: 1]",
    "!!map [1]",
    "!!seq x",
    "!!map x",
    "2001-13-45",
    "2001-02-30",
    "!foo 1",
    "|\n  text",
    ">\n  folded",
    "2001-12-14",
    "2001-12-14t21:59:43.10-05:00",
    "'",
    '"',
    "[",
    "{",
    "? x",
    "- x",
    "%",
    "@",
    "`",
    "<<: {a: 1}",
    "=",
    "1e",
    "e1",
    ".",
    "-",
    "+1",
    "−1",
    "１２",
    "٣",
    "nan",
    "inf",
    "1e20",
    "1.0e+20",
    "-7.88",
    "27.8",
    "0.8",
    "1.0",
    "5",
    "2",
    "-2",
    "1000000",
    "10001",
    "\t",
    "\x00",
    "\ufeff",
    "\u2028",
    "\x85",
    "\U0001f600",
]
YAML_TOKENS = [
    ": ",
    ":",
    "- ",
    "-",
    "[",
    "]",
    "{",
    "}",
    ", ",
    ",",
    "&a ",
    "*a",
    "! ",
    "!!",
    "!!python/object:os.system ",
    "'",
    '"',
    "\n",
    "\n  ",
    "\n    ",
    "\n- ",
    "  ",
    "#",
    "| ",
    "> ",
    "? ",
    "%YAML 1.1\n",
    "%TAG ! tag:x,2000:\n",
    "---\n",
    "...\n",
    "<<: ",
    "\t",
    "\\",
    "\r\n",
    "\r",
    "\x00",
    "\ufeff",
]
HEADERS = [
    "",
    "format: vm-studio-fiber-types\nversion: 1\n",
    "format: vm-studio-muscles\nversion: 1\nfiber_type_database: human.yaml\n",
    "format: vm-studio-clipboard\nversion: 1\nkind: fiber_types\n",
    "format: vm-studio-clipboard\nversion: 1\nkind: muscles\n",
]

# ============================================================================ strategies
_printable = st.text(alphabet=st.characters(blacklist_categories=("Cc", "Cs")), max_size=8)
_numbers = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.floats(min_value=-1e4, max_value=1e4),
    st.floats(min_value=-2.0, max_value=2.0),
    st.integers(min_value=-(10**6), max_value=10**6),
    st.sampled_from([0, 0.0, -0.0, 1e-300, 5e-324, 1e308, -1e308, 1, -1, 2, -2, 1e20, 0.5, 1e-9, 1.0, 100.0]),
)
_plain_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e6, max_value=1e6),
    st.text(max_size=12),
    st.sampled_from(KEYS + WORDS),
)
_values = st.recursive(
    _plain_scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=5),
        st.dictionaries(
            st.one_of(st.sampled_from(KEYS), st.text(max_size=6), st.integers(-3, 3)), children, max_size=5
        ),
    ),
    max_leaves=25,
)


def _flow(value) -> str:
    """``value`` as one line of flow YAML."""
    text = yaml.safe_dump(value, default_flow_style=True, sort_keys=False, allow_unicode=True, width=10**9)
    return text.replace("\n...\n", "").strip().replace("\n", " ")


YAML_TAGS = [
    "map",
    "seq",
    "str",
    "int",
    "float",
    "bool",
    "null",
    "timestamp",
    "binary",
    "set",
    "omap",
    "pairs",
    "merge",
    "value",
    "yaml",
    "python/object:os.system",
    "python/name:os.system",
    "python/tuple",
    "python/bytes",
]
_tag_nodes = st.one_of(
    st.sampled_from(
        ["x", "ab", "", "1", "1.5", "[1]", "[]", "{a: 1}", "{}", "[a: 1]", "2001-13-45", "~", "'q'"]
    ),
    _printable,
)
#: An explicit standard tag on any kind of node (``!!map [1]``, ``!!seq x``, ``!!timestamp 2001-99-99``).
_tagged = st.builds(lambda tag, node: f"!!{tag} {node}", st.sampled_from(YAML_TAGS), _tag_nodes)
#: Plain scalars that YAML 1.1's implicit resolvers turn into dates, times, ints and floats.
_implicit = st.one_of(
    st.from_regex(r"\A[0-9]{4}-[0-9]{1,2}-[0-9]{1,2}\Z"),
    st.from_regex(
        r"\A[0-9]{4}-[0-9]{1,2}-[0-9]{1,2}([Tt]|[ \t]+)[0-9]{1,2}:[0-9]{2}:[0-9]{2}(\.[0-9]*)?"
        r"(([ \t]*)Z|[-+][0-9]{1,2}(:[0-9]{2})?)?\Z"
    ),
    st.from_regex(r"\A[-+]?[1-9][0-9_]*(:[0-5]?[0-9])+(\.[0-9_]*)?\Z"),
    st.from_regex(r"\A[-+]?(0b[0-1_]+|0[0-7_]+|0x[0-9a-fA-F_]+|[0-9][0-9_]*)\Z"),
    st.from_regex(r"\A[-+]?([0-9][0-9_]*)?\.[0-9.]*([eE][-+][0-9]+)?\Z"),
)


def _mix(*weighted):
    """One of the strategies, chosen with the given integer weights (st.one_of flattens nested one_of
    branches and does not draw them evenly, so a rare branch could almost never run)."""
    choices = [strategy for weight, strategy in weighted for _ in range(weight)]
    return st.integers(0, len(choices) - 1).flatmap(lambda i: choices[i])


_fragments = _mix(
    (2, _tagged),
    (2, _implicit),
    (3, st.sampled_from(HOSTILE_SCALARS)),
    (3, _values.map(_flow)),
    (1, st.text(max_size=20)),
    (1, st.floats(allow_nan=False).map(repr)),
    (1, st.integers(min_value=-(10**30), max_value=10**30).map(str)),
)


@st.composite
def yamlish_text(draw) -> str:
    """(a) Random YAML-ish text, sometimes behind a VM Studio header."""
    parts = [draw(st.sampled_from(HEADERS))]
    for _ in range(draw(st.integers(0, 40))):
        parts.append(
            draw(
                st.one_of(
                    st.sampled_from(YAML_TOKENS),
                    st.sampled_from(KEYS).map(lambda k: k + ": "),
                    st.sampled_from(WORDS),
                    st.sampled_from(HOSTILE_SCALARS),
                    _numbers.map(repr),
                    _printable,
                    _printable,
                    st.text(max_size=3),  # anything, control characters included
                )
            )
        )
    return "".join(parts)


_LINE_VALUE = re.compile(r"^(\s*(?:- )?[^\s:#][^:#]*:)[ ]*(.*)$")
_NUMBER = re.compile(r"-?\d+(?:\.\d*)?(?:e[-+]?\d+)?")


@st.composite
def mutated_text(draw) -> tuple[str, str]:
    """(b) A shipped or clipboard text with 1-4 random edits."""
    kind, text = draw(st.sampled_from(SOURCES))
    lines = text.split("\n")
    for _ in range(draw(st.integers(1, 4))):
        if not lines:
            lines = [""]
        op = draw(
            st.sampled_from(
                [
                    "value",
                    "value",
                    "number",
                    "number",
                    "number",
                    "delete",
                    "duplicate",
                    "swap",
                    "unicode",
                    "key",
                    "indent",
                    "truncate",
                ]
            )
        )
        i = draw(st.integers(0, len(lines) - 1))
        line = lines[i]
        if op == "value":
            m = _LINE_VALUE.match(line)
            if m:
                lines[i] = f"{m.group(1)} {draw(_fragments)}"
        elif op == "number":
            numbers = list(_NUMBER.finditer(line))
            if numbers:
                m = numbers[draw(st.integers(0, len(numbers) - 1))]
                new = draw(
                    st.one_of(_numbers.map(repr), _numbers.map(repr), st.sampled_from(HOSTILE_SCALARS))
                )
                lines[i] = line[: m.start()] + new + line[m.end() :]
        elif op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, line)
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "unicode":
            col = draw(st.integers(0, len(line)))
            lines[i] = line[:col] + draw(st.text(min_size=1, max_size=8)) + line[col:]
        elif op == "key":
            m = _LINE_VALUE.match(line)
            if m:
                indent = re.match(r"\s*(?:- )?", line).group(0)
                new_key = draw(st.one_of(st.sampled_from(KEYS), st.text(min_size=1, max_size=8)))
                lines[i] = f"{indent}{new_key}: {m.group(2)}"
        elif op == "indent":
            lines[i] = (
                draw(st.sampled_from(["  ", "    ", "\t", ""])) + line.lstrip(" ")
                if draw(st.booleans())
                else line[2:]
            )
        else:  # truncate
            lines = lines[:i]
            if lines and draw(st.booleans()):
                lines[-1] = lines[-1][: draw(st.integers(0, len(lines[-1])))]
    return kind, "\n".join(lines)


_mostly_numbers = st.integers(0, 199).flatmap(
    lambda i: _values if i == 0 else _numbers
)  # 1 in 200 not a number
_type_names = st.one_of(st.sampled_from(["S", "F", "SS", "", " ", "X"]), _printable)


@st.composite
def _shaped(draw, keys, value_strategy, drop: int = 300):
    """A mapping of ``keys`` (each left out with probability 1/``drop``), sometimes with an extra key."""
    d = {k: draw(value_strategy(k)) for k in keys if draw(st.integers(0, drop - 1))}
    if not draw(st.integers(0, 49)):
        d[draw(st.one_of(st.sampled_from(KEYS), _printable))] = draw(_values)
    return d


def _first_level_value(key):
    if key == "name":
        return _type_names
    if key == "comments":
        return st.one_of(_printable, st.none())
    if key == "rank":
        return st.one_of(st.integers(-3, 10), st.integers(-(10**7), 10**7), _mostly_numbers)
    return _mostly_numbers


_fiber_type = _shaped(
    (*[k for k in schema.FIRST_LEVEL.keys], "coefficients"),
    lambda k: (
        _shaped(schema.COEFFICIENTS.keys, lambda _: _mostly_numbers)
        if k == "coefficients"
        else _first_level_value(k)
    ),
)
_shaped_fiber_body = _shaped(
    ("comments", "globals", "fiber_types"),
    lambda k: {
        "comments": st.one_of(_printable, st.none()),
        "globals": _shaped(schema.GLOBALS.keys, lambda _: _mostly_numbers),
        "fiber_types": st.lists(_fiber_type, max_size=4),
    }[k],
)
_composition_entry = _shaped(
    ("fraction", "n_units", "method", "geometric_g", "unit_pcsa"),
    lambda k: {
        "fraction": _mostly_numbers,
        "n_units": st.one_of(st.integers(0, 12), st.integers(0, 12), st.integers(-2, 20000), _mostly_numbers),
        "method": st.sampled_from(["default", "geometric", "equal", "manual", "other", ""]),
        "geometric_g": _mostly_numbers,
        "unit_pcsa": st.lists(_mostly_numbers, max_size=8),
    }[k],
    drop=3,
)
_muscle = _shaped(
    (*schema.MUSCLE_COLUMNS.keys, "comments", "composition"),
    lambda k: {
        "name": _type_names,
        "comments": st.one_of(_printable, st.none()),
        "composition": st.dictionaries(_type_names, _composition_entry, max_size=4),
    }.get(k, _mostly_numbers),
)
_shaped_muscle_body = _shaped(
    (
        "fiber_type_database",
        "recruitment_mode",
        "default_apportion",
        "default_geometric_g",
        "comments",
        "muscles",
    ),
    lambda k: {
        "fiber_type_database": st.sampled_from(
            ["human.yaml", "feline.yaml", "missing.yaml", "/dev/zero", ".", ""]
        ),
        "recruitment_mode": st.sampled_from(
            ["natural", "natural", "natural_no_leff", "natural_continuous", "intramuscular", "fes", "magic"]
        ),
        "default_apportion": st.sampled_from(["default", "geometric", "equal", "manual"]),
        "default_geometric_g": _mostly_numbers,
        "comments": st.one_of(_printable, st.none()),
        "muscles": st.lists(_muscle, max_size=4),
    }[k],
    drop=12,
)
_shaped_clipboard = st.one_of(
    st.fixed_dictionaries({"kind": st.just("fiber_types"), "items": st.lists(_fiber_type, max_size=3)}),
    st.fixed_dictionaries({"kind": st.just("muscles"), "items": st.lists(_muscle, max_size=3)}),
    st.fixed_dictionaries(
        {
            "kind": st.just("fiber_types"),
            "sarcomere_length_um": _mostly_numbers,
            "items": st.lists(_fiber_type, max_size=3),
        }
    ),
)


@st.composite
def tagged_text(draw) -> tuple[str, str]:
    """(b) A shipped or clipboard text with one value replaced by an explicitly tagged node or a plain
    scalar that YAML's implicit resolvers convert (date, time, sexagesimal or based number); the rest
    of the text stays well-formed, so the YAML constructors themselves are exercised."""
    kind, text = draw(st.sampled_from(SOURCES))
    lines = text.split("\n")
    candidates = [
        i for i, line in enumerate(lines) if _LINE_VALUE.match(line) and not line.lstrip().startswith("#")
    ]
    i = candidates[draw(st.integers(0, len(candidates) - 1))]
    m = _LINE_VALUE.match(lines[i])
    lines[i] = f"{m.group(1)} {draw(_mix((7, _tagged), (3, _implicit)))}"
    return kind, "\n".join(lines)


@st.composite
def structured_document(draw) -> tuple[str, str]:
    """(c) A random document under a random VM Studio header, dumped with yaml.safe_dump."""
    kind = draw(st.sampled_from(["fiber", "muscle", "clipboard"]))
    fmt = {
        "fiber": storage.FIBER_FORMAT,
        "muscle": storage.MUSCLE_FORMAT,
        "clipboard": storage.CLIPBOARD_FORMAT,
    }
    doc = {
        "format": fmt[kind] if draw(st.integers(0, 9)) else draw(_plain_scalars),
        "version": 1
        if draw(st.integers(0, 9))
        else draw(st.sampled_from([0, 2, "1", 1.0, 1.5, None, True, 10**30])),
    }
    if draw(st.integers(0, 3)):
        doc.update(
            draw(
                {"fiber": _shaped_fiber_body, "muscle": _shaped_muscle_body, "clipboard": _shaped_clipboard}[
                    kind
                ]
            )
        )
    else:
        doc.update(draw(st.dictionaries(st.sampled_from(KEYS), _values, max_size=6)))
    return kind, yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


_PARSED_SOURCES = [(kind, yaml.safe_load(text)) for kind, text in SOURCES]


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for j, v in enumerate(node):
            yield from _paths(v, (*prefix, j))


def _copy(node):
    if isinstance(node, dict):
        return {k: _copy(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy(v) for v in node]
    return node


@st.composite
def structurally_mutated_document(draw) -> tuple[str, str]:
    """(c) A parsed shipped document with 1-4 structural edits, dumped with yaml.safe_dump."""
    kind, parsed = draw(st.sampled_from(_PARSED_SOURCES))
    doc = _copy(parsed)
    for _ in range(draw(st.integers(1, 4))):
        paths = [p for p in list(_paths(doc))[1:] if p not in (("format",), ("version",))]
        if not draw(st.integers(0, 9)):
            paths += [("format",), ("version",)]
        if not paths:
            break
        path = paths[draw(st.integers(0, len(paths) - 1))]
        parent = doc
        for step in path[:-1]:
            parent = parent[step]
        last = path[-1]
        op = draw(st.sampled_from(["replace", "replace", "delete", "add", "duplicate"]))
        if op == "replace":
            leaf = parent[last]
            if isinstance(leaf, int | float) and not isinstance(leaf, bool) and draw(st.integers(0, 9)) < 7:
                parent[last] = draw(_numbers)
            elif isinstance(leaf, str) and draw(st.booleans()):
                parent[last] = draw(st.one_of(st.sampled_from(WORDS + KEYS), _printable))
            else:
                parent[last] = draw(_values)
        elif op == "delete":
            del parent[last]
        elif op == "add":
            target = parent[last]
            if isinstance(target, dict):
                target[draw(st.one_of(st.sampled_from(KEYS), st.text(max_size=6)))] = draw(_values)
            elif isinstance(target, list):
                target.insert(draw(st.integers(0, len(target))), draw(_values))
            else:
                parent[last] = [target, draw(_values)]
        else:
            if isinstance(parent, list):
                parent.insert(last, _copy(parent[last]))
            else:
                parent[draw(st.sampled_from(KEYS))] = _copy(parent[last])
    return kind, yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


# ============================================================================ the oracle
def _check_issues(issues) -> None:
    assert isinstance(issues, list)
    for issue in issues:
        assert issue.severity in ("error", "warning"), issue
        assert isinstance(issue.message, str) and issue.message
        assert isinstance(issue.location, dict)


def load_and_validate(kind: str, text: str) -> None:
    """Feed ``text`` to the loader of ``kind``; VMFileError is the only allowed failure. What loads is
    validated, which must not raise at all."""
    try:
        if kind == "fiber":
            db = storage.loads_fiber_db(text)
        elif kind == "muscle":
            db = storage.loads_muscle_db(text, fiber_db=HUMAN_DB.copy())
        elif kind == "muscle_file":  # fiber_type_database resolved next to the shipped files (read only)
            db = storage.loads_muscle_db(text, DATABASES / "fuzz.yaml")
        else:
            db = storage.loads_clipboard(text, fiber_db=HUMAN_DB)
    except VMFileError as exc:
        assert isinstance(exc.message, str) and exc.message
        return
    if isinstance(db, FiberTypeDatabase):
        _check_issues(validation.validate_fiber_db(db))
    elif isinstance(db, MuscleDatabase):
        _check_issues(validation.validate_fiber_db(db.fiber_db))
        _check_issues(validation.validate_muscle_db(db))
    elif db.kind == "fiber_types":
        _check_issues(validation.validate_fiber_db(FiberTypeDatabase(default_globals(), db.items)))
    else:
        pasted = MuscleDatabase(HUMAN_DB.copy(), "human.yaml", db.items)
        _check_issues(validation.validate_muscle_db(pasted))


ALL_KINDS = ("fiber", "muscle", "clipboard")


# ============================================================================ tests
@fuzz_settings("yamlish")
@given(yamlish_text())
def test_fuzz_yamlish_text(text):
    for kind in ALL_KINDS:
        load_and_validate(kind, text)


@fuzz_settings("mutated")
@given(mutated_text(), st.booleans())
def test_fuzz_mutated_shipped_texts(kind_text, from_file):
    kind, text = kind_text
    if kind == "muscle" and from_file:
        kind = "muscle_file"
    load_and_validate(kind, text)


@fuzz_settings("tagged")
@given(tagged_text())
def test_fuzz_tagged_and_implicit_values(kind_text):
    load_and_validate(*kind_text)


@fuzz_settings("structured")
@given(structured_document())
def test_fuzz_structured_documents(kind_text):
    load_and_validate(*kind_text)


@fuzz_settings("structural_mutation")
@given(structurally_mutated_document())
def test_fuzz_structural_mutations_of_shipped_documents(kind_text):
    load_and_validate(*kind_text)


@pytest.fixture(scope="module")
def check_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_check")
    for name in ("human.yaml", "feline.yaml"):
        shutil.copy(DATABASES / name, folder / name)
    return folder


@fuzz_settings("check")
@given(
    _mix(
        (3, mutated_text()),
        (2, tagged_text()),
        (3, structurally_mutated_document()),
        (1, structured_document()),
        (1, yamlish_text().map(lambda t: ("any", t))),
    )
)
def test_fuzz_check_command(check_dir, kind_text):
    """``vm-studio check FILE``: exit 0/1 with the summary line, or 2 with one error line; nothing
    escapes main, and no error is a KeyError or an internal message."""
    _, text = kind_text
    path = check_dir / "db.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["check", str(path)])
    out_text, err_text = out.getvalue(), err.getvalue()
    assert "Traceback" not in out_text + err_text
    if rc in (0, 1):
        assert err_text == ""
        assert re.search(r": \d+ error\(s\), \d+ warning\(s\)\n$", out_text), out_text[-500:]
        errors = [line for line in out_text.splitlines() if line.startswith("error: ")]
        assert (rc == 1) == bool(errors)
    else:
        assert rc == 2, rc
        assert err_text.startswith("vm-studio: error: ") and err_text.count("\n") == 1, err_text[:2000]
        assert not err_text.startswith("vm-studio: error: missing '"), err_text  # a KeyError's text
        assert out_text == ""
    assert sorted(p.name for p in check_dir.iterdir()) == ["db.yaml", "feline.yaml", "human.yaml"]
