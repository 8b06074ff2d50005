"""Fibre-type compositions for the OpenSim importer, read from a CSV file (docs/opensim.md).

Format (UTF-8, comma-separated, one fibre type of one muscle per line)::

    muscle,type,fraction[,n_units]
    TRIlong,S,0.35
    TRIlong,F,0.65

``muscle`` is the OpenSim muscle name, ``type`` a fibre type of the fibre-type database, ``fraction`` the
type's fraction of whole-muscle PCSA (0 < x <= 1, spec 3.3), ``n_units`` the number of motor units
(whole number >= 1, default 5). Blank lines and lines starting with ``#`` are ignored. A muscle's
fractions must add up to 1 within the tolerance of spec 3.4 check 3 ([0.99, 1.01]).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

from vm_studio.model.apportion import MAX_UNITS_PER_TYPE
from vm_studio.model.errors import VMFileError
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.validation import TOTAL_FRACTION_RANGE
from vm_studio.osim._opensim import check_regular_file
from vm_studio.osim.mapping import DEFAULT_UNITS_PER_TYPE, CompositionEntry

MAX_CSV_BYTES = 1024 * 1024
HEADERS = (("muscle", "type", "fraction"), ("muscle", "type", "fraction", "n_units"))
EXPECTED_HEADER = "the header muscle,type,fraction (optionally ,n_units)"


@dataclass
class MuscleComposition:
    """The composition of one muscle read from the CSV and the lines it came from (1-based)."""

    entries: list[CompositionEntry]
    lines: list[int]

    def origin(self, path: Path) -> str:
        where = (
            f"line {self.lines[0]}" if len(self.lines) == 1 else f"lines {', '.join(map(str, self.lines))}"
        )
        return f"from {path.name} {where}"


def _number(text: str, path: Path, line: int, field: str, expected: str) -> float:
    try:
        value = float(text) if len(text) <= 40 else math.nan
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise VMFileError(f"{field} {text[:40]!r} is not a finite number", path, line, field, expected)
    return value


def read_composition_csv(path: str | Path, fiber_db: FiberTypeDatabase) -> dict[str, MuscleComposition]:
    """Compositions by muscle name, in file order.

    Raises
    ------
    VMFileError
        Naming the file, the line, the field and what was expected: a missing or oversized file, a wrong
        header or column count, an unknown fibre type, a fraction outside (0, 1], a bad number of units,
        a type given twice for one muscle, or fractions of a muscle not adding up to 1.
    """
    p = check_regular_file(path, "a CSV file muscle,type,fraction[,n_units]")
    if p.stat().st_size > MAX_CSV_BYTES:
        raise VMFileError(f"larger than {MAX_CSV_BYTES // 1024} kB", p, expected="a small CSV file")
    try:
        text = p.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise VMFileError(
            f"not UTF-8 text ({exc.reason} at byte {exc.start})", p, expected="a UTF-8 CSV file"
        ) from None
    except OSError as exc:
        raise VMFileError(f"cannot read the file: {exc.strerror or exc}", p) from None
    types = [ft.name for ft in fiber_db.types if ft.name]
    header: tuple[str, ...] | None = None
    out: dict[str, MuscleComposition] = {}
    seen: dict[tuple[str, str], int] = {}
    for line, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        cells = [c.strip() for c in row]
        if not cells or all(not c for c in cells) or cells[0].startswith("#"):
            continue
        if header is None:
            header = tuple(c.lower() for c in cells)
            if header not in HEADERS:
                raise VMFileError(
                    f"unexpected header {','.join(cells)[:80]!r}", p, line, "header", EXPECTED_HEADER
                )
            continue
        if len(cells) != len(header):
            raise VMFileError(
                f"{len(cells)} fields, the header has {len(header)}", p, line, expected=",".join(header)
            )
        muscle, type_name, fraction_text = cells[0], cells[1], cells[2]
        if not muscle:
            raise VMFileError("empty muscle name", p, line, "muscle", "an OpenSim muscle name")
        if type_name not in types:
            raise VMFileError(
                f"fibre type {type_name[:40]!r} is not in the fibre-type database",
                p,
                line,
                "type",
                f"one of {', '.join(types)}",
            )
        fraction = _number(fraction_text, p, line, "fraction", "a number in (0, 1]")
        if not 0.0 < fraction <= 1.0:
            raise VMFileError(
                f"fraction {fraction:g} outside (0, 1]",
                p,
                line,
                "fraction",
                "a fraction of whole-muscle PCSA in (0, 1]",
            )
        n_units = DEFAULT_UNITS_PER_TYPE
        if len(cells) == 4:
            expected = f"a whole number from 1 to {MAX_UNITS_PER_TYPE}"
            n_value = _number(cells[3], p, line, "n_units", expected)
            if n_value != int(n_value) or not 1 <= n_value <= MAX_UNITS_PER_TYPE:
                raise VMFileError(f"n_units {cells[3][:40]!r} is not allowed", p, line, "n_units", expected)
            n_units = int(n_value)
        key = (muscle, type_name)
        if key in seen:
            raise VMFileError(
                f"fibre type {type_name!r} of muscle {muscle!r} is already given on line {seen[key]}",
                p,
                line,
                "type",
                "each fibre type once per muscle",
            )
        seen[key] = line
        entry = out.setdefault(muscle, MuscleComposition([], []))
        entry.entries.append(CompositionEntry(type_name, fraction, n_units))
        entry.lines.append(line)
    if header is None:
        raise VMFileError("no header and no rows", p, expected=EXPECTED_HEADER)
    lo, hi = TOTAL_FRACTION_RANGE
    for muscle, entry in out.items():
        total = math.fsum(e.fraction for e in entry.entries)
        if not lo <= total <= hi:
            raise VMFileError(
                f"the fractions of muscle {muscle!r} add up to {total:g}",
                p,
                entry.lines[0],
                "fraction",
                f"fractions of one muscle adding up to 1 (within [{lo:g}, {hi:g}])",
            )
    return out
