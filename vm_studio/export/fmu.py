"""Export muscles as FMI 2.0 co-simulation FMUs.

One FMU per muscle, built with PyPI ``pythonfmu`` around the standalone exported block:

    <module>.fmu
        modelDescription.xml        FMI 2.0 co-simulation; units declared (UnitDefinitions)
        binaries/linux64, win64     pythonfmu's generic FMI-to-Python wrapper library
        resources/<slave>.py        the slave (vm_studio/export/fmu_slave_template.py + this muscle's CONFIG)
        resources/<package>/        the exported block package: _vm_core (verbatim vm_studio/core) + block
        resources/pythonfmu/        pythonfmu's Python side (embedded by pythonfmu)

Variables (units in the names and in the ``unit`` attributes):

- inputs ``activation`` (1), ``path_length_m`` (m), and in FES mode ``stimulus_pps`` (pps);
- outputs ``force_n`` (N), ``force_f0`` (F0), ``fascicle_length_l0`` (L0), ``fascicle_velocity_l0_per_s``
  (L0/s), and the integers ``activation_clipped_count`` (and in FES mode ``stimulus_clipped_count``):
  inputs saturated so far;
- parameters (fixed, settable before initialisation, each with its valid range as ``min``/``max``):
  ``dt_s`` (s, the internal step; the core's DT_RANGE_S), ``f0_n`` (N), ``l0_m`` (m), ``l0t_m`` (m),
  ``moving_mass_kg`` (kg), ``fascicle_lmax_l0`` (L0) (the core's SCALAR_RANGES);
- local constants (read only, for information): ``pcsa_cm2``, ``ur``, ``muscle_mass_kg``,
  ``path_lmax_m``, ``n_units``, ``n_fiber_types``.

FMI 2.0 co-simulation input semantics: the inputs set before ``fmi2DoStep(t, h)`` are the values at t,
held over the step (``canInterpolateInputs`` false), so the FMU fed a host's samples gives the trace
of ``vm-studio simulate --interpolation hold`` on them; the block is advanced in internal steps of at
most ``dt_s``. ``canGetAndSetFMUstate`` and ``canSerializeFMUstate`` (exact). Inputs and parameters
carry ``min``/``max`` and a ``quantity`` where one exists. Activation outside [0, 1] is saturated,
counted and warned about; a parameter outside its range, a path outside the muscle's range or a
non-finite input is refused with the reason in the FMU's log (see
:mod:`vm_studio.export.fmu_slave_template` and docs/using-muscles.md).

Run-time needs of the FMU on the target machine: a CPython 3 interpreter with numpy (numba optional,
for speed). In a Python host (FMPy, PyFMI, ...) the running interpreter is used. A non-Python host on
Linux must have ``libpython3.X.so`` loaded into the process (e.g. ``LD_PRELOAD``), because pythonfmu's
Linux wrapper does not link libpython; on Windows the wrapper links ``python3.dll`` (the Python on PATH).
pythonfmu 0.7 ships linux64 and win64 binaries only (no macOS).

Building needs ``pythonfmu`` (the ``fmu`` extra); nothing else. ``vm_studio`` is not needed to run the FMU.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, cast
from xml.dom import minidom
from xml.etree import ElementTree as ET

from vm_studio.core.parameters import SCALAR_RANGES, BlockParameters
from vm_studio.core.ranges import DT_RANGE_S, MIN_STEP_S, STIMULUS_MAX_PPS
from vm_studio.export import naming
from vm_studio.export.package import ExportError, export_blocks
from vm_studio.export.templates import printable_text

if TYPE_CHECKING:
    from vm_studio.model.muscles import Muscle, MuscleDatabase

__all__ = [
    "FMU_GENERATOR",
    "UNITS",
    "build_fmu",
    "export_fmus",
    "fmu_variables",
    "is_vm_studio_fmu",
    "variable_ranges",
]

#: Marker written into ``generationTool`` (an FMU with it may be replaced by a new export).
FMU_GENERATOR = "VM Studio"
DEFAULT_DT_S = 1e-3
TEMPLATE_PATH = Path(__file__).resolve().parent / "fmu_slave_template.py"

#: Unit definitions written into every FMU: name -> (base-unit exponents, factor). ``None`` = a unit
#: relative to the muscle (F0, L0), which has no SI base-unit form.
UNITS: dict[str, tuple[dict[str, int], float] | None] = {
    "1": ({}, 1.0),
    "s": ({"s": 1}, 1.0),
    "m": ({"m": 1}, 1.0),
    "kg": ({"kg": 1}, 1.0),
    "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
    "pps": ({"s": -1}, 1.0),
    "cm2": ({"m": 2}, 1e-4),
    "F0": None,
    "L0": None,
    "L0/s": None,
}

#: Unit of every variable (the FMU's interface; the keys are the variable names).
VARIABLE_UNITS = {
    "activation": "1",
    "path_length_m": "m",
    "stimulus_pps": "pps",
    "force_n": "N",
    "force_f0": "F0",
    "fascicle_length_l0": "L0",
    "fascicle_velocity_l0_per_s": "L0/s",
    "dt_s": "s",
    "f0_n": "N",
    "l0_m": "m",
    "l0t_m": "m",
    "moving_mass_kg": "kg",
    "fascicle_lmax_l0": "L0",
    "pcsa_cm2": "cm2",
    "ur": "1",
    "muscle_mass_kg": "kg",
    "path_lmax_m": "m",
}

#: FMI ``quantity`` of the variables that have one (the physical quantity, whatever the unit).
QUANTITIES = {
    "path_length_m": "Length",
    "stimulus_pps": "Frequency",
    "force_n": "Force",
    "force_f0": "Force",
    "fascicle_length_l0": "Length",
    "fascicle_velocity_l0_per_s": "Velocity",
    "dt_s": "Time",
    "f0_n": "Force",
    "l0_m": "Length",
    "l0t_m": "Length",
    "moving_mass_kg": "Mass",
    "fascicle_lmax_l0": "Length",
    "pcsa_cm2": "Area",
    "muscle_mass_kg": "Mass",
    "path_lmax_m": "Length",
}

#: CoSimulation capability flags written into every FMU (pythonfmu's wrapper implements the state
#: functions through the slave's _get_fmu_state / _set_fmu_state / _fmu_state_to_bytes; it answers
#: fmi2SetRealInputDerivatives with "not supported", so inputs are held, not interpolated).
CAPABILITIES = {
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
}

#: Settable BlockParameters scalars: (name, description).
_SETTABLE = (
    ("f0_n", "maximal tetanic isometric force F0 (N)"),
    ("l0_m", "optimal fascicle length L0 (m)"),
    ("l0t_m", "tendon + aponeurosis length at F0, L0T (m)"),
    ("moving_mass_kg", "moving mass of the muscle-mass dynamics, half the muscle mass (kg)"),
    ("fascicle_lmax_l0", "fascicle length at the maximal path length, Lmax (L0)"),
)


def fmu_variables(fes: bool = False) -> dict[str, list[str]]:
    """Names of the FMU's inputs, outputs and parameters (for documentation and tests)."""
    inputs = ["activation", "path_length_m"] + (["stimulus_pps"] if fes else [])
    counts = ["activation_clipped_count"] + (["stimulus_clipped_count"] if fes else [])
    return {
        "inputs": inputs,
        "outputs": ["force_n", "force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s", *counts],
        "parameters": ["dt_s"] + [name for name, _ in _SETTABLE],
        "constants": ["pcsa_cm2", "ur", "muscle_mass_kg", "path_lmax_m", "n_units", "n_fiber_types"],
    }


