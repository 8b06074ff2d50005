"""A fit built in memory from an editor's databases and loaded recordings (docs/fitting.md "In the editors").

The editors' "Fit to data…" dialog fits one fibre type (isolated-fibre recordings) or one muscle
(whole-muscle recordings) of the databases being edited, saved or not. This module is its Qt-free half:

- :func:`load_recording` reads a recording CSV with the fit file's reader
  (:func:`vm_studio.study.fitfile.read_recording`: units in every column name, the same ranges) and says
  what was read;
- :func:`fiber_candidates` / :func:`muscle_candidates` list the parameters that can be estimated, by the
  names fit files use (docs/fitting.md "Parameters"), each with its start (the database's value) and
  default bounds inside the parameter's valid range;
- :func:`check_choice` checks one parameter's start and bounds as a fit file's would be checked;
- :func:`build_fit` makes the :class:`~vm_studio.study.fitfile.Fit` that
  :func:`vm_studio.study.fit.fit_to_data` runs, from *copies* of the databases (the editor may go on
  changing its own while the fit runs);
- :func:`fiber_changes` / :func:`fitted_muscle` turn estimates into what an editor applies in one undo
  step (a change list for ``commands.ApplyChanges``, a muscle row for ``commands.ReplaceMuscle``);
- :func:`run_fit` and :func:`write_report` are what the dialog runs off the GUI thread: the fit with a
  :class:`FitControl` (progress in, Cancel out), and the CLI's output folder, each returning a
  :class:`FitOutcome` instead of raising.

Guarantees: every function leaves the databases it is given unchanged; every refusal is a ``ValueError``
whose text is one line for the user.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vm_studio.model import derived, schema
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import Muscle, MuscleDatabase
from vm_studio.model.scaling import Change
from vm_studio.study.fit_model import apply_fit_values
from vm_studio.study.fitfile import (
    DEFAULT_FIBER_DT_S,
    DEFAULT_MAX_EVALUATIONS,
    DEFAULT_MUSCLE_DT_S,
    REQUIRED,
    Experiment,
    Fit,
    FitParameter,
    force_scales,
    read_recording,
)
from vm_studio.study.parameters import FIBER_TYPE_KEYS, MUSCLE_KEYS, VariedParameter

__all__ = [
    "Candidate",
    "Choice",
    "FitControl",
    "FitOutcome",
    "Recording",
    "build_fit",
    "check_choice",
    "default_bounds",
    "fiber_candidates",
    "fiber_changes",
    "fitted_muscle",
    "load_recording",
    "muscle_candidates",
    "parameter_label",
    "run_fit",
    "write_report",
]

#: Fibre-type keys that do not act on the isolated-fibre protocol (its frequency is in units of f0.5;
#: fmin and fmax shape the recruitment of a whole muscle; ch0..ch3 give the energy, not the force).
_NOT_IN_FIBER_PROTOCOL = ("f_half_pps", "fmin_f05", "fmax_f05", "ch0", "ch1", "ch2", "ch3")
#: Default bounds: the start divided and multiplied by this (then kept inside the valid range).
BOUND_FACTOR = 2.0


@dataclass(frozen=True)
class Recording:
    """One recording as read: columns in the model's units (``time_s``, ``force_f0`` / ``force_n``, ...)."""

    path: Path
    kind: str
    columns: dict[str, np.ndarray]
    sha256: str

    @property
    def rows(self) -> int:
        return int(self.columns["time_s"].size)

    @property
    def column_names(self) -> tuple[str, ...]:
        return tuple(self.columns)

    @property
    def time_span_s(self) -> tuple[float, float]:
        t = self.columns["time_s"]
        return float(t[0]), float(t[-1])

    def summary(self) -> str:
        """One line: rows, columns and time span, e.g. ``151 rows; time_s, …, force_f0; 0 to 0.3 s``."""
        t0, t1 = self.time_span_s
        return f"{self.rows} rows; {', '.join(self.column_names)}; {t0:.4g} to {t1:.4g} s"


def load_recording(path: str | Path, kind: str) -> Recording:
    """Read a recording CSV of an experiment of ``kind`` (``fiber`` or ``muscle``).

    Raises
    ------
    ValueError
        The reader's one-line message (file, line or column, what was expected).
    """
    if kind not in REQUIRED:
        raise ValueError(f"unknown kind of experiment {kind!r}; expected fiber or muscle")
    p = Path(path)
    columns, sha = read_recording(p, kind, p.name)
    return Recording(p, kind, columns, sha)


