"""The input signals of a study: a number, a CSV table or a parameterised shape (docs/studies.md).

Every signal is evaluated on the study's time grid (the grid of ``vm-studio simulate``); the core takes
the samples linearly between grid points, exactly as it does for ``vm-studio simulate`` given the same
samples. A shape's numeric parameters can be varied by a study (``inputs.<signal>.<parameter>``). The
shapes are the run panel's (:mod:`vm_studio.model.input_shapes`), under the study file's parameter names.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from vm_studio.core.signals import MAX_STIMULUS_PPS, linear
from vm_studio.model import input_shapes

__all__ = ["SHAPES", "SIGNALS", "InputSignal", "signal_problem"]

#: Signals a study can drive, with their unit and accepted range (the ranges of ``vm-studio simulate``).
SIGNALS = {
    "activation": ("", 0.0, 1.0),
    "path_length_m": ("m", 0.0, math.inf),
    "stimulus_pps": ("pulses/s", 0.0, MAX_STIMULUS_PPS),
}

#: Shapes and their parameters (required, optional with default). Times in s.
#: constant: value. step: ``before`` until ``time_s``, ``after`` from it on. ramp: ``before`` until
#: ``start_s``, linear to ``after`` at ``end_s``, ``after`` beyond. sine: mean + amplitude
#: sin(2 pi frequency_hz t + phase_rad).
SHAPES: dict[str, tuple[tuple[str, ...], dict[str, float]]] = {
    "constant": (("value",), {}),
    "step": (("time_s", "before", "after"), {}),
    "ramp": (("start_s", "end_s", "before", "after"), {}),
    "sine": (("mean", "amplitude", "frequency_hz"), {"phase_rad": 0.0}),
}


@dataclass(frozen=True)
class InputSignal:
    """One input signal: a shape with numeric parameters, or a table (times_s, values) from a CSV file.

    ``shape`` is one of :data:`SHAPES` or ``"table"``; a plain number is the shape ``constant``.
    """

    shape: str
    params: dict[str, float] = field(default_factory=dict)
    table: tuple[np.ndarray, np.ndarray] | None = None
    source: str = ""

    def evaluate(self, t: np.ndarray, overrides: Mapping[str, float] | None = None) -> np.ndarray:
        """The signal's samples at the times ``t`` (s), with the shape parameters in ``overrides``
        replacing the file's (a varied parameter)."""
        t = np.asarray(t, dtype=np.float64)
        if self.shape == "table":
            assert self.table is not None
            return linear(self.table, t)
        p = dict(self.params)
        if overrides:
            p.update(overrides)
        if self.shape == "constant":
            return input_shapes.constant(t, p["value"])
        if self.shape == "step":
            return input_shapes.step(t, p["time_s"], p["before"], p["after"])
        if self.shape == "ramp":
            return input_shapes.ramp(t, p["start_s"], p["end_s"], p["before"], p["after"])
        if self.shape == "sine":
            return input_shapes.sine(t, p["mean"], p["amplitude"], p["frequency_hz"], p["phase_rad"])
        raise ValueError(f"unknown input shape {self.shape!r}")


def signal_problem(name: str, values: np.ndarray, t: np.ndarray) -> str | None:
    """Why the samples ``values`` of signal ``name`` at times ``t`` are outside the signal's accepted
    range (:data:`SIGNALS`), or None. Activation is a fraction: a percentage is refused, not saturated."""
    unit, low, high = SIGNALS[name]
    if not np.all(np.isfinite(values)):
        k = int(np.flatnonzero(~np.isfinite(values))[0])
        return f"inputs.{name} is not finite at t = {t[k]:.9g} s"
    bad = np.flatnonzero((values < low) | (values > high) | ((values <= 0.0) & (name == "path_length_m")))
    if bad.size == 0:
        return None
    k = int(bad[0])
    if name == "path_length_m":
        return f"inputs.path_length_m must be positive (metres), got {values[k]:.6g} at t = {t[k]:.9g} s"
    units = f" {unit}" if unit else ""
    return (
        f"inputs.{name} must lie in [{low:g}, {high:g}]{units}, got {values[k]:.6g} at t = {t[k]:.9g} s"
        + (" (a fraction, not a percentage)" if name == "activation" else "")
    )
