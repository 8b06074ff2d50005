"""Export muscles as a self-contained Python block package, and rebuild one in place.

``export_blocks`` writes a new package folder ``DIR``; ``update_export`` rebuilds an existing one.
The generated package (see :mod:`vm_studio.export.templates`)::

    DIR/__init__.py               BLOCKS (muscle name -> module, class), get_block(name)
    DIR/_vm_core/                 verbatim copy of vm_studio/core (content hash in the manifest)
    DIR/_vm_cli.py                the block command line (export/block_cli.py, importing _vm_core.signals)
    DIR/<module>.py               one per muscle: PARAMETERS literal, block class, main()
    DIR/vm_studio_manifest.json   versions, hashes, sources, per-block numbers, warnings
    DIR/README.md                 usage

Safety rules:

- Everything is computed and checked before anything is written: validation (errors refuse unless
  ``force``), compilation, exact round trip of every parameter literal, names and clashes, the
  output folder. A refusal raises :class:`ExportError` and changes nothing.
- A new export is assembled in a temporary sibling folder and renamed to ``DIR`` in one step.
- A rebuild stages every new file under a temporary name inside ``DIR`` and the new core in a
  temporary folder, then swaps them in with ``os.replace`` (per file atomic), manifest last. Files the
  manifest does not list as generated (the user's own) are never touched; blocks of muscles that are not
  being exported are left alone.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import keyword
import os
import re
import shutil
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vm_studio.export import naming, templates
from vm_studio.export.literal import evaluate_literal, format_literal

if TYPE_CHECKING:
    from vm_studio.core.parameters import BlockParameters
    from vm_studio.model.muscles import Muscle, MuscleDatabase
    from vm_studio.model.validation import Issue

__all__ = [
    "MANIFEST_FORMAT",
    "MANIFEST_NAME",
    "ExportError",
    "ExportReport",
    "app_core_dir",
    "core_hash",
    "export_blocks",
    "is_block_module_name",
    "is_export",
    "read_manifest",
    "update_export",
]

MANIFEST_NAME = templates.MANIFEST_NAME
MANIFEST_FORMAT = "vm-studio-block-export"
MANIFEST_VERSION = 1
CORE_DIR = templates.CORE_PACKAGE
CLI_FILE = templates.CLI_MODULE + ".py"
#: Generated files other than blocks and the core (rewritten by every rebuild).
GENERATED_FILES = ("__init__.py", "__main__.py", CLI_FILE, "README.md")

_IGNORED_DIRS = {"__pycache__"}
_IGNORED_SUFFIXES = (".pyc", ".pyo")
_VM_STUDIO_IMPORT = re.compile(r"^\s*(from\s+vm_studio\b|import\s+vm_studio\b)", re.MULTILINE)


class ExportError(Exception):
    """An export or rebuild was refused; nothing was written. ``problems`` lists the reasons."""

    def __init__(self, message: str, problems: Sequence[str] = ()):
        self.problems = list(problems)
        text = message if not self.problems else message + "\n" + "\n".join(f"  - {p}" for p in self.problems)
        # user text (names, paths) is shown as printable text: no control characters reach a terminal
        super().__init__("\n".join(templates.printable_text(line) for line in text.split("\n")))
        self.message = message


@dataclass
class ExportReport:
    """What an export or rebuild did. Lists hold muscle names (``modules`` maps them to module names).

    ``added``: new blocks; ``replaced``: blocks rewritten with different content; ``unchanged``: blocks
    whose regenerated file was identical (not rewritten); ``left_alone``: blocks already in the export
    whose muscles were not exported this time; ``warnings``: validation warnings (and, with ``force``,
    the errors) of the exported muscles, also written into the manifest. ``core_changed``: the core
    copy differs from the one the export had before (always True for a new export).
    """

    added: list[str] = field(default_factory=list)
    replaced: list[str] = field(default_factory=list)
    unchanged: list[str] = field(default_factory=list)
    left_alone: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    output_dir: Path | None = None
    modules: dict[str, str] = field(default_factory=dict)
    core_hash: str = ""
    core_changed: bool = True

    def summary(self) -> str:
        """A few human-readable lines for the CLI and the editor's message box."""

        def names(items: list[str]) -> str:
            return ", ".join(templates.printable_text(n) for n in items) if items else "-"

        lines = [
            f"Export folder: {self.output_dir}",
            f"  added ({len(self.added)}): {names(self.added)}",
            f"  replaced ({len(self.replaced)}): {names(self.replaced)}",
            f"  unchanged ({len(self.unchanged)}): {names(self.unchanged)}",
            f"  left alone ({len(self.left_alone)}): {names(self.left_alone)}",
            f"  core copy ({CORE_DIR}): {'refreshed' if self.core_changed else 'unchanged'} {self.core_hash}",
        ]
        if self.warnings:
            lines.append(f"  warnings ({len(self.warnings)}):")
            lines.extend(f"    {templates.printable_text(w)}" for w in self.warnings)
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- hashing
def app_core_dir() -> Path:
    """The folder of the running app's numerical core (``vm_studio/core``)."""
    return Path(__file__).resolve().parent.parent / "core"