@dataclass(frozen=True)
class Candidate:
    """A parameter the dialog offers: its fit-file name, label, unit, start and default bounds.

    ``tied`` and ``balance`` are as in :class:`~vm_studio.study.fitfile.FitParameter` and
    :class:`~vm_studio.study.parameters.VariedParameter`; ``note`` says what a tied parameter moves."""

    name: str
    label: str
    unit: str
    group: str
    start: float
    lower: float
    upper: float
    description: str = ""
    tied: tuple[str, ...] = ()
    balance: str | None = None
    note: str = ""


@dataclass(frozen=True)
class Choice:
    """A ticked candidate with the start and bounds the user gave."""

    candidate: Candidate
    start: float
    lower: float
    upper: float


def _valid_range(name: str) -> schema.Param | None:
    """The schema row bounding ``name`` (None for fractions and PCSA, checked separately)."""
    key = name.rsplit(".", 1)[-1]
    if name.startswith("composition.") or key == "pcsa_cm2":
        return None
    return schema.param(key)


def default_bounds(name: str, start: float) -> tuple[float, float]:
    """Bounds around ``start``: start / 2 to start × 2 (mirrored for a negative start), for a start of 0
    the parameter's physiological range (else ±1), fractions 0 to 1; always inside the valid range
    (docs/fitting.md "Parameters") and containing ``start``."""
    if name.startswith("composition."):
        return 0.0, 1.0
    p = _valid_range(name)
    if start > 0:
        lo, hi = start / BOUND_FACTOR, start * BOUND_FACTOR
    elif start < 0:
        lo, hi = start * BOUND_FACTOR, start / BOUND_FACTOR
    elif p is not None and p.typical is not None:
        lo, hi = p.typical
    else:
        lo, hi = -1.0, 1.0
    if p is not None:
        lo, hi = _inside(p, lo, start), _inside(p, hi, start)
    lo, hi = min(lo, start), max(hi, start)
    if not lo < hi:  # a start at a bound of the valid range
        span = abs(start) or 1.0
        lo, hi = (start, start + span) if p is None or p.in_bounds(start + span) else (start - span, start)
    return _tidy(lo), _tidy(hi)


def _inside(p: schema.Param, value: float, start: float) -> float:
    """``value`` moved towards ``start`` until it satisfies the parameter's bounds."""
    for t in (0.0, 0.5, 0.9, 0.99, 1.0):
        trial = value + (start - value) * t
        if p.in_bounds(trial):
            return trial
    return start


def _tidy(x: float) -> float:
    """``x`` at 4 significant digits (bounds read better so); 0 stays 0."""
    return float(f"{x:.4g}")


def parameter_label(name: str) -> str:
    """A short label of a fit parameter's name: its symbol (``Tf1`` for ``fiber_type.F.tf1_ms``,
    ``c1`` for ``globals.c1``), ``PCSA``, ``S fraction`` for ``composition.S.fraction``."""
    parts = name.split(".")
    if parts[0] == "composition" and len(parts) >= 3:
        return f"{'.'.join(parts[1:-1])} fraction"
    if parts[-1] == "pcsa_cm2":
        return "PCSA"
    try:
        return schema.param(parts[-1]).symbol
    except KeyError:
        return name


def _candidate(name: str, start: float, group: str, **extra) -> Candidate:
    key = name.rsplit(".", 1)[-1]
    p = _valid_range(name)
    label = parameter_label(name)
    unit = p.unit if p is not None else ("cm²" if key == "pcsa_cm2" else "")
    description = p.description if p is not None else ""
    lo, hi = default_bounds(name, start)
    return Candidate(name, label, unit, group, float(start), lo, hi, description, **extra)


