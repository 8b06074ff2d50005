"""Messages, reasons, notes and descriptions that reach users carry no citations of internal documents.

The spec (docs/spec/vm-model.md) is cited in docstrings and comments; a text a user reads (an error, a
validation message, a scaling rule's undo text, an FMU variable's description, a fit dialog's note)
says what it means on its own. Every string literal of the packages whose texts reach users is read
(docstrings and bare string statements excepted) and none may cite "spec N", "dev-contracts" or a
"Decisions" item.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "vm_studio"
CITATION = re.compile(r"spec(?:ification)?\s*\d|dev-contracts|Decisions?\s*\d", re.IGNORECASE)
#: Files whose string literals are code documentation, not user texts: the kernel's column table (the
#: developers' description of each array column) and the docstrings written into exported modules.
CODE_DOCS = {"core/kernel/layout.py", "export/templates.py"}
FILES = sorted(
    p
    for folder in ("model", "study", "core", "export", "osim")
    for p in (PACKAGE / folder).rglob("*.py")
    if p.relative_to(PACKAGE).as_posix() not in CODE_DOCS
) + [PACKAGE / "cli.py"]


def _user_strings(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every string literal that is not a docstring or a bare string statement; an
    f-string's parts are joined, its replacement fields written as "0" (so ``f"spec {n}"`` reads as
    "spec 0")."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    statements = {
        id(node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)  # docstrings too
    }
    statements |= {id(v) for node in ast.walk(tree) if isinstance(node, ast.JoinedStr) for v in node.values}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr):
            text = "".join(v.value if isinstance(v, ast.Constant) else "0" for v in node.values)
            found.append((node.lineno, text))
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in statements:
            found.append((node.lineno, node.value))
    return found


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_no_user_text_cites_an_internal_document(path):
    cited = [f"line {line}: {text[:100]!r}" for line, text in _user_strings(path) if CITATION.search(text)]
    assert not cited, "\n".join(cited)


def test_the_scan_sees_messages(tmp_path):
    """The check reads plain literals and f-strings, a citation made of a replacement field too (so it
    can fail), and skips docstrings."""
    probe = tmp_path / "probe.py"
    probe.write_text(
        '"""Module (spec 1.1)."""\n'
        'def f(x, p):\n    """Docstring (spec 2.2)."""\n'
        '    raise ValueError(f"bad {x} (spec 3.2)")\n'
        'MESSAGE = "see spec 4.4"\nTIP = f"spec {p.spec}"\n'
    )
    cited = [text for _line, text in _user_strings(probe) if CITATION.search(text)]
    assert len(cited) == 3, cited
