"""Metrics of one simulated variant, each with its unit in its name (docs/studies.md "Metrics").

Computed from the traces on the output grid (row 0 = the initial state), one muscle at a time on
contiguous 1-D arrays, so a metric is the same bits whichever batch the variant ran in. Integrals use the
trapezoidal rule on the grid.

- ``peak_force_n``, ``peak_force_f0``: the largest tendon force; ``time_to_peak_s``: its first time;
- ``mean_force_n``: impulse / duration; ``end_force_n``: the force at the last time;
- ``impulse_n_s``: the time integral of the force;
- ``work_j``: mechanical work done by the muscle on its path, -integral of F dL_path (positive while it
  shortens under load);
- ``rise_time_50_s``, ``rise_time_90_s``: time from the onset (the study's ``rise_time_onset_s``, default
  0) to the first crossing of the initial force + 50 % / 90 % of (peak - initial force), linear between
  samples; NaN when the force never rises above its initial value;
- ``fascicle_length_min_l0``, ``fascicle_length_max_l0``, ``fascicle_velocity_min_l0_per_s``,
  ``fascicle_velocity_max_l0_per_s``: the ranges of the fascicle's length and velocity.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["METRICS", "METRIC_UNITS", "trace_metrics"]

#: Metric names and units (the unit is also the name's suffix).
METRIC_UNITS = {
    "peak_force_n": "N",
    "peak_force_f0": "F0",
    "time_to_peak_s": "s",
    "mean_force_n": "N",
    "end_force_n": "N",
    "impulse_n_s": "N·s",
    "work_j": "J",
    "rise_time_50_s": "s",
    "rise_time_90_s": "s",
    "fascicle_length_min_l0": "L0",
    "fascicle_length_max_l0": "L0",
    "fascicle_velocity_min_l0_per_s": "L0/s",
    "fascicle_velocity_max_l0_per_s": "L0/s",
}
METRICS = tuple(METRIC_UNITS)


def _trapezoid(y: np.ndarray, x: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def _rise_time(t: np.ndarray, force: np.ndarray, peak: float, fraction: float, onset_s: float) -> float:
    initial = float(force[0])
    if not peak > initial:
        return math.nan
    level = initial + fraction * (peak - initial)
    k = int(np.argmax(force >= level))  # force[0] < level, so k >= 1
    f0, f1 = float(force[k - 1]), float(force[k])
    crossing = float(t[k - 1]) + (level - f0) / (f1 - f0) * float(t[k] - t[k - 1])
    return crossing - onset_s


def trace_metrics(
    t: np.ndarray,
    force_n: np.ndarray,
    force_f0: np.ndarray,
    fascicle_length_l0: np.ndarray,
    fascicle_velocity_l0_per_s: np.ndarray,
    path_length_m: np.ndarray,
    onset_s: float = 0.0,
) -> dict[str, float]:
    """Every metric of :data:`METRICS` for one muscle's traces (1-D arrays over the times ``t``, s)."""
    t, force_n, force_f0, length, velocity, path = (
        np.ascontiguousarray(a, dtype=np.float64)
        for a in (t, force_n, force_f0, fascicle_length_l0, fascicle_velocity_l0_per_s, path_length_m)
    )
    k_peak = int(np.argmax(force_n))
    peak = float(force_n[k_peak])
    impulse = _trapezoid(force_n, t)
    duration = float(t[-1] - t[0])
    work = -float(np.sum(0.5 * (force_n[1:] + force_n[:-1]) * np.diff(path)))
    return {
        "peak_force_n": peak,
        "peak_force_f0": float(np.max(force_f0)),
        "time_to_peak_s": float(t[k_peak]),
        "mean_force_n": impulse / duration if duration > 0.0 else float(force_n[0]),
        "end_force_n": float(force_n[-1]),
        "impulse_n_s": impulse,
        "work_j": work,
        "rise_time_50_s": _rise_time(t, force_n, peak, 0.5, onset_s),
        "rise_time_90_s": _rise_time(t, force_n, peak, 0.9, onset_s),
        "fascicle_length_min_l0": float(np.min(length)),
        "fascicle_length_max_l0": float(np.max(length)),
        "fascicle_velocity_min_l0_per_s": float(np.min(velocity)),
        "fascicle_velocity_max_l0_per_s": float(np.max(velocity)),
    }