# ---------------------------------------------------------------------------------------------- helpers
def _vm_studio_version() -> str:
    try:
        from vm_studio import __version__

        return str(__version__)
    except ImportError:  # pragma: no cover
        return "0"


def _require_pythonfmu() -> Any:
    try:
        from pythonfmu.builder import FmuBuilder
    except ImportError as exc:
        raise ExportError(
            "FMU export needs the Python package 'pythonfmu' (pip install 'vm-studio[fmu]' "
            "or pip install pythonfmu)."
        ) from exc
    return FmuBuilder


def is_vm_studio_fmu(path: str | os.PathLike[str]) -> bool:
    """True if ``path`` is an FMU written by this exporter (its generationTool names VM Studio)."""
    try:
        with zipfile.ZipFile(path) as zf:
            root = ET.fromstring(zf.read("modelDescription.xml"))
    except (OSError, KeyError, zipfile.BadZipFile, ET.ParseError):
        return False
    return root.get("generationTool", "").startswith(FMU_GENERATOR)


def _muscle_row(muscle_db: MuscleDatabase, name: str) -> Muscle:
    for m in muscle_db.muscles:
        if m.name == name:
            return m
    raise ExportError(f"No muscle named {name!r} in the database.")


def _load_parameters_literal(module_file: Path) -> dict[str, Any]:
    """The ``PARAMETERS`` literal of a generated block module (exact, via the exporter's reader)."""
    from vm_studio.export.literal import evaluate_literal

    text = module_file.read_text(encoding="utf-8")
    marker = "\nPARAMETERS = "
    start = text.index(marker) + len(marker)
    end = text.index("\n\n\ndef parameters", start)
    return cast(dict[str, Any], evaluate_literal(text[start:end]))


