"""The parameterised input shapes: constant, step, ramp and sine (spec 5.1 ports, in their SI units).

One implementation of each shape, evaluated at sample times ``t`` (s), for the run panel's traces
(:mod:`vm_studio.model.run_traces`) and a study's inputs (:mod:`vm_studio.study.inputs`, docs/studies.md);
each caller maps its own parameter names onto these arguments. Every parameter is taken as a float64, so
a shape gives the same bits whichever caller evaluates it. The samples are what the core then takes
linearly between grid points (:class:`vm_studio.core.MuscleBlock`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["constant", "ramp", "sine", "step"]


def constant(t: ArrayLike, value: float) -> NDArray[np.float64]:
    """``value`` at every time of ``t``."""
    return np.full_like(np.asarray(t, dtype=np.float64), float(value))


def step(t: ArrayLike, at_s: float, before: float, after: float) -> NDArray[np.float64]:
    """``before`` until ``at_s``, ``after`` from ``at_s`` on (the step belongs to the later value)."""
    return np.where(np.asarray(t, dtype=np.float64) >= float(at_s), float(after), float(before))


def ramp(t: ArrayLike, start_s: float, end_s: float, before: float, after: float) -> NDArray[np.float64]:
    """``before`` until ``start_s``, linear to ``after`` at ``end_s``, ``after`` beyond (``end_s`` >
    ``start_s``)."""
    return np.interp(
        np.asarray(t, dtype=np.float64), [float(start_s), float(end_s)], [float(before), float(after)]
    )


def sine(
    t: ArrayLike, mean: float, amplitude: float, frequency_hz: float, phase_rad: float = 0.0
) -> NDArray[np.float64]:
    """``mean + amplitude sin(2 pi frequency_hz t + phase_rad)``."""
    phase = 2.0 * math.pi * float(frequency_hz) * np.asarray(t, dtype=np.float64) + float(phase_rad)
    return float(mean) + float(amplitude) * np.sin(phase)
