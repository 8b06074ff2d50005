"""The documentation's parameter tables, generated from the schema (:mod:`vm_studio.model.schema`).

Every table of parameters in the help page ``resources/help/parameters.md`` and in
``docs/file-formats.md`` is written by this module between two marker comments; the prose around the
markers is hand-written and never touched::

    <!-- BEGIN GENERATED: fiber-type-coefficients-fl (python -m vm_studio.model.param_docs --write) -->
    | Key | Symbol | Unit | ...
    <!-- END GENERATED: fiber-type-coefficients-fl -->

Regenerate after editing the schema (or the shipped human database, whose S and F values the help
quotes)::

    python -m vm_studio.model.param_docs --write    # rewrite the tables in place
    python -m vm_studio.model.param_docs --check    # exit status 1 and the stale tables' names

A block is named for a schema group, optionally narrowed to one element (:data:`BLOCKS`):
``fiber-type-first-level``, ``fiber-type-coefficients-<element>`` (``fl``, ``fv``, ``af``, ``l-eff``,
``sag``, ``yield``, ``rise-fall``, ``energy``), ``fiber-type-globals`` or
``fiber-type-globals-<element>`` (``general``, ``fpe1``, ``fpe2``, ``fse``), ``muscle-columns`` and
``derived-columns``. Each document has one style (:data:`DOCUMENTS`): ``help`` (five columns that fit
the help window: parameter with its unit as in the sheets' headers, key, default, valid range, meaning
closed by the shipped human values; no specification citations) or ``reference`` (key, symbol, unit,
default, valid range, description with its spec sections).
The help page's "valid ranges" section, written by :func:`vm_studio.model.schema.bounds_markdown`, is
refreshed by the same command.

Guarantees: the tables' keys, symbols, units, defaults, bounds and descriptions are the schema's,
formatted by the schema's own formatters (:attr:`Param.header`, :meth:`Param.bounds_text`,
:func:`schema.format_number`), so the help, the file reference, :meth:`Param.tooltip` and the
validation messages state the same ranges; every cell is escaped for
Markdown tables (a ``|`` in a description cannot split a cell). ``tests/model/test_param_docs.py``
fails when a document's table differs from what this module generates, or when a schema parameter,
a core parameter or a documented parameter is missing from one of the others.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from vm_studio.model import schema
from vm_studio.model.schema import Param

__all__ = [
    "BLOCKS",
    "DOCUMENTS",
    "EXAMPLE_DATABASE",
    "EXAMPLE_TYPES",
    "REPOSITORY",
    "Block",
    "begin_marker",
    "block_names",
    "end_marker",
    "escape_cell",
    "human_examples",
    "main",
    "regenerate",
    "render_block",
    "stale_blocks",
    "table_markdown",
    "write_documents",
]

#: The checkout holding ``resources/`` and ``docs/`` (this file is ``vm_studio/model/param_docs.py``).
REPOSITORY = Path(__file__).resolve().parents[2]

#: Documents with generated parameter tables (relative to :data:`REPOSITORY`) and their style.
DOCUMENTS: dict[str, str] = {
    "resources/help/parameters.md": "help",
    "docs/file-formats.md": "reference",
}

#: The fibre types of the shipped human database whose values close the help's meanings.
EXAMPLE_TYPES = ("S", "F")
#: The shipped database those values come from (in :func:`vm_studio.data.databases_dir`).
EXAMPLE_DATABASE = "human.yaml"

_BEGIN = re.compile(r"<!-- BEGIN GENERATED: ([a-z0-9-]+)[^>]*-->")
_COMMAND = "python -m vm_studio.model.param_docs --write"


@dataclass(frozen=True)
class Block:
    """One generated table: the schema rows of ``group`` (and ``element``, if not empty)."""

    name: str
    group: str
    element: str = ""

    @property
    def params(self) -> tuple[Param, ...]:
        """The block's schema rows, in schema (sheet) order."""
        rows = _GROUP_ROWS[self.group]
        return tuple(p for p in rows if not self.element or p.element == self.element)


_GROUP_ROWS: dict[str, tuple[Param, ...]] = {
    "first_level": schema.FIRST_LEVEL,
    "coefficient": schema.COEFFICIENTS,
    "global": schema.GLOBALS,
    "muscle": schema.MUSCLE_COLUMNS,
    "derived": schema.DERIVED_COLUMNS,
}