def _slave_source(config: dict[str, Any], class_name: str) -> str:
    from vm_studio.export.literal import format_literal
    from vm_studio.export.templates import docstring_text

    template = TEMPLATE_PATH.read_text(encoding="utf-8")
    start = template.index("CONFIG = {")
    end = template.index("\n}\n", start) + 3
    marker = template.index("# @@CLASS@@", end)  # in the template: the CONFIG literal holds user text
    source = template[:start] + "CONFIG = " + format_literal(config) + "\n" + template[end:marker]
    tail = (
        f"class {class_name}(VMMuscleSlave):\n"
        f'    """FMU model class of the muscle "{docstring_text(config["muscle"])}" (exported by '
        'VM Studio)."""\n'
    )
    return source + tail


def _safe_model_class(module: str) -> str:
    name = naming.class_name(module)
    if name in {"VMMuscleSlave", "VMMuscle", "Fmi2Slave", "Real", "Integer", "DefaultExperiment", "CONFIG"}:
        name += "_"
    return name


def variable_ranges(path_range_m: tuple[float, float] | None = None) -> dict[str, tuple[float, float]]:
    """Valid (min, max) of the range-checked variables: ``dt_s`` (the core's DT_RANGE_S), the settable
    parameters (the core's SCALAR_RANGES), the inputs ``activation`` (saturated to 0..1 beyond) and
    ``stimulus_pps`` (0..STIMULUS_MAX_PPS), and with ``path_range_m`` the input ``path_length_m`` (the
    block's path_length_range_m with the exported parameters); written into the modelDescription and
    checked by the FMU."""
    ranges = {"dt_s": (float(DT_RANGE_S[0]), float(DT_RANGE_S[1]))}
    for name, _text in _SETTABLE:
        low, high, _unit = SCALAR_RANGES[name]
        ranges[name] = (float(low), float(high))
    ranges["activation"] = (0.0, 1.0)
    ranges["stimulus_pps"] = (0.0, float(STIMULUS_MAX_PPS))
    if path_range_m is not None:
        ranges["path_length_m"] = (float(path_range_m[0]), float(path_range_m[1]))
    return ranges


def _required(root: ET.Element, tag: str) -> ET.Element:
    """The child ``tag`` of pythonfmu's modelDescription.xml (FMI 2.0 requires it), or ExportError."""
    element = root.find(tag)
    if element is None:
        raise ExportError(f"pythonfmu wrote a modelDescription.xml without <{tag}>; the FMU is not built")
    return element