def _core_files(root: Path) -> list[str]:
    files = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in _IGNORED_DIRS)
        for name in filenames:
            if name.endswith(_IGNORED_SUFFIXES):
                continue
            files.append((Path(dirpath) / name).relative_to(root).as_posix())
    return sorted(files)


def core_hash(root: str | os.PathLike[str] | None = None) -> str:
    """Content hash of a core folder: ``"sha256:<hex>"``.

    sha256 over the files in sorted order of their relative POSIX paths (``__pycache__`` and ``*.pyc``
    excluded); for each file the path encoded as UTF-8, a NUL byte, the size as 8 bytes big-endian and
    the bytes. ``root`` defaults to the app's own ``vm_studio/core``; an export's ``DIR/_vm_core`` gives
    the same hash when it is an unmodified copy.
    """
    root = Path(root) if root is not None else app_core_dir()
    digest = hashlib.sha256()
    for rel in _core_files(root):
        data = (root / rel).read_bytes()
        digest.update(rel.encode("utf-8") + b"\0" + len(data).to_bytes(8, "big"))
        digest.update(data)
    return "sha256:" + digest.hexdigest()


def _file_sha256(path: str | os.PathLike[str] | None) -> str | None:
    if path is None:
        return None
    try:
        return "sha256:" + hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def _text_sha256(text: str) -> str:
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


# ---------------------------------------------------------------------------------------------- manifest
#: Largest manifest read (bytes); a larger file is refused before it is parsed.
MANIFEST_MAX_BYTES = 16 * 1024 * 1024
#: Longest text kept from a manifest value in an error message.
_EXCERPT = 60
_MODULE_NAME = re.compile(r"[a-z_][a-z0-9_]*\Z")
_NUMBER_FIELDS = ("f0_n", "pcsa_cm2", "fascicle_lmax_l0", "mass_g", "l0_cm", "l0t_cm")
_TEXT_FIELDS = ("muscle", "sha256", "recruitment_mode", "source", "source_sha256", "exported")


