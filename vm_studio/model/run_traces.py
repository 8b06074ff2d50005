"""Input traces and runs of the muscle editor's run panel (the GUI shows them; no Qt here).

A trace is a number, a shape (step, ramp, sine; :mod:`vm_studio.model.input_shapes`, the study inputs'
shapes) with parameters, or a CSV file with the header ``time_s,value`` (read by
:func:`vm_studio.core.signals.read_spec`, linear between its rows and constant beyond its ends, as for
``vm-studio simulate``). Traces are sampled on the command line's time grid
(:func:`~vm_studio.core.signals.time_grid`), and the muscle is run through the public
:class:`vm_studio.core.MuscleBlock` in pieces (``simulate(resume=True)``, the bits of one call), so a
long run reports its progress and can be cancelled between pieces.

Units are the block's ports: time in s, path length in m, activation 0..1, stimulus in pulses/s.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from vm_studio.core.signals import MAX_STIMULUS_PPS, linear, read_spec, table_chunks, time_grid, write_chunks
from vm_studio.model import input_shapes

#: Shapes a trace can take, with their labels.
SHAPES = {
    "constant": "number",
    "step": "step",
    "ramp": "ramp",
    "sine": "sine",
    "csv": "CSV file",
}


@dataclass(frozen=True)
class ShapeParam:
    """One parameter of a shape: key, label, unit ("value" = the trace's own unit), default."""

    key: str
    label: str
    unit: str
    default: float


#: Parameters of each shape; the panel builds its fields from this table.
SHAPE_PARAMS: dict[str, tuple[ShapeParam, ...]] = {
    "constant": (ShapeParam("value", "value", "value", 0.0),),
    "step": (
        ShapeParam("before", "before", "value", 0.0),
        ShapeParam("after", "after", "value", 1.0),
        ShapeParam("at_s", "at", "s", 0.1),
    ),
    "ramp": (
        ShapeParam("start_value", "from", "value", 0.0),
        ShapeParam("end_value", "to", "value", 1.0),
        ShapeParam("start_s", "start", "s", 0.1),
        ShapeParam("end_s", "end", "s", 0.5),
    ),
    "sine": (
        ShapeParam("offset", "offset", "value", 0.5),
        ShapeParam("amplitude", "amplitude", "value", 0.5),
        ShapeParam("frequency_hz", "frequency", "Hz", 2.0),
        ShapeParam("phase_deg", "phase", "deg", -90.0),
    ),
    "csv": (),
}


@dataclass(frozen=True)
class Quantity:
    """What a trace carries: its column name, label, unit and the values the run accepts."""

    key: str
    label: str
    unit: str
    low: float
    high: float
    low_inclusive: bool = True

    def check(self, values: np.ndarray, times_s: np.ndarray) -> None:
        """Raise ValueError naming the first value outside the accepted range and its time."""
        values = np.asarray(values, dtype=float)
        bad = ~np.isfinite(values) | (values > self.high)
        bad |= (values < self.low) if self.low_inclusive else (values <= self.low)
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            low = "[" if self.low_inclusive else "("
            high = "inf)" if math.isinf(self.high) else f"{self.high:g}]"
            raise ValueError(
                f"{self.label} must lie in {low}{self.low:g}, {high}{self.suffix()}, got "
                f"{values[k]:.6g} at t = {times_s[k]:.6g} s"
            )

    def suffix(self) -> str:
        return f" {self.unit}" if self.unit else ""


ACTIVATION = Quantity("activation", "activation", "", 0.0, 1.0)
PATH_LENGTH = Quantity("path_length_m", "path length", "m", 0.0, math.inf, low_inclusive=False)
STIMULUS = Quantity("stimulus_pps", "stimulus", "pulses/s", 0.0, MAX_STIMULUS_PPS)


@dataclass(frozen=True)
class TraceSpec:
    """One input trace: a shape with its parameters, or CSV samples (``csv_times_s``, ``csv_values``)."""

    shape: str = "constant"
    params: dict[str, float] = field(default_factory=dict)
    csv_path: str = ""
    csv_times_s: tuple[float, ...] = ()
    csv_values: tuple[float, ...] = ()

    def param(self, key: str) -> float:
        for p in SHAPE_PARAMS[self.shape]:
            if p.key == key:
                return float(self.params.get(key, p.default))
        raise KeyError(key)

    def evaluate(self, times_s: np.ndarray) -> np.ndarray:
        """The trace at ``times_s`` (s)."""
        t = np.asarray(times_s, dtype=float)
        p = self.param
        if self.shape == "constant":
            return input_shapes.constant(t, p("value"))
        if self.shape == "step":
            return input_shapes.step(t, p("at_s"), p("before"), p("after"))
        if self.shape == "ramp":
            return input_shapes.ramp(t, p("start_s"), p("end_s"), p("start_value"), p("end_value"))
        if self.shape == "sine":
            phase_rad = math.radians(p("phase_deg"))
            return input_shapes.sine(t, p("offset"), p("amplitude"), p("frequency_hz"), phase_rad)
        if self.shape == "csv":
            return linear((np.array(self.csv_times_s), np.array(self.csv_values)), t)
        raise ValueError(f"unknown trace shape {self.shape!r}")

    def check_shape(self) -> None:
        """Raise ValueError when the parameters do not describe a trace (non-finite, ramp backwards)."""
        if self.shape not in SHAPES:
            raise ValueError(f"unknown trace shape {self.shape!r}")
        for p in SHAPE_PARAMS[self.shape]:
            if not math.isfinite(self.param(p.key)):
                raise ValueError(f"{p.label} must be a finite number")
        if self.shape == "ramp" and not self.param("end_s") > self.param("start_s"):
            raise ValueError("the ramp must end after it starts")
        if self.shape == "sine" and self.param("frequency_hz") < 0:
            raise ValueError("the sine frequency must be >= 0 Hz")
        if self.shape == "csv" and not self.csv_times_s:
            raise ValueError("no CSV file loaded")

    def describe(self, unit: str = "") -> str:
        """A short text of the trace, e.g. "ramp 0 -> 1 over 0.1-0.5 s"."""
        u = f" {unit}" if unit else ""
        p = self.param
        if self.shape == "constant":
            return f"{p('value'):g}{u}"
        if self.shape == "step":
            return f"step {p('before'):g} -> {p('after'):g}{u} at {p('at_s'):g} s"
        if self.shape == "ramp":
            return (
                f"ramp {p('start_value'):g} -> {p('end_value'):g}{u} over {p('start_s'):g}-{p('end_s'):g} s"
            )
        if self.shape == "sine":
            return (
                f"{p('offset'):g} + {p('amplitude'):g} sin(2π {p('frequency_hz'):g} Hz t "
                f"{p('phase_deg'):+g}°){u}"
            )
        return f"{Path(self.csv_path).name} ({len(self.csv_times_s)} rows)"


def constant(value: float) -> TraceSpec:
    return TraceSpec("constant", {"value": float(value)})


def shape(name: str, **params: float) -> TraceSpec:
    """A shape trace, e.g. ``shape("ramp", start_value=0, end_value=1, start_s=0.1, end_s=0.5)``."""
    known = {p.key for p in SHAPE_PARAMS[name]}
    unknown = set(params) - known
    if unknown:
        raise ValueError(f"{name} has no parameter {', '.join(sorted(unknown))}")
    return TraceSpec(name, {k: float(v) for k, v in params.items()})


def load_csv_trace(path: str | Path, quantity: Quantity) -> TraceSpec:
    """A trace from a ``time_s,value`` CSV file; ValueError (a core ``SpecError``) with a clear message."""
    spec = read_spec(str(path), f"{quantity.label} file")
    if isinstance(spec, float):  # a file name that reads as a number
        raise ValueError(f"{quantity.label}: {path} is not a CSV file")
    times, values = spec
    quantity.check(values, times)
    return TraceSpec("csv", {}, str(path), tuple(float(x) for x in times), tuple(float(x) for x in values))


def with_param(spec: TraceSpec, key: str, value: float) -> TraceSpec:
    return replace(spec, params={**spec.params, key: float(value)})


# -- runs -------------------------------------------------------------------------------------------------
#: Longest run the panel keeps in memory (rows); longer runs belong to ``vm-studio simulate``.
MAX_RUN_ROWS = 500_000
#: Rows simulated between two progress reports (and cancellation checks).
PIECE_ROWS = 5_000


@dataclass(frozen=True)
class RunRequest:
    """What to run: duration and step (s), scheme, input interpolation, and the three traces."""

    duration_s: float = 1.0
    dt_s: float = 1e-3
    scheme: str = "auto"
    interpolation: str = "linear"
    activation: TraceSpec = field(default_factory=lambda: constant(0.0))
    path_length: TraceSpec = field(default_factory=lambda: constant(0.1))
    stimulus: TraceSpec | None = None

    def times(self) -> np.ndarray:
        """The output times (s): ``k * dt`` up to the duration (the command line's grid)."""
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ValueError(f"the duration must be a positive number of seconds, got {self.duration_s:g}")
        if not (math.isfinite(self.dt_s) and 1e-6 <= self.dt_s <= 1e-2):
            raise ValueError(f"the step dt must lie in [1e-06, 0.01] s, got {self.dt_s:g}")
        if self.duration_s / self.dt_s + 2 > MAX_RUN_ROWS:
            rows = self.duration_s / self.dt_s
            raise ValueError(
                f"{self.duration_s:g} s at dt = {self.dt_s:g} s gives {rows:.3g} rows, "
                f"over the panel's limit of {MAX_RUN_ROWS}; use a larger dt, a shorter run, or "
                "'vm-studio simulate' (no limit)"
            )
        return time_grid(self.duration_s, self.dt_s, MAX_RUN_ROWS)

    def signals(
        self, times_s: np.ndarray, path_range_m: tuple[float, float] | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(activation, path_length_m, stimulus_pps or None) at ``times_s``, checked: ValueError."""
        act = self.activation.evaluate(times_s)
        ACTIVATION.check(act, times_s)
        path = self.path_length.evaluate(times_s)
        PATH_LENGTH.check(path, times_s)
        if path_range_m is not None:
            low, high = path_range_m
            bad = (path < low) | (path > high)
            if np.any(bad):
                k = int(np.flatnonzero(bad)[0])
                raise ValueError(
                    f"path length {path[k]:.6g} m at t = {times_s[k]:.6g} s is outside this muscle's range "
                    f"{low:.4g} … {high:.4g} m"
                )
        stim = None
        if self.stimulus is not None:
            stim = self.stimulus.evaluate(times_s)
            STIMULUS.check(stim, times_s)
        return act, path, stim


@dataclass
class RunProgress:
    """Shared between the GUI and the worker: the fraction done, and the cancel request."""

    fraction: float = 0.0
    cancel_requested: bool = False


@dataclass
class RunOutcome:
    """Traces of one run (one row per time; per-unit arrays [time, unit] in recruitment order)."""

    muscle: str
    f0_n: float
    scheme: str
    interpolation: str
    unit_labels: list[str]
    time_s: np.ndarray
    activation: np.ndarray
    path_length_m: np.ndarray
    stimulus_pps: np.ndarray | None
    force_n: np.ndarray
    force_f0: np.ndarray
    fascicle_length_l0: np.ndarray
    fascicle_velocity_l0_per_s: np.ndarray
    af: np.ndarray
    f_env: np.ndarray
    elapsed_s: float = 0.0
    cancelled_at_s: float | None = None

    def columns(self) -> tuple[list[str], list[np.ndarray]]:
        """CSV header names (the unit in each name) and columns."""
        names = ["time_s", "activation", "path_length_m"]
        cols = [self.time_s, self.activation, self.path_length_m]
        if self.stimulus_pps is not None:
            names.append("stimulus_pps")
            cols.append(self.stimulus_pps)
        names += ["force_N", "force_F0", "fascicle_length_L0", "fascicle_velocity_L0_per_s"]
        cols += [self.force_n, self.force_f0, self.fascicle_length_l0, self.fascicle_velocity_l0_per_s]
        for k, label in enumerate(self.unit_labels):
            names.append(f"Af_{label}")
            cols.append(self.af[:, k])
        for k, label in enumerate(self.unit_labels):
            names.append(f"f_env_{label}_f05")
            cols.append(self.f_env[:, k])
        return names, cols

    def write_csv(self, path: str | Path) -> None:
        """Write every trace as CSV (exact float64 text; temporary name, renamed when complete)."""
        names, cols = self.columns()
        write_chunks(table_chunks(",".join(names) + "\n", cols), str(path))


def unit_labels(params: Any) -> list[str]:
    """ "S1", "S2", …, "F1", … for the units of ``params`` in recruitment order (type, count within it)."""
    counts: dict[str, int] = {}
    labels = []
    for index in np.asarray(params.units["unit_type_index"], dtype=int):
        name = str(params.type_names[index])
        counts[name] = counts.get(name, 0) + 1
        labels.append(f"{name}{counts[name]}")
    return labels


def run_muscle(
    params: Any,
    request: RunRequest,
    progress: RunProgress | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> RunOutcome:
    """Simulate ``params`` (BlockParameters) with ``request``; called off the GUI thread.

    The grid is cut into pieces of :data:`PIECE_ROWS` rows, each continuing the previous one; between
    pieces ``progress.fraction`` is updated and ``progress.cancel_requested`` ends the run early
    (``cancelled_at_s`` is then the time reached). Raises ValueError for inputs the block refuses.
    """
    from vm_studio.core import MuscleBlock

    started = clock()
    t = request.times()
    act, path, stim = request.signals(t, params.path_length_range_m)
    block = MuscleBlock(params, dt=request.dt_s, scheme=request.scheme)
    n = t.shape[0]
    pieces: list[Any] = []
    start = 0
    cancelled_at = None
    while start < n - 1 or not pieces:
        stop = min(start + PIECE_ROWS, n - 1)
        part = slice(start, stop + 1)
        result = block.simulate(
            t[part],
            act[part],
            path[part],
            None if stim is None else stim[part],
            internals=True,
            resume=bool(pieces),
            interpolation=request.interpolation,
        )
        pieces.append((result, 1 if pieces else 0))
        start = stop
        if progress is not None:
            progress.fraction = stop / max(n - 1, 1)
            if progress.cancel_requested and start < n - 1:
                cancelled_at = float(t[stop])
                break
        if n == 1:
            break

    def joined(name: str) -> np.ndarray:
        return np.concatenate([np.asarray(getattr(r, name))[skip:] for r, skip in pieces], axis=0)

    return RunOutcome(
        muscle=str(params.name),
        f0_n=float(params.f0_n),
        scheme=block.muscle_scheme,
        interpolation=request.interpolation,
        unit_labels=unit_labels(params),
        time_s=joined("time_s"),
        activation=joined("activation"),
        path_length_m=joined("path_length_m"),
        stimulus_pps=None if stim is None else joined("stimulus_pps"),
        force_n=joined("force_n"),
        force_f0=joined("force_f0"),
        fascicle_length_l0=joined("fascicle_length_l0"),
        fascicle_velocity_l0_per_s=joined("fascicle_velocity_l0_per_s"),
        af=joined("af"),
        f_env=joined("f_env"),
        elapsed_s=clock() - started,
        cancelled_at_s=cancelled_at,
    )


__all__ = [
    "ACTIVATION",
    "MAX_RUN_ROWS",
    "PATH_LENGTH",
    "SHAPES",
    "SHAPE_PARAMS",
    "STIMULUS",
    "Quantity",
    "RunOutcome",
    "RunProgress",
    "RunRequest",
    "ShapeParam",
    "TraceSpec",
    "constant",
    "load_csv_trace",
    "run_muscle",
    "shape",
    "unit_labels",
    "with_param",
]
