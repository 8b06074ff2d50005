"""The repository carries the project spec that docstrings cite ("spec 5.3"): docs/spec/vm-model.md has
every section the code cites."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SPEC = REPO / "docs" / "spec" / "vm-model.md"


def test_every_cited_spec_section_exists_in_the_copy():
    headings = set()
    for line in SPEC.read_text(encoding="utf-8").splitlines():
        m = re.match(r"#+\s+(\d+(?:\.\d+)*)[.\s]", line)
        if m:
            headings.add(m.group(1))
    assert {"1", "2", "5"} <= {h.split(".")[0] for h in headings}
    cited = set()
    for path in (REPO / "vm_studio").rglob("*.py"):
        for m in re.finditer(r"\bspec (\d+(?:\.\d+)?)", path.read_text(encoding="utf-8")):
            cited.add(m.group(1))
    missing = sorted(c for c in cited if c not in headings and c.split(".")[0] not in headings)
    assert not missing, missing
