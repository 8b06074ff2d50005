"""One evaluation of a fit: parameter values applied to the databases, every experiment run on the core.

:func:`evaluate` is the Dask task of a fit. It needs only a :class:`FitPayload` (the databases as text,
the recordings as arrays), so a worker on another machine needs none of the user's files. Fibre
experiments run :func:`vm_studio.core.simulate_fiber` on a grid of step ``dt_s`` that contains every
recorded time (frequency held from each recorded time to the next, length linear between them, as
``vm-studio fiber-test``); whole-muscle experiments run :class:`vm_studio.core.MuscleBlock` over the
recorded times (steps of at most ``dt_s``, inputs linear between samples, as ``vm-studio simulate``).
Residuals are ``sqrt(weight) (model - measured) / scale`` over the samples used, where the scale is 1 for
fibre experiments (force in F0) and the muscle's F0 in the database as loaded (N) for whole muscles.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np

from vm_studio.model import derived
from vm_studio.study.parameters import apply_values

__all__ = [
    "EvaluationError",
    "FitPayload",
    "apply_fit_values",
    "evaluate",
    "make_fit_payload",
    "model_forces",
]


class EvaluationError(ValueError):
    """The model could not be run at a parameter point (invalid values, a simulation error)."""


@dataclass(frozen=True)
class _ExperimentData:
    name: str
    kind: str
    target: str
    time_s: np.ndarray
    inputs: dict[str, np.ndarray]
    force: np.ndarray
    sqrt_weight: np.ndarray
    used: np.ndarray
    dt_s: float
    lmax_l0: float
    scheme: str
    scale: float


@dataclass(frozen=True)
class FitPayload:
    """The picklable data a worker needs: databases as text, experiments, parameters."""

    key: str
    fiber_text: str
    muscle_text: str | None
    experiments: tuple[_ExperimentData, ...]
    parameters: tuple
    muscles: tuple[str, ...]


def make_fit_payload(fit) -> FitPayload:
    from vm_studio.model.storage import dumps_fiber_db, dumps_muscle_db

    fiber_text = dumps_fiber_db(fit.fiber_db)
    muscle_text = None
    if fit.muscle_db is not None:
        studied = fit.muscle_db.copy()
        studied.muscles = [m for m in studied.muscles if m.name in fit.muscles]
        muscle_text = dumps_muscle_db(studied)
    experiments = []
    for e in fit.experiments:
        c = e.columns
        names = (
            ("frequency_f05", "length_l0")
            if e.kind == "fiber"
            else ("activation", "stimulus_pps", "path_length_m")
        )
        experiments.append(
            _ExperimentData(
                e.name,
                e.kind,
                e.target,
                c["time_s"],
                {n: c[n] for n in names if n in c},
                e.force,
                np.sqrt(e.weights),
                e.used,
                e.dt_s,
                e.lmax_l0,
                e.scheme,
                fit.force_scale[e.name],
            )
        )
    key = hashlib.sha256((fiber_text + "\0" + (muscle_text or "") + fit.sha256).encode()).hexdigest()
    return FitPayload(key, fiber_text, muscle_text, tuple(experiments), fit.parameters, fit.muscles)


_CACHE: dict[str, tuple] = {}


def _databases(payload: FitPayload):
    """(fibre-type database, muscle database or None) parsed once per worker and payload; copies."""
    from vm_studio.model.storage import loads_fiber_db, loads_muscle_db

    cached = _CACHE.get(payload.key)
    if cached is None:
        fiber_db = loads_fiber_db(payload.fiber_text)
        muscle_db = loads_muscle_db(payload.muscle_text, None, fiber_db) if payload.muscle_text else None
        _CACHE.clear()
        _CACHE[payload.key] = cached = (fiber_db, muscle_db)
    fiber_db, muscle_db = cached
    if muscle_db is None:
        return fiber_db.copy(), None
    copy = muscle_db.copy(deep_fiber_db=True)  # every evaluation changes its own fibre types
    return copy.fiber_db, copy


def apply_fit_values(fiber_db, muscle_db, parameters, values, muscles) -> None:
    """Set ``values`` (one per parameter) in the databases (private copies), as a study does. The scaled
    V0.5 and f0.5 are applied first with their scaling rules (spec 2.2, 2.3; scaling.scale_v_half,
    scale_f_half), then the other values, and PCSA last through the mass (mass = PCSA · 1.06 g/cm³ · L0,
    spec 3.2)."""
    from vm_studio.model import scaling
    from vm_studio.model.muscles import MuscleDatabase

    holder = muscle_db if muscle_db is not None else MuscleDatabase(fiber_db)
    rows = [i for i, m in enumerate(holder.muscles) if m.name in muscles]
    for p, v in zip(parameters, values, strict=True):  # the scaling rules first: explicit values win
        if p.tied[:1] == ("scaled",):
            index = fiber_db.type_index(p.tied[1])
            rule = scaling.scale_v_half if p.tied[2] == "v_half_l0_per_s" else scaling.scale_f_half
            scaling.apply_changes(fiber_db, rule(fiber_db, index, float(v)))
    varied = [(p.varied, v) for p, v in zip(parameters, values, strict=True) if p.varied is not None]
    if varied:
        apply_values(holder, rows, [p for p, _ in varied], [float(v) for _, v in varied])
    for p, v in zip(parameters, values, strict=True):
        if p.tied == ("pcsa",):
            for row in rows:
                m = holder.muscles[row]
                holder.set_value(row, "mass_g", float(v) * derived.MUSCLE_DENSITY_G_PER_CM3 * float(m.l0_cm))


def _fiber_force(fiber_db, e: _ExperimentData) -> np.ndarray:
    from vm_studio.core import simulate_fiber
    from vm_studio.model.compile import compile_fiber

    params = compile_fiber(fiber_db, e.target, e.lmax_l0)
    t = e.time_s
    n_steps = max(1, math.ceil((t[-1] - t[0]) / e.dt_s - 1e-9))
    uniform = np.linspace(t[0], t[-1], n_steps + 1)
    nearest = np.abs(uniform - t[np.clip(np.searchsorted(t, uniform), 0, t.size - 1)])
    before = np.abs(uniform - t[np.clip(np.searchsorted(t, uniform) - 1, 0, t.size - 1)])
    keep = np.minimum(nearest, before) > 1e-6 * e.dt_s  # no sliver steps next to a recorded time
    grid = np.union1d(uniform[keep], t)
    at = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, t.size - 1)
    f_env = e.inputs["frequency_f05"][at]  # held from each recorded time to the next
    length = np.interp(grid, t, e.inputs["length_l0"])
    out = simulate_fiber(params, grid, f_env, length)
    return out["force_F0"][np.searchsorted(grid, t)]


def _muscle_force(muscle_db, e: _ExperimentData) -> np.ndarray:
    from vm_studio.core import MuscleBlock
    from vm_studio.model.compile import compile_muscle

    params = compile_muscle(muscle_db, e.target)
    activation = e.inputs.get("activation", np.zeros_like(e.time_s))
    block = MuscleBlock(params, dt=e.dt_s, scheme=e.scheme)
    result = block.simulate(e.time_s, activation, e.inputs["path_length_m"], e.inputs.get("stimulus_pps"))
    return np.asarray(result.force_n, dtype=np.float64)


def model_forces(payload: FitPayload, values) -> list[np.ndarray]:
    """The model's force at every recorded time of each experiment (F0 for fibres, N for muscles).

    Raises EvaluationError with the reason when the values cannot be applied or the core stops."""
    fiber_db, muscle_db = _databases(payload)
    try:
        apply_fit_values(fiber_db, muscle_db, payload.parameters, values, payload.muscles)
        out = []
        for e in payload.experiments:
            force = _fiber_force(fiber_db, e) if e.kind == "fiber" else _muscle_force(muscle_db, e)
            if not np.all(np.isfinite(force)):
                raise EvaluationError(f"experiment {e.name!r}: the model's force is not finite")
            out.append(force)
        return out
    except EvaluationError:
        raise
    except Exception as exc:  # any value the model refuses, any stop of the core
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise EvaluationError(text[:400]) from None


def residuals(payload: FitPayload, forces: list[np.ndarray]) -> np.ndarray:
    """The weighted, scaled residual vector of the used samples, experiment after experiment."""
    parts = [
        (e.sqrt_weight * (f - e.force) / e.scale)[e.used]
        for e, f in zip(payload.experiments, forces, strict=True)
    ]
    return np.concatenate(parts)


def evaluate(payload: FitPayload, values) -> tuple[np.ndarray | None, str]:
    """The Dask task: (residual vector, "") at ``values``, or (None, reason) when the model cannot run."""
    try:
        return residuals(payload, model_forces(payload, values)), ""
    except EvaluationError as exc:
        return None, str(exc)
