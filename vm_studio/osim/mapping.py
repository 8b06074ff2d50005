"""From OpenSim muscle properties to a VM Studio muscle row (spec 1.1 FSE, 3.1, 3.2). No OpenSim here.

Mapping (lengths m -> cm, forces N)
-----------------------------------
- **L0** = ``optimal_fiber_length``; with ``pennation="cosine"`` L0 = optimal_fiber_length ·
  cos(``pennation_angle_at_optimal``), the fibre length projected on the line of action (Virtual Muscle
  has no pennation, spec 5.3).
- **L0T** = ``tendon_slack_length`` / r, where r (``tendon_ratio``) is the normalised tendon length
  LT (in L0T) at which the database's tendon curve FSE(LT) = cT·kT·softplus((LT − LrT)/kT) carries
  ``slack_force_f0`` (default 1 % F0): the slack length of OpenSim is where the tendon starts to carry
  force, VM's L0T is the tendon length at F0 (spec 0, 1.1 item 1). Human/feline globals give r = 0.952103.
- **PCSA** = ``max_isometric_force`` / specific tension (fibre-type database), cm²; **mass** = PCSA · L0 ·
  1.06 g/cm³, so that the editor's derived PCSA and F0 (spec 3.2) give back PCSA and max_isometric_force.
- **path Lmax** = the maximal musculotendon length over the model's coordinate ranges
  (:mod:`vm_studio.osim.path_lmax`).
- **composition**: given per muscle, or :func:`default_composition`; **Ur** = 0.8 (VM default, spec 3.1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from vm_studio.model.apportion import apportion
from vm_studio.model.derived import MUSCLE_DENSITY_G_PER_CM3
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import Muscle, TypeComposition

PENNATION_MODES = ("ignore", "cosine")
DEFAULT_SLACK_FORCE_F0 = 0.01
"""Tendon force (F0) that defines the slack length when the tendon ratio is derived (1 % F0)."""
DEFAULT_UR = 0.8
DEFAULT_UNITS_PER_TYPE = 5
TENDON_RATIO_RANGE = (0.5, 1.0)
"""Accepted slack/L0T ratios: the slack length is never longer than the tendon at F0 (1.0 = use the
slack length as L0T, as databases built before this importer did)."""
SIGNIFICANT_DIGITS = 12
"""Imported values are rounded to 12 significant digits (13.4, not 13.400000000000002)."""


@dataclass(frozen=True)
class OpenSimMuscle:
    """What the importer reads from one OpenSim muscle (SI units as in the .osim file).

    Attributes
    ----------
    name, class_name : str
        OpenSim name and concrete class (e.g. ``Thelen2003Muscle``).
    max_isometric_force_n, optimal_fiber_length_m, tendon_slack_length_m : float
    pennation_angle_at_optimal_rad : float
    path_lmax_m : float
        Maximal musculotendon length over the coordinate ranges.
    path_lmax_text : str
        Where that maximum is and how it was found (for the comments).
    """

    name: str
    class_name: str
    max_isometric_force_n: float
    optimal_fiber_length_m: float
    tendon_slack_length_m: float
    pennation_angle_at_optimal_rad: float
    path_lmax_m: float
    path_lmax_text: str = ""


@dataclass(frozen=True)
class CompositionEntry:
    """One fibre type of a muscle: fraction of the whole-muscle PCSA and number of motor units."""

    type_name: str
    fraction: float
    n_units: int = DEFAULT_UNITS_PER_TYPE


@dataclass(frozen=True)
class ImportOptions:
    """Options of the importer (docs/opensim.md).

    Attributes
    ----------
    pennation : {"ignore", "cosine"}
        ``ignore``: L0 = optimal_fiber_length (default); ``cosine``: L0 = optimal_fiber_length·cos(alpha0).
    tendon_ratio : float or None
        slack/L0T. None (default): derived from the FSE curve at ``slack_force_f0``.
    slack_force_f0 : float
        Tendon force (F0) at the slack length, used when ``tendon_ratio`` is None.
    ur : float
        Ur of every imported muscle (spec 3.1, 4.3).
    """

    pennation: str = "ignore"
    tendon_ratio: float | None = None
    slack_force_f0: float = DEFAULT_SLACK_FORCE_F0
    ur: float = DEFAULT_UR
    units_per_type: int = DEFAULT_UNITS_PER_TYPE

    def __post_init__(self) -> None:
        if self.pennation not in PENNATION_MODES:
            raise ValueError(f"pennation must be one of {', '.join(PENNATION_MODES)}, got {self.pennation!r}")
        lo, hi = TENDON_RATIO_RANGE
        if self.tendon_ratio is not None and not (
            math.isfinite(self.tendon_ratio) and lo <= self.tendon_ratio <= hi
        ):
            raise ValueError(
                f"tendon ratio (slack length / L0T) must lie in [{lo:g}, {hi:g}], got {self.tendon_ratio!r}"
            )
        if not (math.isfinite(self.slack_force_f0) and 0.0 < self.slack_force_f0 < 1.0):
            raise ValueError(f"slack force must lie in (0, 1) F0, got {self.slack_force_f0!r}")
        if not (math.isfinite(self.ur) and 0.0 < self.ur < 1.0):
            raise ValueError(f"Ur must lie in (0, 1), got {self.ur!r}")


@dataclass
class MappedMuscle:
    """A VM muscle row and the explanation of each of its numbers."""

    muscle: Muscle
    notes: list[str] = field(default_factory=list)


def rounded(value: float, digits: int = SIGNIFICANT_DIGITS) -> float:
    """``value`` rounded to ``digits`` significant digits (0 and non-finite values unchanged)."""
    if value == 0.0 or not math.isfinite(value):
        return value
    return float(f"{value:.{digits - 1}e}")


def tendon_length_at_force_l0t(globals_: Mapping[str, float], force_f0: float) -> float:
    """LT (units of L0T) at which FSE(LT) = cT·kT·softplus((LT − LrT)/kT) equals ``force_f0`` (spec 1.1).

    The inverse LT = LrT + kT·ln(exp(F/(cT·kT)) − 1), computed without overflow. With cT 27.8, kT 0.0047,
    LrT 0.964 and F = 0.01 F0: LT = 0.952103.

    Raises
    ------
    ValueError
        If cT·kT <= 0 or the force is not positive.
    """
    ct, kt, lrt = float(globals_["ct"]), float(globals_["kt"]), float(globals_["lrt"])
    if not (ct * kt > 0.0 and math.isfinite(ct * kt)):
        raise ValueError(f"the tendon curve needs cT > 0 and kT > 0, got cT {ct:g}, kT {kt:g}")
    if not force_f0 > 0.0:
        raise ValueError(f"tendon force must be > 0 F0, got {force_f0!r}")
    y = force_f0 / (ct * kt)
    inner = y + math.log(-math.expm1(-y)) if y > 30.0 else math.log(math.expm1(y))
    return lrt + kt * inner


def tendon_ratio(fiber_db: FiberTypeDatabase, options: ImportOptions) -> float:
    """slack/L0T: ``options.tendon_ratio`` or the FSE length at ``options.slack_force_f0``."""
    if options.tendon_ratio is not None:
        return float(options.tendon_ratio)
    return tendon_length_at_force_l0t(fiber_db.globals, options.slack_force_f0)


def default_composition(
    fiber_db: FiberTypeDatabase, units_per_type: int = DEFAULT_UNITS_PER_TYPE
) -> list[CompositionEntry]:
    """50/50 of the two highest-rank named types (ties: database order), ``units_per_type`` units each.

    For the shipped human and feline databases this is S and F: the lowest-rank super-slow SS type is
    meant for triceps-surae-like muscles only (paper Appendix B, spec 1.4). A database with one named
    type gives 100 % of it.

    Raises
    ------
    ValueError
        If the database has no named fibre type.
    """
    named = [i for i in fiber_db.sorted_by_rank() if fiber_db.types[i].name]
    if not named:
        raise ValueError("the fibre-type database has no named fibre type to compose muscles from")
    chosen = sorted(named[-2:])  # the two highest ranks, shown in database order
    fraction = 1.0 / len(chosen)
    return [CompositionEntry(fiber_db.types[i].name, fraction, units_per_type) for i in chosen]


def _composition_text(entries: Sequence[CompositionEntry]) -> str:
    return ", ".join(f"{e.type_name} {e.fraction:g} ({e.n_units} units)" for e in entries)


def map_muscle(
    source: OpenSimMuscle,
    fiber_db: FiberTypeDatabase,
    options: ImportOptions,
    model_label: str,
    composition: Sequence[CompositionEntry] | None = None,
    composition_origin: str = "",
) -> MappedMuscle:
    """The VM muscle row of one OpenSim muscle (mapping in the module docstring; spec 3.1, 3.2).

    Parameters
    ----------
    source : OpenSimMuscle
    fiber_db : FiberTypeDatabase
        Supplies the specific tension, the tendon globals and the fibre types.
    options : ImportOptions
    model_label : str
        Model file name used in the comments (e.g. ``arm26.osim``).
    composition : sequence of CompositionEntry, optional
        None: :func:`default_composition`.
    composition_origin : str
        Where ``composition`` came from (e.g. ``"comp.csv line 3-4"``), for the comments.

    Raises
    ------
    ValueError
        Naming the muscle and the OpenSim property when a property cannot be mapped (a force, fibre or
        slack length <= 0, a pennation angle outside [0, 90) deg). A path too short for its tendon is
        left to validation (fascicle Lmax <= 0 is an error of ``vm-studio check``).
    """
    label = f"muscle {source.name!r} of {model_label}"
    for prop, value in (
        ("max_isometric_force", source.max_isometric_force_n),
        ("optimal_fiber_length", source.optimal_fiber_length_m),
        ("tendon_slack_length", source.tendon_slack_length_m),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{label}: {prop} must be > 0 to build a VM muscle, got {value!r}")
    alpha = source.pennation_angle_at_optimal_rad
    if not (math.isfinite(alpha) and 0.0 <= alpha < math.pi / 2):
        raise ValueError(f"{label}: pennation_angle_at_optimal must lie in [0, pi/2) rad, got {alpha!r}")
    st = float(fiber_db.globals["specific_tension_n_per_cm2"])
    ratio = tendon_ratio(fiber_db, options)
    lopt_cm = source.optimal_fiber_length_m * 100.0
    l0_cm = rounded(lopt_cm * math.cos(alpha) if options.pennation == "cosine" else lopt_cm)
    slack_cm = source.tendon_slack_length_m * 100.0
    l0t_cm = rounded(slack_cm / ratio)
    pcsa_cm2 = source.max_isometric_force_n / st
    mass_g = rounded(pcsa_cm2 * l0_cm * MUSCLE_DENSITY_G_PER_CM3)
    path_cm = rounded(source.path_lmax_m * 100.0)
    entries = list(composition) if composition else default_composition(fiber_db, options.units_per_type)
    comp: dict[str, TypeComposition] = {}
    for e in entries:
        rank = int(fiber_db.type_by_name(e.type_name).values["rank"])
        units = apportion(float(e.fraction), int(e.n_units), rank, "default")
        comp[e.type_name] = TypeComposition(float(e.fraction), int(e.n_units), units, "default")
    deg = math.degrees(alpha)
    if options.pennation == "cosine":
        l0_note = (
            f"L0 = optimal_fiber_length {source.optimal_fiber_length_m:.6g} m x "
            f"cos(pennation_angle_at_optimal {alpha:.6g} rad = {deg:.4g} deg) = {l0_cm:.6g} cm "
            "(--pennation cosine: fibre length projected on the line of action; Virtual Muscle has no "
            "pennation)"
        )
    else:
        l0_note = (
            f"L0 = optimal_fiber_length {source.optimal_fiber_length_m:.6g} m = {l0_cm:.6g} cm "
            f"(pennation_angle_at_optimal {alpha:.6g} rad = {deg:.4g} deg not applied: Virtual Muscle has no "
            f"pennation; --pennation cosine would give {lopt_cm * math.cos(alpha):.6g} cm)"
        )
    if options.tendon_ratio is None:
        ratio_why = (
            f"the tendon length at which FSE carries {options.slack_force_f0:g} F0 with cT "
            f"{float(fiber_db.globals['ct']):g}, kT {float(fiber_db.globals['kt']):g}, LrT "
            f"{float(fiber_db.globals['lrt']):g} of the fibre-type database"
        )
    else:
        ratio_why = "given with --tendon-ratio"
    l0t_note = (
        f"L0T = tendon_slack_length {source.tendon_slack_length_m:.6g} m / {ratio:.6f} = {l0t_cm:.6g} cm "
        f"(slack length = {ratio:.6f} L0T, {ratio_why})"
    )
    mass_note = (
        f"F0 = max_isometric_force {source.max_isometric_force_n:.6g} N; PCSA = F0 / specific tension "
        f"{st:g} N/cm^2 = {pcsa_cm2:.6g} cm^2; mass = PCSA x L0 x {MUSCLE_DENSITY_G_PER_CM3:g} g/cm^3 = "
        f"{mass_g:.6g} g"
    )
    path_note = f"path_lmax = maximal musculotendon length {path_cm:.6g} cm {source.path_lmax_text}".rstrip()
    comp_note = f"composition {_composition_text(entries)}, default apportioning, " + (
        composition_origin or "the importer's default (50/50 of the two highest-rank fibre types)"
    )
    ur_note = f"Ur {options.ur:g}" + (" (VM default)" if options.ur == DEFAULT_UR else " (given)")
    notes = [l0_note, l0t_note, mass_note, path_note, comp_note, ur_note]
    comments = (
        f"OpenSim muscle: {source.name} ({source.class_name}) of {model_label}. " + ". ".join(notes) + "."
    )
    muscle = Muscle(
        name=source.name,
        mass_g=mass_g,
        l0_cm=l0_cm,
        l0t_cm=l0t_cm,
        path_lmax_cm=path_cm,
        ur=float(options.ur),
        composition=comp,
        comments=comments,
    )
    return MappedMuscle(muscle, notes)
