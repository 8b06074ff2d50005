"""Text shown to users: free of references to the project's internal documents.

Descriptions, reasons and messages come from the domain (schema, validation, commands), whose
docstring-style citations ("spec 2.1", "see spec 7.2") point at a document users do not have.
:func:`for_users` removes those citations wherever such text reaches a widget.
"""

from __future__ import annotations

import re

_SECTION = r"(?:spec(?:ification)?|dev-contracts|Decisions?)\s*[0-9][0-9.]*(?:\s*item\s*[0-9]+)?"
_SECTIONS = rf"{_SECTION}(?:\s*(?:,|and|;)\s*(?:{_SECTION}|[0-9][0-9.]*))*"
#: "(spec 3.2)", "(see spec 7.2)", "(spec 3.4 check 2)": a parenthesis that opens with a citation goes.
_PARENTHESIS = re.compile(rf"\s*\((?:see\s+)?{_SECTIONS}[^()]*\)", re.IGNORECASE)
#: ", spec 5.3", ", see spec 7.2", " of spec 2.1", " spec 2.1": the citation goes, the sentence stays.
_INLINE = re.compile(rf"(?:[,;]|\s+of)?\s*(?:see\s+)?{_SECTIONS}", re.IGNORECASE)
_SPACES = re.compile(r"[ \t]{2,}")
_EMPTY_PARENTHESIS = re.compile(r"\s*\(\s*\)")


def for_users(text: str) -> str:
    """``text`` without citations of internal documents (section numbers of the project spec)."""
    if not text or not isinstance(text, str):
        return text
    cleaned = _PARENTHESIS.sub("", text)
    cleaned = _INLINE.sub("", cleaned)
    cleaned = _EMPTY_PARENTHESIS.sub("", cleaned)
    cleaned = _SPACES.sub(" ", cleaned)
    return re.sub(r"\s+([,.;:)])", r"\1", cleaned).strip(" ")


__all__ = ["for_users"]