def fiber_candidates(fiber_db: FiberTypeDatabase, type_name: str) -> list[Candidate]:
    """The parameters an isolated-fibre fit of ``type_name`` can estimate: V0.5 and f0.5 with the
    editor's auto-scaling (tied, spec 2.2 and 2.3), the type's coefficients that act on the protocol,
    and the globals. Starts are the database's values."""
    ft = fiber_db.type_by_name(type_name)
    values = ft.values
    out = [
        _candidate(
            f"scaled.{type_name}.v_half_l0_per_s",
            float(values["v_half_l0_per_s"]),
            "Scaled (tied)",
            tied=("scaled", type_name, "v_half_l0_per_s"),
            note="moves Vmax, bV, ch0 and ch3 with it",
        ),
        _candidate(
            f"scaled.{type_name}.f_half_pps",
            float(values["f_half_pps"]),
            "Scaled (tied)",
            tied=("scaled", type_name, "f_half_pps"),
            note="moves Tf1..Tf4 with it",
        ),
    ]
    for key in FIBER_TYPE_KEYS:
        if key in _NOT_IN_FIBER_PROTOCOL or schema.param(key).kind != "float":
            continue
        note = "V0.5 follows it" if key in ("vmax_l0_per_s", "cv0", "cv1") else ""
        group = f"{type_name}: {schema.param(key).element or schema.param(key).group}"
        out.append(_candidate(f"fiber_type.{type_name}.{key}", float(values[key]), group, note=note))
    for p in schema.GLOBALS:
        if p.kind == "float":
            out.append(_candidate(f"globals.{p.key}", float(fiber_db.globals[p.key]), "Globals"))
    return out


def muscle_candidates(muscle_db: MuscleDatabase, muscle_name: str) -> list[Candidate]:
    """The parameters a whole-muscle fit of ``muscle_name`` can estimate in the muscle editor: its
    columns, its PCSA (tied: sets the mass, spec 3.2) and the PCSA fractions of its fibre types but the
    last, which takes 1 minus the others (``balance``, spec 4.1). Starts are the database's values."""
    muscle = muscle_db.muscle(muscle_name)
    out = [
        _candidate(
            "muscle.pcsa_cm2",
            derived.pcsa_cm2(muscle),
            "Muscle",
            tied=("pcsa",),
            note="sets the mass to PCSA × 1.06 g/cm³ × L0",
        )
    ]
    out += [_candidate(f"muscle.{key}", float(getattr(muscle, key)), "Muscle") for key in MUSCLE_KEYS]
    types = [t for t, c in muscle.composition.items() if c.n_units > 0]
    if len(types) > 1:
        rest = types[-1]
        for t in types[:-1]:
            out.append(
                _candidate(
                    f"composition.{t}.fraction",
                    float(muscle.composition[t].fraction),
                    "Composition",
                    balance=rest,
                    note=f"{rest} takes 1 minus the other fractions; units re-apportioned",
                )
            )
    return out


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def check_choice(candidate: Candidate, start: float, lower: float, upper: float) -> None:
    """Refuse bounds and a start a fit file would refuse (docs/fitting.md "Parameters").

    Raises
    ------
    ValueError
        One line naming the parameter and what is expected.
    """
    name = candidate.name
    for what, x in (("start", start), ("lower", lower), ("upper", upper)):
        if not math.isfinite(x):
            raise ValueError(f"{name}: {what} must be a finite number")
    if not lower < upper:
        raise ValueError(f"{name}: lower ({_fmt(lower)}) must be below upper ({_fmt(upper)})")
    p = _valid_range(name)
    if p is not None:
        for what, x in (("lower", lower), ("upper", upper)):
            if not p.in_bounds(x):
                raise ValueError(f"{name}: {what}: {p.bound_error(x)}")
    elif name.startswith("composition.") and not (lower >= 0.0 and upper <= 1.0):
        raise ValueError(f"{name}: a fraction's bounds must lie in [0, 1]")
    elif candidate.tied == ("pcsa",) and not lower > 0.0:
        raise ValueError(f"{name}: PCSA must be > 0 cm², so lower must be > 0")
    if not lower <= start <= upper:
        raise ValueError(
            f"{name}: start {_fmt(start)} lies outside the bounds [{_fmt(lower)}, {_fmt(upper)}]"
        )


def _experiment_name(path: Path, taken: set[str]) -> str:
    base = re.sub(r"[^A-Za-z0-9_.-]+", "_", path.stem).strip("._") or "experiment"
    name, k = base, 2
    while name in taken:
        name, k = f"{base}_{k}", k + 1
    taken.add(name)
    return name