def _postprocess_model_description(
    xml_bytes: bytes, tool: str, starts: dict[str, float], limits: dict[str, tuple[float, float]]
) -> bytes:
    """Add units, quantities, the ``limits`` (min, max) of the range-checked variables, the capability
    flags, InitialUnknowns and the generator mark to pythonfmu's modelDescription.xml, and write the
    start values in ``starts`` exactly (``repr``; pythonfmu writes 16 significant digits, which does not
    round-trip every float64)."""
    root = ET.fromstring(xml_bytes)
    root.set("generationTool", tool)
    cosim = _required(root, "CoSimulation")
    for flag, value in CAPABILITIES.items():
        cosim.set(flag, value)
    # UnitDefinitions go right after CoSimulation (FMI 2.0 element order)
    units = ET.Element("UnitDefinitions")
    for name, spec in UNITS.items():
        unit = ET.SubElement(units, "Unit", name=name)
        if spec is not None:
            exponents, factor = spec
            attrib = {k: str(v) for k, v in exponents.items()}
            if factor != 1.0:
                attrib["factor"] = repr(factor)
            ET.SubElement(unit, "BaseUnit", attrib)
    children = list(root)
    cosim_index = next(i for i, child in enumerate(children) if child.tag == "CoSimulation")
    root.insert(cosim_index + 1, units)

    variables = _required(root, "ModelVariables")
    initial_unknowns = []
    for index, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        var_name = cast(str, sv.get("name"))  # FMI 2.0: every ScalarVariable has a name
        unit_name = VARIABLE_UNITS.get(var_name)
        real = sv.find("Real")
        if real is not None and var_name in QUANTITIES:
            real.set("quantity", QUANTITIES[var_name])
        if unit_name is not None and real is not None:
            real.set("unit", unit_name)
        if real is not None and var_name in limits:
            low, high = limits[var_name]
            real.set("min", repr(low))
            real.set("max", repr(high))
        if real is not None and var_name in starts and real.get("start") is not None:
            real.set("start", repr(float(starts[var_name])))
        if sv.get("causality") == "output":
            initial_unknowns.append(index)
    structure: ET.Element = root.find("ModelStructure")  # type: ignore[assignment]  # as CoSimulation
    for child in list(structure):
        if child.tag == "InitialUnknowns":
            structure.remove(child)
    if initial_unknowns:
        node = ET.SubElement(structure, "InitialUnknowns")
        for index in initial_unknowns:
            ET.SubElement(node, "Unknown", index=str(index))
    for element in root.iter():
        if element.text is not None and not element.text.strip():
            element.text = None
        if element.tail is not None and not element.tail.strip():
            element.tail = None
    return minidom.parseString(ET.tostring(root, encoding="utf-8")).toprettyxml(indent="  ", encoding="UTF-8")


def _rewrite_fmu(
    path: Path, tool: str, starts: dict[str, float], limits: dict[str, tuple[float, float]]
) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = _postprocess_model_description(data, tool, starts, limits)
            dst.writestr(item.filename, data)
    os.replace(tmp, path)


class _ImportSandbox:
    """Undo pythonfmu's build-time changes to ``sys.path`` and ``sys.modules``."""

    def __enter__(self) -> _ImportSandbox:
        self._path = list(sys.path)
        self._modules = set(sys.modules)
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
        sys.path[:] = self._path
        for name in set(sys.modules) - self._modules:
            if not name.startswith("pythonfmu"):
                sys.modules.pop(name, None)
        return False