def _excerpt(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= _EXCERPT else text[: _EXCERPT - 3] + "..."


def is_block_module_name(name: Any) -> bool:
    """True if ``name`` can be a block module of an export: a plain lower-case identifier (no path
    separator, no dot, not a keyword, not a name the package reserves), as :func:`naming.module_name`
    makes them. Every block file an export or rebuild writes is ``<such a name>.py`` in the folder."""
    return (
        isinstance(name, str)
        and len(name) <= 200
        and _MODULE_NAME.match(name) is not None
        and not keyword.iskeyword(name)
        and name not in naming.RESERVED_MODULE_NAMES
    )


def _manifest_problems(manifest: Any) -> list[str]:
    """What makes ``manifest`` unusable for a rebuild (empty when it follows the schema).

    Schema (format ``vm-studio-block-export`` version 1): an object with ``blocks``, an object whose keys
    are block module names (:func:`is_block_module_name`) and whose values are objects with ``muscle``
    (text), ``class`` (a Python identifier that is not a keyword), ``file`` (``<key>.py``), optional
    numbers ``f0_n``, ``pcsa_cm2``, ``fascicle_lmax_l0``, ``mass_g``, ``l0_cm``, ``l0t_cm`` (or null),
    ``n_units`` (integer), ``fiber_types`` and ``issues`` (lists of text) and other text fields;
    optional ``history`` (a list of objects) and ``created`` (text).
    """
    if not isinstance(manifest, dict):
        return ["the manifest is not a JSON object"]
    problems: list[str] = []
    if manifest.get("format") != MANIFEST_FORMAT:
        problems.append(f"'format' is {_excerpt(manifest.get('format'))}, expected {MANIFEST_FORMAT!r}")
    blocks = manifest.get("blocks")
    if not isinstance(blocks, dict):
        return [*problems, "it has no 'blocks' table (an object of block module name -> entry)"]
    for module, entry in blocks.items():
        where = f"blocks[{_excerpt(module)}]"
        if not is_block_module_name(module):
            problems.append(f"{where}: not a plain block module name (lower-case letters, digits and '_')")
            continue
        if not isinstance(entry, dict):
            problems.append(f"{where}: expected an object, found {type(entry).__name__}")
            continue
        cls = entry.get("class")
        if cls != naming.class_name(module):
            problems.append(
                f"{where}.class: {_excerpt(cls)}, expected {naming.class_name(module)!r} (the class name "
                "the exporter derives from the module name)"
            )
        if entry.get("file", f"{module}.py") != f"{module}.py":
            problems.append(f"{where}.file: {_excerpt(entry.get('file'))}, expected {module + '.py'!r}")
        if not isinstance(entry.get("muscle"), str):
            problems.append(f"{where}.muscle: {_excerpt(entry.get('muscle'))} is not a muscle name")
        for key in _TEXT_FIELDS[1:]:
            if entry.get(key) is not None and not isinstance(entry[key], str):
                problems.append(f"{where}.{key}: expected text, found {_excerpt(entry[key])}")
        for key in _NUMBER_FIELDS:
            value = entry.get(key)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
                problems.append(f"{where}.{key}: expected a number, found {_excerpt(value)}")
        n_units = entry.get("n_units")
        if n_units is not None and (isinstance(n_units, bool) or not isinstance(n_units, int)):
            problems.append(f"{where}.n_units: expected an integer, found {_excerpt(n_units)}")
        for key in ("fiber_types", "issues"):
            value = entry.get(key)
            if value is not None and not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
                problems.append(f"{where}.{key}: expected a list of text")
    history = manifest.get("history")
    if history is not None and not (isinstance(history, list) and all(isinstance(h, dict) for h in history)):
        problems.append("'history': expected a list of objects")
    if manifest.get("created") is not None and not isinstance(manifest.get("created"), str):
        problems.append(f"'created': expected text, found {_excerpt(manifest.get('created'))}")
    return problems


def read_manifest(output_dir: str | os.PathLike[str]) -> dict[str, Any]:
    """The manifest of an export folder, checked against the schema of :func:`_manifest_problems`.

    Raises :class:`ExportError` if ``output_dir`` is not a VM Studio export, or its manifest is not a
    regular file of at most :data:`MANIFEST_MAX_BYTES`, not JSON, or does not follow the schema (the
    message lists each field at fault, quoting at most a short excerpt of its value).
    """
    output_dir = Path(output_dir)
    path = output_dir / MANIFEST_NAME
    if not output_dir.is_dir():
        raise ExportError(f"{output_dir} is not a folder, so it is not a VM Studio export.")
    if not path.is_file():
        raise ExportError(
            f"{output_dir} is not a VM Studio export: it has no {MANIFEST_NAME}. "
            "Export into a new or empty folder instead of updating this one."
        )
    try:
        if path.stat().st_size > MANIFEST_MAX_BYTES:
            raise ExportError(
                f"{path} is larger than {MANIFEST_MAX_BYTES // (1024 * 1024)} MiB, so it is not a VM Studio "
                "export manifest."
            )
        with open(path, "rb") as fh:
            data = fh.read(MANIFEST_MAX_BYTES + 1)
        manifest = json.loads(data.decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ExportError(f"{path} cannot be read as a VM Studio export manifest: {exc}") from exc
    except RecursionError as exc:
        raise ExportError(f"{path} is nested too deeply to be a VM Studio export manifest.") from exc
    if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
        raise ExportError(f"{path} is not a VM Studio export manifest (expected format {MANIFEST_FORMAT!r}).")
    problems = _manifest_problems(manifest)
    if problems:
        raise ExportError(f"{path} is damaged; it cannot be used for a rebuild.", problems)
    return manifest


def is_export(output_dir: str | os.PathLike[str]) -> bool:
    """True if ``output_dir`` holds a readable VM Studio export manifest."""
    try:
        read_manifest(output_dir)
    except ExportError:
        return False
    return True


# ---------------------------------------------------------------------------------------------- planning
@dataclass
class _PlannedBlock:
    info: templates.BlockInfo
    source_text: str
    entry: dict[str, Any]


@dataclass
class _Plan:
    blocks: list[_PlannedBlock]
    warnings: list[str]
    forced_errors: list[str]
    sources: list[dict[str, Any]]
    recruitment_mode: str


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()


def _vm_studio_version() -> str:
    from vm_studio import __version__

    return __version__


def _issue_text(issue: Issue) -> str:
    location = issue.location or {}
    where = (
        ", ".join(f"{k} {v}" for k, v in location.items()) if isinstance(location, dict) else str(location)
    )
    severity = issue.severity
    message = issue.message
    return f"{severity}: {where + ': ' if where else ''}{message}"


def _issue_muscle(issue: Issue) -> str | None:
    location = issue.location
    if isinstance(location, dict):
        return location.get("muscle")
    return None


def _select_muscles(muscle_db: MuscleDatabase, muscle_names: Iterable[str] | None) -> list[Muscle]:
    muscles = list(muscle_db.muscles)
    if muscle_names is None:
        if not muscles:
            raise ExportError("The muscle database has no muscles to export.")
        return muscles
    wanted = list(dict.fromkeys(muscle_names))
    by_name = {m.name: m for m in muscles}
    missing = [n for n in wanted if n not in by_name]
    if missing:
        raise ExportError(
            "No muscle of that name in the database.",
            [f"{n!r} (available: {', '.join(repr(m.name) for m in muscles) or 'none'})" for n in missing],
        )
    if not wanted:
        raise ExportError("No muscles selected for export.")
    return [by_name[n] for n in wanted]


def _validate(
    muscle_db: MuscleDatabase, selected_names: set[str], force: bool
) -> tuple[list[str], list[str], dict[str, list[str]]]:
    """(warnings, forced errors, issues by muscle); raises ExportError on errors unless ``force``.

    Counted: issues of the exported muscles, database-wide issues (no muscle in their location), and
    issues of the linked fibre-type database that are global or concern a fibre type those muscles use.
    """
    from vm_studio.model import validation

    muscles = [m for m in muscle_db.muscles if m.name in selected_names]
    used_types = {name for m in muscles for name, c in m.composition.items()}
    issues = [
        issue
        for issue in validation.validate_muscle_db(muscle_db)
        if _issue_muscle(issue) is None or _issue_muscle(issue) in selected_names
    ]
    # The linked fibre-type database: global issues and those of the fibre types these muscles use.
    for issue in validation.validate_fiber_db(muscle_db.fiber_db):
        location = issue.location or {}
        if not isinstance(location, dict) or location.get("type") is None or location["type"] in used_types:
            issues.append(issue)
    errors = [_issue_text(i) for i in issues if i.severity == "error"]
    warnings = [_issue_text(i) for i in issues if i.severity != "error"]
    if errors and not force:
        raise ExportError(
            f"The muscle database has {len(errors)} validation error(s); nothing was exported. "
            "Fix them, or export anyway with --force (the problems are then recorded in the manifest).",
            errors,
        )
    by_muscle: dict[str, list[str]] = {}
    for issue in issues:
        muscle = _issue_muscle(issue)
        if muscle is not None:
            by_muscle.setdefault(muscle, []).append(_issue_text(issue))
    return warnings, errors, by_muscle


def _sources(muscle_db: MuscleDatabase) -> list[dict[str, Any]]:
    sources = []
    muscle_path = muscle_db.path
    sources.append(
        {
            "role": "muscle_database",
            "path": str(Path(muscle_path).resolve()) if muscle_path else None,
            "sha256": _file_sha256(muscle_path),
        }
    )
    fiber_db = muscle_db.fiber_db
    fiber_path = fiber_db.path if fiber_db is not None else None
    if fiber_path is None and muscle_path and muscle_db.fiber_db_path:
        fiber_path = Path(muscle_path).parent / muscle_db.fiber_db_path
    sources.append(
        {
            "role": "fiber_type_database",
            "path": str(Path(fiber_path).resolve()) if fiber_path else None,
            "sha256": _file_sha256(fiber_path),
        }
    )
    return sources


def _compile(muscle_db: MuscleDatabase, muscle: Muscle) -> tuple[BlockParameters, str]:
    """Compiled parameters and their literal source text, checked to round-trip exactly."""
    from vm_studio.core.parameters import BlockParameters
    from vm_studio.model.compile import compile_muscle

    try:
        params = compile_muscle(muscle_db, muscle.name)
    except (ValueError, KeyError, TypeError, ArithmeticError) as exc:
        raise ExportError(f"Muscle {muscle.name!r} cannot be compiled into a block: {exc}") from exc
    literal = params.to_literal()
    text = format_literal(literal)
    restored = evaluate_literal(text)
    if restored != literal or BlockParameters.from_literal(restored).to_literal() != literal:
        raise ExportError(f"Muscle {muscle.name!r}: its parameters do not round-trip exactly as a literal.")
    return params, text


def _plan(
    muscle_db: MuscleDatabase,
    muscle_names: Iterable[str] | None,
    force: bool,
    existing_blocks: dict[str, dict[str, Any]],
    output_dir: Path,
) -> _Plan:
    muscles = _select_muscles(muscle_db, muscle_names)
    selected = [m.name for m in muscles]
    duplicates = sorted({n for n in selected if selected.count(n) > 1})
    if duplicates:
        raise ExportError("Two muscles in the database have the same name.", [repr(n) for n in duplicates])

    # Names: a muscle already in the export keeps its module and class names (rebuild by name).
    by_muscle = {entry.get("muscle"): module for module, entry in existing_blocks.items()}
    names: dict[str, tuple[str, str]] = {}
    for m in muscles:
        if m.name in by_muscle:
            module = by_muscle[m.name]
            names[m.name] = (module, existing_blocks[module].get("class") or naming.class_name(m.name))
        else:
            names[m.name] = (naming.module_name(m.name), naming.class_name(m.name))
    problems = []
    taken: dict[str, str] = {}
    for module, entry in existing_blocks.items():
        taken[module] = f"the existing block of muscle {entry.get('muscle')!r}"
    for m in muscles:
        module = names[m.name][0]
        if m.name in by_muscle:
            continue
        if not is_block_module_name(module):
            problems.append(f"muscle {m.name!r} gives a module name longer than 200 characters; shorten it")
            continue
        if module in taken:
            problems.append(f"muscle {m.name!r} would be module {module!r}, already used by {taken[module]}")
            continue
        target = output_dir / f"{module}.py"
        if os.path.lexists(target) or os.path.lexists(output_dir / module):
            problems.append(
                f"muscle {m.name!r} would be written to {target.name}, but a file of that name that is not "
                "a VM Studio block is already in the folder (it is left untouched)"
            )
        taken[module] = f"muscle {m.name!r}"
    if problems:
        raise ExportError(
            "Muscle names clash: two muscles would get the same block module name. Rename one of them "
            "(names are made safe by lower-casing, replacing other characters by '_', and so on).",
            problems,
        )

    warnings, forced_errors, issues_by_muscle = _validate(muscle_db, set(selected), force)
    sources = _sources(muscle_db)
    version = _vm_studio_version()
    muscle_source = sources[0]["path"]
    source_label = Path(muscle_source).name if muscle_source else None
    db_mode = str(muscle_db.recruitment_mode)
    from vm_studio.model.validation import InvalidModelError

    blocks = []
    skipped = []
    for m in muscles:
        try:
            params, literal_text = _compile(muscle_db, m)
        except ExportError as exc:
            # A block is never built from parameters validation rejects (it would compute garbage);
            # force leaves such a muscle out and says so, instead of stopping the whole export - unless
            # it has a block in the export already, which would then no longer match the database.
            if not (force and isinstance(exc.__cause__, InvalidModelError) and m.name not in by_muscle):
                raise
            skipped.append(f"muscle {m.name!r} was not exported: {exc.__cause__}")
            continue
        module, cls = names[m.name]
        info = templates.BlockInfo(
            muscle=m.name,
            module=module,
            class_name=cls,
            recruitment_mode=params.recruitment_mode,
            f0_n=params.f0_n,
            pcsa_cm2=params.pcsa_cm2,
            fascicle_lmax_l0=params.fascicle_lmax_l0,
            mass_g=m.mass_g,
            l0_cm=m.l0_cm,
            l0t_cm=m.l0t_cm,
            source=source_label,
        )
        text = templates.block_module(info, literal_text, version)
        compile(text, f"{module}.py", "exec")  # a template bug must not reach the disk
        entry = {
            "muscle": m.name,
            "class": cls,
            "file": f"{module}.py",
            "sha256": _text_sha256(text),
            "recruitment_mode": params.recruitment_mode,
            "f0_n": params.f0_n,
            "pcsa_cm2": params.pcsa_cm2,
            "fascicle_lmax_l0": params.fascicle_lmax_l0,
            "mass_g": info.mass_g,
            "l0_cm": info.l0_cm,
            "l0t_cm": info.l0t_cm,
            "n_units": params.n_units,
            "fiber_types": list(params.type_names),
            "source": muscle_source,
            "source_sha256": sources[0]["sha256"],
            "issues": issues_by_muscle.get(m.name, []),
        }
        blocks.append(_PlannedBlock(info, text, entry))
    if not blocks:
        raise ExportError("No muscle can be exported: every selected muscle has validation errors.", skipped)
    return _Plan(blocks, warnings + skipped, forced_errors, sources, db_mode)


def _check_package_name(output_dir: Path) -> None:
    name = output_dir.name
    if not name.isidentifier() or keyword.iskeyword(name) or name in ("vm_studio", "numpy", "numba"):
        suggestion = naming.module_name(name) + "_blocks"
        raise ExportError(
            f"The export folder name {name!r} is not usable as a Python package name "
            f"(it is imported as 'import {name}'). Choose a name such as {suggestion!r}."
        )


def _check_core_self_contained(core_dir: Path) -> None:
    offenders = []
    for rel in _core_files(core_dir):
        if rel.endswith(".py") and _VM_STUDIO_IMPORT.search((core_dir / rel).read_text(encoding="utf-8")):
            offenders.append(rel)
    if offenders:
        raise ExportError(
            "The numerical core imports other parts of vm_studio, so it cannot be exported "
            "(it must use relative imports only).",
            offenders,
        )


def _info_from_entry(module: str, entry: dict[str, Any]) -> templates.BlockInfo:
    return templates.BlockInfo(
        muscle=entry.get("muscle", module),
        module=module,
        class_name=entry.get("class", naming.class_name(module)),
        recruitment_mode=entry.get("recruitment_mode", "?"),
        f0_n=entry.get("f0_n") or 0.0,
        pcsa_cm2=entry.get("pcsa_cm2") or 0.0,
        fascicle_lmax_l0=entry.get("fascicle_lmax_l0") or 0.0,
    )


def _generated_texts(package_name: str, blocks: list[templates.BlockInfo], core: str) -> dict[str, str]:
    version = _vm_studio_version()
    return {
        "__init__.py": templates.package_init(blocks, version),
        "__main__.py": templates.PACKAGE_MAIN,
        CLI_FILE: templates.cli_module(
            (Path(__file__).resolve().parent / "block_cli.py").read_text(encoding="utf-8")
        ),
        "README.md": templates.readme(package_name, blocks, version, core, templates.CLI_HELP),
    }


def _manifest(
    plan: _Plan,
    blocks: dict[str, dict[str, Any]],
    core: str,
    created: str,
    now: str,
    generated: dict[str, str],
    history: list[dict[str, Any]],
    force: bool,
) -> dict[str, Any]:
    return {
        "format": MANIFEST_FORMAT,
        "format_version": MANIFEST_VERSION,
        "vm_studio_version": _vm_studio_version(),
        "created": created,
        "updated": now,
        "core": {"folder": CORE_DIR, "sha256": core, "files": _core_files(app_core_dir())},
        "core_hash": core,
        "sources": plan.sources,
        "recruitment_mode": plan.recruitment_mode,
        "forced": bool(force and plan.forced_errors),
        "warnings": plan.warnings + plan.forced_errors,
        "generated_files": {name: _text_sha256(text) for name, text in generated.items()},
        "blocks": dict(sorted(blocks.items())),
        "history": history,
        "runtime_requirements": ["numpy"],
        "optional_requirements": ["numba"],
    }


def _json(data: dict[str, Any]) -> str:
    # ASCII escapes: any text (lone surrogates of undecodable file names included) can be written
    return json.dumps(data, indent=2, ensure_ascii=True, allow_nan=True) + "\n"


# ---------------------------------------------------------------------------------------------- writing
def _write_text(path: Path, text: str) -> None:
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fix_modes(root: Path) -> None:
    """Ordinary permissions (0666/0777 minus umask) for a tree made with mkdtemp/mkstemp (0600/0700)."""
    mask = _umask()
    os.chmod(root, 0o777 & ~mask)
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames:
            os.chmod(Path(dirpath) / name, 0o777 & ~mask)
        for name in filenames:
            os.chmod(Path(dirpath) / name, 0o666 & ~mask)


def _inside(directory: Path, name: str) -> Path:
    """``directory / name`` for a plain file name; :class:`ExportError` for anything that could reach
    outside ``directory`` (a separator, ``..``, an absolute path, or a symbolic link at that name)."""
    if (
        not name
        or name in (".", "..")
        or "/" in name
        or "\\" in name
        or "\0" in name
        or os.path.isabs(name)
        or Path(name).name != name
    ):
        raise ExportError(f"Refusing to write {_excerpt(name)}: not a plain file name inside {directory}.")
    target = directory / name
    if target.is_symlink():
        raise ExportError(f"Refusing to write {target}: it is a symbolic link (it may point outside).")
    return target


def _stage_text(directory: Path, final_name: str, text: str, staged: list[Path]) -> Path:
    _inside(directory, final_name)
    fd, tmp = tempfile.mkstemp(prefix=f".{final_name}.", suffix=".tmp", dir=directory)
    os.close(fd)
    tmp_path = Path(tmp)
    staged.append(tmp_path)
    _write_text(tmp_path, text)
    os.chmod(tmp_path, 0o666 & ~_umask())
    return tmp_path


def _copy_core(destination: Path) -> str:
    source = app_core_dir()
    shutil.copytree(source, destination, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.pyo"))
    copied, original = core_hash(destination), core_hash(source)
    if copied != original:
        raise ExportError(f"The copy of the core in {destination} does not match the app's core.")
    return copied


def _writable_parent(output_dir: Path) -> Path:
    parent = output_dir.parent
    if not parent.exists():
        raise ExportError(f"Cannot export to {output_dir}: the folder {parent} does not exist.")
    if not parent.is_dir():
        raise ExportError(f"Cannot export to {output_dir}: {parent} is not a folder.")
    return parent


def export_blocks(
    muscle_db: MuscleDatabase,
    output_dir: str | os.PathLike[str],
    muscle_names: Iterable[str] | None = None,
    force: bool = False,
) -> ExportReport:
    """Export muscles of ``muscle_db`` as a new block package in ``output_dir``.

    Parameters
    ----------
    muscle_db : MuscleDatabase
        The loaded muscle database (with its fibre-type database).
    output_dir : path
        The package folder to create. It must not exist yet or be empty, its parent folder must exist,
        and its name must be a Python identifier (it is imported by that name).
    muscle_names : iterable of str, optional
        Muscles to export (names as in the database); all muscles when None.
    force : bool
        Export despite validation errors; the errors are written into the manifest as warnings.

    Returns
    -------
    ExportReport
        Every exported block is in ``added``.

    Raises
    ------
    ExportError
        Validation errors (without ``force``), unknown muscle names, name clashes, a folder that exists
        and is not empty (use :func:`update_export` for an existing export), or a folder that cannot be
        written. Nothing is written in those cases.
    """
    output_dir = Path(output_dir).absolute()
    _check_package_name(output_dir)
    if output_dir.exists():
        if not output_dir.is_dir():
            raise ExportError(f"Cannot export to {output_dir}: it exists and is not a folder.")
        if is_export(output_dir):
            raise ExportError(
                f"{output_dir} is already a VM Studio export. Rebuild it with --update "
                "(or 'Rebuild existing export...'), or choose a new folder."
            )
        if any(output_dir.iterdir()):
            raise ExportError(
                f"Cannot export to {output_dir}: the folder is not empty and is not a VM Studio export. "
                "Choose a new or empty folder."
            )
    parent = _writable_parent(output_dir)
    _check_core_self_contained(app_core_dir())
    plan = _plan(muscle_db, muscle_names, force, {}, output_dir)

    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{output_dir.name}.", suffix=".tmp", dir=parent))
    except OSError as exc:
        raise ExportError(f"Cannot write to {parent}: {exc.strerror or exc}") from exc
    try:
        core = _copy_core(staging / CORE_DIR)
        now = _now()
        blocks = {}
        for block in plan.blocks:
            _write_text(_inside(staging, block.entry["file"]), block.source_text)
            blocks[block.info.module] = dict(block.entry, exported=now)
        infos = sorted((b.info for b in plan.blocks), key=lambda info: info.module)
        generated = _generated_texts(output_dir.name, infos, core)
        for name, text in generated.items():
            _write_text(staging / name, text)
        history = [{"date": now, "action": "export", "added": [b.info.muscle for b in plan.blocks]}]
        _write_text(
            staging / MANIFEST_NAME, _json(_manifest(plan, blocks, core, now, now, generated, history, force))
        )
        _fix_modes(staging)
        if output_dir.exists():
            output_dir.rmdir()  # empty (checked above)
        os.replace(staging, output_dir)
    except ExportError:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    except UnicodeError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise ExportError(
            f"Cannot write the export to {output_dir}: text that cannot be encoded ({exc})."
        ) from exc
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise ExportError(f"Cannot write the export to {output_dir}: {exc.strerror or exc}") from exc
    return ExportReport(
        added=[b.info.muscle for b in plan.blocks],
        warnings=plan.warnings + plan.forced_errors,
        output_dir=output_dir,
        modules={b.info.muscle: b.info.module for b in plan.blocks},
        core_hash=core,
    )


def update_export(
    muscle_db: MuscleDatabase,
    output_dir: str | os.PathLike[str],
    muscle_names: Iterable[str] | None = None,
    force: bool = False,
) -> ExportReport:
    """Rebuild an existing export in place.

    Blocks whose muscle names are in ``muscle_db`` (or in ``muscle_names``) are regenerated: added if
    new, replaced if their content changed, unchanged (not rewritten) otherwise. Blocks of other muscles
    and every file the manifest does not list as generated are left untouched. The core copy, the
    generated ``__init__.py`` / ``_vm_cli.py`` / ``README.md`` and the manifest are refreshed.

    Each file is replaced atomically (temporary file in the folder + ``os.replace``), the core folder by
    a rename swap, the manifest last; if anything fails before the swap, the old export is unchanged.

    Raises
    ------
    ExportError
        ``output_dir`` is not a VM Studio export; validation errors (without ``force``); unknown muscle
        names; a name clash with another block or with a user file; the folder cannot be written.
    """
    output_dir = Path(output_dir).absolute()
    manifest = read_manifest(output_dir)
    _check_core_self_contained(app_core_dir())
    existing: dict[str, dict[str, Any]] = {
        module: entry for module, entry in manifest["blocks"].items() if isinstance(entry, dict)
    }
    plan = _plan(muscle_db, muscle_names, force, existing, output_dir)
    if not os.access(output_dir, os.W_OK | os.X_OK):
        raise ExportError(f"Cannot rebuild {output_dir}: the folder is not writable.")

    now = _now()
    report = ExportReport(output_dir=output_dir, warnings=plan.warnings + plan.forced_errors)
    blocks = dict(existing)
    to_write: list[_PlannedBlock] = []
    exported_modules = set()
    for block in plan.blocks:
        module = block.info.module
        exported_modules.add(module)
        report.modules[block.info.muscle] = module
        path = _inside(output_dir, block.entry["file"])
        old_text = None
        if module in existing:
            try:
                old_text = path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError):
                old_text = None
        if module not in existing:
            report.added.append(block.info.muscle)
            to_write.append(block)
            blocks[module] = dict(block.entry, exported=now)
        elif old_text == block.source_text:
            report.unchanged.append(block.info.muscle)
            blocks[module] = dict(block.entry, exported=existing[module].get("exported", now))
        else:
            report.replaced.append(block.info.muscle)
            to_write.append(block)
            blocks[module] = dict(block.entry, exported=now)
    for module, entry in sorted(existing.items()):
        if module not in exported_modules:
            report.left_alone.append(entry.get("muscle", module))
    edited = _edited_files(output_dir, manifest, [b.entry["file"] for b in to_write])
    if edited and not force:
        raise ExportError(
            f"Nothing was changed in {output_dir}: files the rebuild would overwrite were edited since VM "
            "Studio wrote them. Keep a copy of your changes, then rebuild with --force to overwrite them.",
            [f"{name} (its content no longer matches the manifest)" for name in edited],
        )
    if edited:
        report.warnings.extend(
            f"{name} had been edited by hand and was overwritten (--force)" for name in edited
        )

    infos = []
    for module, entry in sorted(blocks.items()):
        planned = next((b for b in plan.blocks if b.info.module == module), None)
        infos.append(planned.info if planned else _info_from_entry(module, entry))
    staged: list[Path] = []
    core_staging: Path | None = None
    old_core = core_hash(output_dir / CORE_DIR) if (output_dir / CORE_DIR).is_dir() else None
    try:
        if old_core is not None and old_core == core_hash(app_core_dir()):
            core = old_core  # unchanged: keep the folder, and numba's cache in its __pycache__
        else:
            core_staging = Path(tempfile.mkdtemp(prefix=f".{CORE_DIR}.", suffix=".tmp", dir=output_dir))
            core = _copy_core(core_staging / CORE_DIR)
            _fix_modes(core_staging / CORE_DIR)
        generated = _generated_texts(output_dir.name, infos, core)
        pending: list[tuple[Path, Path]] = []
        for block in to_write:
            name = block.entry["file"]
            staged_block = _stage_text(output_dir, name, block.source_text, staged)
            pending.append((staged_block, _inside(output_dir, name)))
        old_generated = manifest.get("generated_files") or {}
        for name, text in generated.items():
            if old_generated.get(name) == _text_sha256(text) and _file_matches(output_dir / name, text):
                continue  # identical: not rewritten
            pending.append((_stage_text(output_dir, name, text, staged), _inside(output_dir, name)))
        history = list(manifest.get("history") or [])
        history.append(
            {
                "date": now,
                "action": "update",
                "added": report.added,
                "replaced": report.replaced,
                "unchanged": report.unchanged,
                "left_alone": report.left_alone,
            }
        )
        new_manifest = _manifest(
            plan, blocks, core, manifest.get("created", now), now, generated, history, force
        )
        manifest_tmp = _stage_text(output_dir, MANIFEST_NAME, _json(new_manifest), staged)
    except ExportError:
        _cleanup(staged, core_staging)
        raise
    except UnicodeError as exc:
        _cleanup(staged, core_staging)
        raise ExportError(f"Cannot rebuild {output_dir}: text that cannot be encoded ({exc}).") from exc
    except OSError as exc:
        _cleanup(staged, core_staging)
        raise ExportError(
            f"Cannot rebuild {output_dir}: {exc.strerror or exc}; nothing was changed."
        ) from exc

    try:
        _commit(output_dir, [*pending, (manifest_tmp, output_dir / MANIFEST_NAME)], core_staging)
    except OSError as exc:
        _cleanup(staged, core_staging)
        raise ExportError(
            f"Rebuilding {output_dir} failed ({exc.strerror or exc}); every file was put back as it was."
        ) from exc
    _cleanup([], core_staging)
    report.core_hash = core
    report.core_changed = old_core != core
    return report


def _file_matches(path: Path, text: str) -> bool:
    try:
        return path.read_bytes() == text.encode("utf-8")
    except OSError:
        return False


def _edited_files(output_dir: Path, manifest: dict[str, Any], block_files: list[str]) -> list[str]:
    """Files a rebuild would overwrite whose content differs from the hash the manifest recorded when
    VM Studio wrote them (edited by hand since). Missing files are not edited: they are rewritten."""
    recorded = {entry["file"]: entry["sha256"] for entry in manifest["blocks"].values()}
    recorded.update(manifest.get("generated_files") or {})
    edited = []
    for name in [*block_files, *GENERATED_FILES]:
        path = output_dir / name
        if name in recorded and path.is_file() and not path.is_symlink():
            actual = "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
            if actual != recorded[name]:
                edited.append(name)
    return edited


def _commit(output_dir: Path, moves: list[tuple[Path, Path]], core_staging: Path | None) -> None:
    """Move the staged files (and the staged core, if any) into place, all or nothing.

    Every file that is replaced is first hard-linked (or copied) to a backup; if any step fails, the
    backups are moved back, files that did not exist are removed and the old core folder is restored,
    so the package is exactly as before. The backups are removed when everything is in place.
    """
    current_core = output_dir / CORE_DIR
    core_backup: Path | None = None
    core_swapped = False
    done: list[tuple[Path, Path | None]] = []
    try:
        if core_staging is not None:
            if current_core.exists():
                core_backup = Path(
                    tempfile.mkdtemp(prefix=f".{CORE_DIR}.old.", suffix=".tmp", dir=output_dir)
                )
                core_backup.rmdir()
                os.rename(current_core, core_backup)
            os.rename(core_staging / CORE_DIR, current_core)
            core_swapped = True
        for tmp, final in moves:
            backup = None
            if final.exists():
                fd, name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".bak", dir=output_dir)
                os.close(fd)
                backup = Path(name)
                os.unlink(backup)
                try:
                    os.link(final, backup)
                except OSError:
                    shutil.copy2(final, backup)
            done.append((final, backup))
            os.replace(tmp, final)
    except BaseException:
        for final, backup in reversed(done):
            with contextlib.suppress(OSError):
                if backup is not None and final.exists() and os.path.samefile(backup, final):
                    backup.unlink()  # not replaced yet (rename of a hard link onto itself does nothing)
                elif backup is not None:
                    os.rename(backup, final)  # replaces ``final`` atomically (POSIX)
                else:
                    final.unlink(missing_ok=True)
        with contextlib.suppress(OSError):
            if core_swapped:
                os.rename(current_core, core_staging / CORE_DIR)  # type: ignore[operator]
            if core_backup is not None and not current_core.exists():
                os.rename(core_backup, current_core)
        raise
    for _final, backup in done:
        if backup is not None:
            with contextlib.suppress(OSError):
                backup.unlink()
    if core_backup is not None:
        shutil.rmtree(core_backup, ignore_errors=True)


def _cleanup(staged: list[Path], core_staging: Path | None) -> None:
    for path in staged:
        try:
            path.unlink()
        except FileNotFoundError:
            pass
        except OSError:  # pragma: no cover - best effort
            pass
    if core_staging is not None:
        shutil.rmtree(core_staging, ignore_errors=True)