def _slug(element: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", element.lower()).strip("-")


def _blocks() -> dict[str, Block]:
    blocks = [
        Block("fiber-type-first-level", "first_level"),
        Block("fiber-type-coefficients", "coefficient"),
        *(Block(f"fiber-type-coefficients-{_slug(e)}", "coefficient", e) for e in schema.ELEMENTS),
        Block("fiber-type-globals", "global"),
        *(
            Block(f"fiber-type-globals-{_slug(e)}", "global", e)
            for e in dict.fromkeys(p.element for p in schema.GLOBALS)
        ),
        Block("muscle-columns", "muscle"),
        Block("derived-columns", "derived"),
    ]
    return {b.name: b for b in blocks}


#: Every block a document may hold, by name.
BLOCKS: dict[str, Block] = _blocks()


def begin_marker(name: str) -> str:
    """The comment opening block ``name`` (it names the command that rewrites the block)."""
    return f"<!-- BEGIN GENERATED: {name} ({_COMMAND}) -->"


def end_marker(name: str) -> str:
    """The comment closing block ``name``."""
    return f"<!-- END GENERATED: {name} -->"


def escape_cell(text: str) -> str:
    """``text`` as one Markdown table cell: backslashes, pipes, asterisks, backticks and ``<`` are
    escaped, line breaks become spaces, and an empty cell is ``-``."""
    text = " ".join(text.split())
    for char in ("\\", "|", "*", "`", "<"):
        text = text.replace(char, "\\" + char)
    return text or "-"


def _number(value: float | int | str) -> str:
    if isinstance(value, str):
        return '""' if value == "" else value
    return schema.format_number(value)


def _default(p: Param) -> str:
    if p.group == "derived":
        return "-"  # computed, never stored
    return _number(p.default)


def _unit(p: Param) -> str:
    return p.unit or "-"


def _valid(p: Param) -> str:
    # the interval alone ("[0.1, 1000]"): the column says what it is, the Unit column its unit
    return p.bounds_text().removeprefix("in ") or "-"


@dataclass(frozen=True)
class _Column:
    title: str
    cell: Callable[[Param], str]
    code: bool = False  # the cell is a code span (already Markdown; not escaped)


def _columns(block: Block, style: str, examples: Mapping[str, str]) -> list[_Column]:
    key = _Column("Key", lambda p: f"`{p.key}`", code=True)
    if style == "reference":
        return [
            key,
            _Column("Symbol", lambda p: p.symbol),
            _Column("Unit", _unit),
            _Column("Default", _default),
            _Column("Valid", _valid),
            _Column("Description (spec)", lambda p: f"{p.description} ({p.spec})"),
        ]
    # help: five columns fit the help window; the unit goes with the symbol as in the sheets' headers,
    # the shipped human values close the meaning, and the specification is never cited
    label = "human" if block.group == "global" else "human " + " / ".join(EXAMPLE_TYPES)
    quoted = examples if block.group in ("first_level", "coefficient", "global") else {}

    def meaning(p: Param) -> str:
        example = quoted.get(p.key)
        return f"{p.description} ({label}: {example})" if example else p.description

    return [
        _Column("Parameter", lambda p: p.header),
        key,
        _Column("Default", _default),
        _Column("Valid", _valid),
        _Column("Meaning", meaning),
    ]


def table_markdown(block: Block, style: str, examples: Mapping[str, str] | None = None) -> str:
    """The Markdown table of ``block`` in ``style`` (``help`` or ``reference``), one row per schema row.

    ``examples`` maps keys to the shipped human values the help quotes (default: :func:`human_examples`;
    a key without one gets none).
    """
    if style not in ("help", "reference"):
        raise ValueError(f"unknown style {style!r}: expected 'help' or 'reference'")
    if examples is None:
        examples = human_examples() if style == "help" else {}
    columns = _columns(block, style, examples)
    lines = [
        "| " + " | ".join(c.title for c in columns) + " |",
        "|" + "|".join("---" for _ in columns) + "|",
    ]
    for p in block.params:
        cells = (c.cell(p) if c.code else escape_cell(c.cell(p)) for c in columns)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def human_examples() -> dict[str, str]:
    """The human values the help quotes: for each fibre-type key the values of :data:`EXAMPLE_TYPES` in
    the shipped human database (``"12 / 20"``), for each global its value there."""
    from vm_studio.data import databases_dir
    from vm_studio.model.storage import load_fiber_db

    db = load_fiber_db(databases_dir() / EXAMPLE_DATABASE)
    types = [db.type_by_name(name) for name in EXAMPLE_TYPES]
    cells = {
        key: " / ".join(_number(t[key]) for t in types) for key in schema.FIBER_TYPE_KEYS if key != "comments"
    }
    cells.update({key: _number(db.globals[key]) for key in schema.GLOBAL_NUMERIC_KEYS})
    return cells


def render_block(name: str, style: str, examples: Mapping[str, str] | None = None) -> str:
    """Block ``name`` with its markers: begin marker, blank line, table, blank line, end marker."""
    try:
        block = BLOCKS[name]
    except KeyError:
        raise KeyError(f"unknown generated block {name!r}; known: {', '.join(BLOCKS)}") from None
    return f"{begin_marker(name)}\n\n{table_markdown(block, style, examples)}\n{end_marker(name)}"


def _spans(text: str) -> Iterable[tuple[str, int, int]]:
    """(name, start, end) of each generated block of ``text``, markers included."""
    for match in _BEGIN.finditer(text):
        name = match.group(1)
        close = end_marker(name)
        end = text.find(close, match.end())
        if end < 0:
            raise ValueError(f"generated block {name!r} has no closing {close!r}")
        yield name, match.start(), end + len(close)


def block_names(text: str) -> list[str]:
    """Names of the generated blocks of a document's ``text``, in order."""
    return [name for name, _, _ in _spans(text)]


def regenerate(text: str, style: str, examples: Mapping[str, str] | None = None) -> str:
    """``text`` with every generated block (and the schema's valid-ranges section, if present)
    rewritten from the schema; everything outside the markers is kept byte for byte."""
    if examples is None:
        examples = human_examples() if style == "help" else {}
    pieces, last = [], 0
    for name, start, end in _spans(text):
        pieces += [text[last:start], render_block(name, style, examples)]
        last = end
    text = "".join([*pieces, text[last:]])
    if schema.BOUNDS_BEGIN in text:
        head, rest = text.split(schema.BOUNDS_BEGIN, 1)
        if schema.BOUNDS_END not in rest:
            raise ValueError(f"the valid-ranges section has no closing {schema.BOUNDS_END!r}")
        tail = rest.split(schema.BOUNDS_END, 1)[1]
        text = head + schema.bounds_markdown().rstrip("\n") + tail
    return text


def _ranges_section(text: str) -> str:
    """The schema's valid-ranges section of ``text`` (``""`` if it has none)."""
    if schema.BOUNDS_BEGIN not in text:
        return ""
    return text.split(schema.BOUNDS_BEGIN, 1)[1].split(schema.BOUNDS_END, 1)[0]


def stale_blocks(text: str, style: str, examples: Mapping[str, str] | None = None) -> list[str]:
    """Names of the blocks of ``text`` that differ from what the schema generates (``"valid-ranges"``
    for the schema's ranges section)."""
    if examples is None:
        examples = human_examples() if style == "help" else {}
    fresh = regenerate(text, style, examples)
    current = {name: text[s:e] for name, s, e in _spans(text)}
    stale = [name for name, s, e in _spans(fresh) if current.get(name) != fresh[s:e]]
    if _ranges_section(text) != _ranges_section(fresh):
        stale.append("valid-ranges")
    return stale


def write_documents(root: Path = REPOSITORY, check: bool = False) -> dict[str, list[str]]:
    """Regenerate every document of :data:`DOCUMENTS` under ``root`` (only report with ``check``).

    Returns the stale block names per document (empty lists when all are current).
    """
    examples = human_examples()
    report: dict[str, list[str]] = {}
    for relative, style in DOCUMENTS.items():
        path = root / relative
        text = path.read_text(encoding="utf-8")
        report[relative] = stale_blocks(text, style, examples)
        if not check and report[relative]:
            path.write_text(regenerate(text, style, examples), encoding="utf-8")
    return report


def main(argv: list[str] | None = None) -> int:
    """Command line: ``--write`` rewrites the tables, ``--check`` reports stale ones (exit status 1)."""
    parser = argparse.ArgumentParser(
        prog="python -m vm_studio.model.param_docs",
        description="Rewrite the documentation's parameter tables from the schema.",
    )
    action = parser.add_mutually_exclusive_group(required=True)
    action.add_argument("--write", action="store_true", help="rewrite the generated tables in place")
    action.add_argument("--check", action="store_true", help="list stale tables; exit status 1 if any")
    parser.add_argument("--root", type=Path, default=REPOSITORY, help="the checkout (default: this one)")
    args = parser.parse_args(argv)
    report = write_documents(args.root, check=args.check)
    for relative, stale in report.items():
        if stale:
            verb = "stale" if args.check else "rewritten"
            print(f"{relative}: {verb}: {', '.join(stale)}")
    return 1 if args.check and any(report.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