# ---------------------------------------------------------------------------------------------- build
def _build_one(
    muscle_db: MuscleDatabase, muscle_name: str, work: Path, dest: Path, force: bool, dt_s: float
) -> Path:
    """Build ``dest`` (an .fmu path) for one muscle, using ``work`` as scratch space."""
    FmuBuilder = _require_pythonfmu()
    module = naming.module_name(muscle_name)
    staging = work / f"vmfmu_{module}"
    report = export_blocks(muscle_db, staging, muscle_names=[muscle_name], force=force)
    module = report.modules.get(muscle_name, module)
    block_class = naming.class_name(module)
    module_file = staging / f"{module}.py"
    block_text = module_file.read_text(encoding="utf-8")
    digest = hashlib.sha256((block_text + report.core_hash + repr(dt_s)).encode("utf-8")).hexdigest()[:10]
    package = f"vmfmu_{module}_{digest}"
    package_dir = work / package
    os.replace(staging, package_dir)
    for junk in package_dir.rglob("__pycache__"):
        shutil.rmtree(junk, ignore_errors=True)

    literal = _load_parameters_literal(package_dir / f"{module}.py")
    row = _muscle_row(muscle_db, muscle_name)
    fes = literal.get("recruitment_mode") == "fes"
    version = _vm_studio_version()
    rest_path_m = float(literal["l0t_m"]) + float(literal["l0_m"])
    config: dict[str, Any] = {
        "package": package,
        "module": module,
        "block_class": block_class,
        "muscle": muscle_name,
        "fes": fes,
        "dt_s": float(dt_s),
        "dt_range_s": list(variable_ranges()["dt_s"]),
        "min_step_s": float(MIN_STEP_S),
        "stimulus_max_pps": float(STIMULUS_MAX_PPS),
        "initial_path_length_m": rest_path_m,
        "description": (
            f"Virtual Muscle musculotendon block '{printable_text(muscle_name)}' (Cheng, Brown & Loeb "
            f"2000), exported by VM Studio {version}; recruitment {literal.get('recruitment_mode')}; "
            f"F0 {float(literal['f0_n']):.6g} N. FMI 2.0 inputs: the values set before doStep(t, h) are "
            "the inputs at t, held over the step; internal step dt_s. Needs Python 3 with numpy at run "
            "time."
        ),
        "author": "VM Studio",
        "version": version,
        "parameters": [
            (name, float(literal[name]), VARIABLE_UNITS[name], text, *variable_ranges()[name])
            for name, text in _SETTABLE
        ],
        "constants": [
            ("pcsa_cm2", float(literal["pcsa_cm2"]), "cm2", "physiological cross-sectional area (cm^2)"),
            ("ur", float(literal["ur"]), "1", "activation at which all motor units are recruited, Ur"),
            ("muscle_mass_kg", float(row.mass_g) / 1000.0, "kg", "muscle mass as entered (kg)"),
            ("path_lmax_m", float(row.path_lmax_cm) / 100.0, "m", "maximal musculotendon path length (m)"),
        ],
        "integers": [
            ("n_units", len(literal["units"]["unit_type_index"]), "number of simulated motor units"),
            ("n_fiber_types", len(literal["type_names"]), "number of fibre types in the muscle"),
        ],
    }
    model_class = _safe_model_class(module)
    script = work / f"{package}_slave.py"
    script.write_text(_slave_source(config, model_class), encoding="utf-8")
    built = work / f"{module}.fmu"
    with _ImportSandbox():
        FmuBuilder.build_FMU(script, dest=built, project_files=[package_dir])
    from pythonfmu import __version__ as pythonfmu_version

    starts = {"dt_s": float(dt_s), "path_length_m": rest_path_m}
    starts.update({entry[0]: entry[1] for entry in config["parameters"] + config["constants"]})
    limits = variable_ranges(BlockParameters.from_literal(literal).path_length_range_m)
    _rewrite_fmu(built, f"{FMU_GENERATOR} {version} (PythonFMU {pythonfmu_version})", starts, limits)
    return built


def build_fmu(
    muscle_db: MuscleDatabase,
    muscle_name: str,
    output_dir: str | os.PathLike[str],
    force: bool = False,
    dt_s: float = DEFAULT_DT_S,
) -> Path:
    """Build the FMU of one muscle into ``output_dir``; returns its path (see :func:`export_fmus`)."""
    return export_fmus(muscle_db, output_dir, [muscle_name], force=force, dt_s=dt_s)[0]