def build_fit(
    kind: str,
    target: str,
    fiber_db: FiberTypeDatabase,
    muscle_db: MuscleDatabase | None,
    recordings: Sequence[Recording],
    choices: Sequence[Choice],
    *,
    fiber_db_path: Path | None = None,
    muscle_db_path: Path | None = None,
    max_evaluations: int = DEFAULT_MAX_EVALUATIONS,
    dt_s: float | None = None,
    lmax_l0: float = 1.3,
    scheme: str = "auto",
) -> Fit:
    """The fit of ``target`` (a fibre type for ``kind`` ``fiber``, a muscle of ``muscle_db`` for
    ``muscle``) to ``recordings`` over ``choices``, on copies of the databases.

    Every recording is one experiment of the whole recording (no time window), named after its file;
    steps of ``dt_s`` (default 0.1 ms for fibres, 1 ms for muscles), ``lmax_l0`` (fibres) and ``scheme``
    (muscles) as in a fit file. ``fiber_db_path`` / ``muscle_db_path`` are only recorded in the report.

    Raises
    ------
    ValueError
        No recording, a recording of the other kind, no parameter, a parameter listed twice or refused
        by :func:`check_choice`, PCSA together with the mass, or no more samples than parameters.
    """
    if kind not in ("fiber", "muscle"):
        raise ValueError(f"unknown kind of fit {kind!r}; expected fiber or muscle")
    if not recordings:
        raise ValueError("load at least one recording")
    if not choices:
        raise ValueError("tick at least one parameter to estimate")
    for rec in recordings:
        if rec.kind != kind:
            raise ValueError(f"{rec.path.name} was read as a {rec.kind} recording, not a {kind} recording")
    names = [c.candidate.name for c in choices]
    if len(set(names)) != len(names):
        raise ValueError("a parameter is ticked twice")
    if "muscle.pcsa_cm2" in names and "muscle.mass_g" in names:
        raise ValueError("muscle.pcsa_cm2 sets the mass: tick either it or muscle.mass_g")
    for c in choices:
        check_choice(c.candidate, c.start, c.lower, c.upper)
    if kind == "fiber":
        fiber_copy = fiber_db.copy()
        fiber_copy.type_by_name(target)  # KeyError -> refused below
        muscle_copy = None
    else:
        if muscle_db is None:
            raise ValueError("a whole-muscle fit needs a muscle database")
        muscle_copy = muscle_db.copy(deep_fiber_db=True)
        fiber_copy = muscle_copy.fiber_db
        if not target or sum(m.name == target for m in muscle_copy.muscles) != 1:
            raise ValueError(f"the muscle to fit needs a unique, non-empty name (got {target!r})")
    taken: set[str] = set()
    experiments = []
    for rec in recordings:
        used = np.ones(rec.rows, dtype=bool)
        if "weight" in rec.columns:
            used &= rec.columns["weight"] > 0.0
        if not used.any():
            raise ValueError(f"{rec.path.name}: every sample has weight 0")
        experiments.append(
            Experiment(
                _experiment_name(rec.path, taken),
                kind,
                target,
                rec.path,
                rec.sha256,
                {k: v.copy() for k, v in rec.columns.items()},
                used,
                dt_s
                if dt_s is not None
                else (DEFAULT_FIBER_DT_S if kind == "fiber" else DEFAULT_MUSCLE_DT_S),
                lmax_l0,
                scheme,
            )
        )
    parameters = tuple(_fit_parameter(c) for c in choices)
    n = sum(int(e.used.sum()) for e in experiments)
    if n <= len(parameters):
        raise ValueError(f"the recordings give {n} samples for {len(parameters)} parameters; load more data")
    scale = force_scales(experiments, fiber_copy, muscle_copy)
    digest = hashlib.sha256(
        "\n".join([kind, target, *(e.data_sha256 for e in experiments), *names]).encode()
    ).hexdigest()
    return Fit(
        path=None,
        sha256=digest,
        fiber_db_path=fiber_db_path,
        muscle_db_path=muscle_db_path,
        fiber_db=fiber_copy,
        muscle_db=muscle_copy,
        experiments=tuple(experiments),
        parameters=parameters,
        max_evaluations=max_evaluations,
        comments=f"Fitted in the {'fibre-type' if kind == 'fiber' else 'muscle'} editor: {target}",
        force_scale=scale,
    )


