"""One chunk of a study: variants built, validated, compiled and run as one :class:`MuscleBatch`.

This is the Dask task (:func:`run_chunk`); it needs only the :class:`StudyPayload` (the databases as
text, so a worker on another machine needs none of the user's files) and the chunk's rows of values.
A batch gives each muscle the bits of that muscle run alone (vm_studio.core.batch), and the metrics are
computed per muscle on contiguous arrays, so every result is the one of the variant run alone, whatever
chunk it ran in. A variant that cannot be built, does not validate or whose inputs are outside their
ranges is reported ``invalid`` with the message; if the batch stops on a simulation error, its variants
are run one by one and only the one that fails is reported ``failed``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from vm_studio.core import MuscleBatch, SimulationError
from vm_studio.core.signals import time_grid
from vm_studio.model import derived
from vm_studio.model.compile import compile_muscle
from vm_studio.model.muscles import MuscleDatabase
from vm_studio.study.inputs import InputSignal, signal_problem
from vm_studio.study.metrics import METRICS, trace_metrics
from vm_studio.study.parameters import VariedParameter, apply_values

__all__ = ["ChunkResult", "StudyPayload", "build_variant", "run_chunk"]

#: Summary columns of derived values (spec 3.2), in order.
DERIVED = ("pcsa_cm2", "f0_n", "fascicle_lmax_l0")


@dataclass(frozen=True)
class StudyPayload:
    """What a worker needs to run chunks of a study: plain, picklable data."""

    key: str
    muscle_text: str
    fiber_text: str
    muscles: tuple[str, ...]
    parameters: tuple[VariedParameter, ...]
    inputs: dict[str, InputSignal]
    muscle_inputs: dict[str, dict[str, InputSignal]]
    duration_s: float
    dt_s: float
    scheme: str
    interpolation: str
    trace_signals: tuple[str, ...] = ()
    decimate: int = 1
    onset_s: float = 0.0


@dataclass
class ChunkResult:
    """The rows of one chunk (variant-major, then the study's muscle order) and their traces."""

    chunk: int
    columns: dict[str, list] = field(default_factory=dict)
    traces: dict[str, np.ndarray] | None = None
    elapsed_s: float = 0.0


_BASE_CACHE: dict[str, MuscleDatabase] = {}


def _base_database(payload: StudyPayload) -> MuscleDatabase:
    """The study's muscle database, parsed once per process."""
    db = _BASE_CACHE.get(payload.key)
    if db is None:
        from vm_studio.model.storage import loads_fiber_db, loads_muscle_db

        fiber_db = loads_fiber_db(payload.fiber_text)
        db = loads_muscle_db(payload.muscle_text, None, fiber_db=fiber_db)
        _BASE_CACHE.clear()
        _BASE_CACHE[payload.key] = db
    return db


def build_variant(base: MuscleDatabase, muscles, parameters, values):
    """A private copy of ``base`` with one variant's ``values`` applied to the ``muscles`` (names).

    Returns (database, rows of the muscles, input-shape overrides). Raises ValueError or KeyError when
    the values cannot be applied (the variant is invalid)."""
    own_fiber_db = any(p.target[0] in ("fiber_type", "globals") for p in parameters)
    db = base.copy(deep_fiber_db=own_fiber_db)  # the fibre-type database is shared when no value changes it
    rows = [db.muscle_index(name) for name in muscles]
    overrides = apply_values(db, rows, parameters, values)
    return db, rows, overrides


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line; errors other than the expected ones (ValueError, KeyError,
    the core's SimulationError) name their type."""
    text = str(exc) if not isinstance(exc, KeyError) else str(exc.args[0] if exc.args else exc)
    text = " ".join(text.split()) or type(exc).__name__
    if not isinstance(exc, ValueError | KeyError | SimulationError):
        text = f"{type(exc).__name__}: {text}"
    return text


def _path_problem(params, path: np.ndarray, t: np.ndarray) -> str | None:
    low, high = params.path_length_range_m
    bad = np.flatnonzero((path < low) | (path > high))
    if bad.size == 0:
        return None
    k = int(bad[0])
    return (
        f"path_length_m = {path[k]:.6g} m at t = {t[k]:.9g} s is outside the path length range "
        f"{low:.6g}..{high:.6g} m of muscle {params.name!r} (path_length_range_m)"
    )


def run_chunk(payload: StudyPayload, chunk: int, first_variant: int, rows_values) -> ChunkResult:
    """Run the variants ``first_variant, first_variant + 1, ...`` with the values ``rows_values`` (one tuple
    per variant, in parameter order) for every muscle of the study."""
    start = time.perf_counter()
    t = time_grid(payload.duration_s, payload.dt_s)
    t_traces = t[:: payload.decimate]
    base = _base_database(payload)
    names = [p.name for p in payload.parameters]
    columns: dict[str, list] = {
        key: [] for key in ("variant_id", "muscle", *names, *DERIVED, "scheme", *METRICS, "status", "message")
    }
    n_rows = len(rows_values) * len(payload.muscles)
    traces = (
        {s: np.full((n_rows, t_traces.shape[0]), np.nan) for s in payload.trace_signals}
        if payload.trace_signals
        else None
    )
    runs: list[tuple[int, object, dict]] = []  # (row in chunk, BlockParameters, signals)

    def add(variant_id, muscle, values, derived_values, status, message):
        columns["variant_id"].append(variant_id)
        columns["muscle"].append(muscle)
        for name, value in zip(names, values, strict=True):
            columns[name].append(value)
        for key in DERIVED:
            columns[key].append(derived_values.get(key, math.nan))
        columns["scheme"].append("")
        for key in METRICS:
            columns[key].append(math.nan)
        columns["status"].append(status)
        columns["message"].append(message)
        return len(columns["variant_id"]) - 1

    for k, values in enumerate(rows_values):
        variant_id = first_variant + k
        try:
            db, rows, overrides = build_variant(base, payload.muscles, payload.parameters, values)
            signals = {name: sig.evaluate(t, overrides.get(name)) for name, sig in payload.inputs.items()}
        except Exception as exc:  # any value a variant cannot take makes it invalid, never the chunk
            for muscle in payload.muscles:
                add(variant_id, muscle, values, {}, "invalid", _one_line(exc))
            continue
        for muscle, row in zip(payload.muscles, rows, strict=True):
            m = db.muscles[row]
            values_derived = derived.derived_values(m, db.fiber_db)
            own = payload.muscle_inputs.get(muscle)
            muscle_signals = {**signals, **{n: sig.evaluate(t) for n, sig in own.items()}} if own else signals
            problem = next(
                (p for p in (signal_problem(n, v, t) for n, v in muscle_signals.items()) if p), None
            )
            if problem:
                add(variant_id, muscle, values, values_derived, "invalid", problem)
                continue
            try:
                params = compile_muscle(db, row)
            except Exception as exc:
                add(variant_id, muscle, values, values_derived, "invalid", _one_line(exc))
                continue
            reason = _path_problem(params, muscle_signals["path_length_m"], t)
            if reason is None and params.recruitment_mode == "fes" and "stimulus_pps" not in muscle_signals:
                reason = "this variant uses FES recruitment: give inputs.stimulus_pps (pulses/s)"
            if reason:
                add(variant_id, muscle, values, values_derived, "invalid", reason)
                continue
            index = add(variant_id, muscle, values, values_derived, "ok", "")
            runs.append((index, params, muscle_signals))

    if runs:
        _simulate(payload, t, runs, columns, traces)
    return ChunkResult(chunk, columns, traces, time.perf_counter() - start)


def _matrix(runs, name: str, t: np.ndarray) -> np.ndarray:
    """[time, run] samples of signal ``name``; a run without it gets zeros (the core's default)."""
    columns = [signals[name] if name in signals else np.zeros_like(t) for _, _, signals in runs]
    return np.ascontiguousarray(np.column_stack(columns))


def _simulate(payload: StudyPayload, t: np.ndarray, runs, columns, traces) -> None:
    """Run ``runs`` as one batch (one by one after a simulation error) and fill their metrics."""
    try:
        _run_batch(payload, t, runs, columns, traces)
        return
    except Exception:  # find the variant that stops the batch: each alone
        pass
    for run in runs:
        try:
            _run_batch(payload, t, [run], columns, traces)
        except Exception as exc:
            columns["status"][run[0]] = "failed"
            columns["message"][run[0]] = _one_line(exc)


def _run_batch(payload: StudyPayload, t: np.ndarray, runs, columns, traces) -> None:
    batch = MuscleBatch([params for _, params, _ in runs], dt=payload.dt_s, scheme=payload.scheme)
    has_stimulus = any("stimulus_pps" in signals for _, _, signals in runs)
    result = batch.simulate(
        t,
        _matrix(runs, "activation", t),
        _matrix(runs, "path_length_m", t),
        _matrix(runs, "stimulus_pps", t) if has_stimulus else None,
        interpolation=payload.interpolation,
    )
    for j, (index, _, _) in enumerate(runs):
        values = trace_metrics(
            result.time_s,
            result.force_n[:, j],
            result.force_f0[:, j],
            result.fascicle_length_l0[:, j],
            result.fascicle_velocity_l0_per_s[:, j],
            result.path_length_m[:, j],
            payload.onset_s,
        )
        for key, value in values.items():
            columns[key][index] = value
        columns["scheme"][index] = batch.muscle_schemes[j]
        if traces is not None:
            for signal, array in traces.items():
                array[index] = getattr(result, signal)[:: payload.decimate, j]