def export_fmus(
    muscle_db: MuscleDatabase,
    output_dir: str | os.PathLike[str],
    muscle_names: Iterable[str] | None = None,
    force: bool = False,
    dt_s: float = DEFAULT_DT_S,
    replace: bool = False,
) -> list[Path]:
    """Write one FMI 2.0 co-simulation FMU per muscle into ``output_dir`` (``<module>.fmu``).

    Parameters
    ----------
    muscle_db : MuscleDatabase
        The loaded muscle database (with its fibre-type database).
    output_dir : path
        Folder for the FMUs (created if missing; its parent must exist). An existing ``<module>.fmu``
        written by VM Studio is replaced only with ``replace`` (``--update``: the same rule as a Python
        export, which is never written over an existing one); any other existing file of that name is a
        refusal.
    muscle_names : iterable of str, optional
        Muscles to export (all when None).
    force : bool
        As :func:`vm_studio.export.package.export_blocks`: a muscle whose block would depend on a
        validation error is refused (nothing is built from invalid parameters).
    replace : bool
        Replace existing VM Studio FMUs of these muscles (each swapped in atomically).
    dt_s : float
        Default internal step of the FMUs in s (the ``dt_s`` parameter; 1 ms), in the core's DT_RANGE_S.

    Returns
    -------
    list of Path
        The FMU files, in the order of ``muscle_names`` (database order when None).

    Raises
    ------
    ExportError
        pythonfmu missing, validation errors, unknown muscles, name clashes, unwritable folder, or a
        file in the way. All FMUs are built in a scratch folder first; nothing is written on a refusal.
    """
    low, high = DT_RANGE_S
    if not (isinstance(dt_s, int | float) and not isinstance(dt_s, bool) and low <= dt_s <= high):
        raise ExportError(f"The internal step dt_s must be in {low:g}..{high:g} s, got {dt_s!r}.")
    _require_pythonfmu()
    output_dir = Path(output_dir).absolute()
    if output_dir.exists() and not output_dir.is_dir():
        raise ExportError(f"Cannot export to {output_dir}: it exists and is not a folder.")
    if not output_dir.parent.is_dir():
        raise ExportError(f"Cannot export to {output_dir}: the folder {output_dir.parent} does not exist.")
    names = [m.name for m in muscle_db.muscles] if muscle_names is None else list(dict.fromkeys(muscle_names))
    if not names:
        raise ExportError("No muscles selected for FMU export.")
    known = {m.name for m in muscle_db.muscles}
    missing = [n for n in names if n not in known]
    if missing:
        raise ExportError("No muscle of that name in the database.", [f"{n!r}" for n in missing])
    modules = {n: naming.module_name(n) for n in names}
    clashes = sorted({m for m in modules.values() if list(modules.values()).count(m) > 1})
    if clashes:
        raise ExportError(
            "Two muscles give the same FMU file name.",
            [f"{m}.fmu: " + ", ".join(repr(n) for n in names if modules[n] == m) for m in clashes],
        )
    targets = {n: output_dir / f"{modules[n]}.fmu" for n in names}
    in_the_way = [str(p) for p in targets.values() if p.exists() and not is_vm_studio_fmu(p)]
    if in_the_way:
        raise ExportError("Files that VM Studio did not write are in the way (move them first).", in_the_way)
    existing = [str(p) for p in targets.values() if p.exists()]
    if existing and not replace:
        raise ExportError(
            "These FMUs exist already; nothing was written. Rebuild them with --update (or choose a new "
            "folder).",
            existing,
        )

    with tempfile.TemporaryDirectory(prefix="vm_studio_fmu_") as tmp:
        work = Path(tmp)
        built = {}
        for name in names:
            scratch = work / modules[name]
            scratch.mkdir()
            built[name] = _build_one(muscle_db, name, scratch, targets[name], force, dt_s)
        try:
            output_dir.mkdir(exist_ok=True)
            for name in names:
                staged = targets[name].with_name(f".{targets[name].name}.tmp")
                shutil.copyfile(built[name], staged)
                os.replace(staged, targets[name])
        except OSError as exc:
            raise ExportError(f"Cannot write the FMUs to {output_dir}: {exc.strerror or exc}") from exc
    return [targets[n] for n in names]