def _fit_parameter(choice: Choice) -> FitParameter:
    c = choice.candidate
    if c.tied:
        varied = None
    else:
        parts = c.name.split(".")
        target = (parts[0], *([".".join(parts[1:-1]), parts[-1]] if len(parts) > 2 else parts[1:]))
        varied = VariedParameter(c.name, tuple(target), "float", balance=c.balance)
    return FitParameter(c.name, choice.lower, choice.upper, choice.start, varied, c.unit, c.tied)


def fiber_changes(db: FiberTypeDatabase, fit: Fit, values: Sequence[float]) -> list[Change]:
    """The value changes that put ``values`` (one per parameter of ``fit``, a fibre-type fit) into ``db``
    as it is now: every numeric fibre-type value and global that applying them to a copy of ``db`` changes
    (the tied and recomputed ones included), for ``commands.ApplyChanges`` (one undo step)."""
    fitted = db.copy()
    apply_fit_values(fitted, None, fit.parameters, [float(v) for v in values], ())
    changes: list[Change] = []
    for p in schema.GLOBALS:
        old, new = db.globals[p.key], fitted.globals[p.key]
        if p.kind == "float" and old != new:
            changes.append(Change(None, p.key, float(old), float(new)))
    for index, (now, then) in enumerate(zip(db.types, fitted.types, strict=True)):
        for key in schema.FIBER_TYPE_KEYS:
            if schema.param(key).kind == "float" and now[key] != then[key]:
                changes.append(Change(index, key, float(now[key]), float(then[key])))
    return changes


def fitted_muscle(db: MuscleDatabase, fit: Fit, values: Sequence[float]) -> tuple[int, Muscle]:
    """The row of ``fit``'s muscle in ``db`` and that muscle, as it is now, with ``values`` applied (a
    whole-muscle fit), for ``commands.ReplaceMuscle`` (one undo step). The row is found by name.

    Raises
    ------
    ValueError
        When ``db`` no longer holds exactly one muscle of that name, or the values cannot be applied.
    """
    (name,) = fit.muscles
    rows = [i for i, m in enumerate(db.muscles) if m.name == name]
    if len(rows) != 1:
        raise ValueError(f"the muscle database no longer holds one muscle named {name!r}")
    fitted = db.copy(deep_fiber_db=True)
    apply_fit_values(fitted.fiber_db, fitted, fit.parameters, [float(v) for v in values], fit.muscles)
    return rows[0], fitted.muscles[rows[0]].copy()


@dataclass
class FitControl:
    """Shared by a caller and the thread running :func:`run_fit`: the latest
    :class:`~vm_studio.study.fit.FitProgress` (written by the fit) and the Cancel request (read by it
    after every evaluation round)."""

    progress: Any = None
    stop: bool = False

    def set_progress(self, progress: Any) -> None:
        self.progress = progress

    def should_stop(self) -> bool:
        return self.stop


@dataclass
class FitOutcome:
    """What :func:`run_fit` / :func:`write_report` hand back: the result, or the one-line reason there is
    none (``error``)."""

    result: Any = None
    error: str = ""


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def run_fit(fit: Fit, control: FitControl, **options: Any) -> FitOutcome:
    """:func:`vm_studio.study.fit.fit_to_data` of ``fit`` (nothing written) with ``control``'s progress
    and Cancel hooks and ``options`` (client, scheduler, workers, starts). Never raises an
    ``Exception``: a failure is the outcome's one-line ``error``; a cancelled fit is a result with the
    status ``cancelled``."""
    from vm_studio.study.fit import fit_to_data

    try:
        result = fit_to_data(
            fit, None, progress=control.set_progress, should_stop=control.should_stop, **options
        )
    except Exception as exc:  # every failure becomes one line for the user
        return FitOutcome(None, _one_line(exc))
    return FitOutcome(result)


def write_report(folder: str | Path, fit: Fit, result: Any, started_utc: str) -> FitOutcome:
    """Write the CLI's output folder for ``result`` (docs/fitting.md "Outputs": report.md, estimates,
    plots, fitted databases); the outcome's ``result`` lists one line per file group written. A folder
    holding a fit already is refused (``error``), nothing is overwritten."""
    from vm_studio.study.fit_output import FitOutput

    try:
        return FitOutcome(FitOutput(folder, fit).write_all(result, started_utc))
    except Exception as exc:  # a refused folder, a failed write: one line
        return FitOutcome(None, _one_line(exc))
