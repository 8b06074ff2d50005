"""The isolated-fibre experiments of the fibre-type editor's protocol lab (the GUI draws them; no Qt here).

Each experiment prescribes the firing frequency f_env (units of f0.5, constant between samples) and the
fascicle length L (L0, linear between samples) of one motor unit that has the whole fascicle, and runs it
with :func:`vm_studio.core.simulate_fiber` (the same protocol as ``vm-studio fiber-test``), for every
shown fibre type. Force is in F0: Af (FL FV + FPE2) + FPE1.

- **tetanus**: f for ``on_s``, then 0, at length L; the plateau is the force at the last stimulated sample.
- **twitch**: f for one interpulse interval 1 / (f f0.5), then 0; the peak and its time.
- **sag**: f held; the peak and the final force (the fast type sags at low rates only).
- **yield**: f held; isometric at L until ``stretch_start_s``, then lengthening at V for ``stretch_s``,
  then held; drawn with and without yield (cY = 0) for the types that yield.
- **force_length**: steady active force (total - passive) after ``hold_s`` at each length, for each
  frequency; and the passive force.
- **force_velocity**: for each activation Af (reached at L = 1 in the isometric steady state: f from
  Af = 1 - exp(-(S f / (af nf0))^nf0) with the steady sag S), an isovelocity ramp through L = 1 after
  ``hold_s`` isometric; the force as the ramp passes L = 1.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vm_studio.core.ranges import FIBER_TEST_FREQUENCY_F05, FIBER_TEST_LENGTH_L0


@dataclass(frozen=True)
class Setting:
    """One editable setting of an experiment (a number, or a list of numbers with ``is_list``)."""

    key: str
    label: str
    unit: str
    default: float | tuple[float, ...]
    low: float
    high: float
    decimals: int = 3
    is_list: bool = False

    def parse_list(self, text: str) -> tuple[float, ...]:
        """Numbers separated by commas or spaces, each in [low, high], 1 to 8 of them; ValueError."""
        parts = [p for p in text.replace(";", ",").replace(",", " ").split() if p]
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            raise ValueError(f"{self.label}: expected numbers separated by commas, got {text!r}") from None
        if not 1 <= len(values) <= 8:
            raise ValueError(f"{self.label}: give 1 to 8 values, got {len(values)}")
        for v in values:
            if not (math.isfinite(v) and self.low <= v <= self.high):
                raise ValueError(
                    f"{self.label}: each value must lie in [{self.low:g}, {self.high:g}], got {v:g}"
                )
        return values


F_LOW, F_HIGH = FIBER_TEST_FREQUENCY_F05
L_LOW, L_HIGH = FIBER_TEST_LENGTH_L0


@dataclass(frozen=True)
class Experiment:
    key: str
    label: str
    settings: tuple[Setting, ...]


EXPERIMENTS: dict[str, Experiment] = {
    e.key: e
    for e in (
        Experiment(
            "tetanus",
            "Isometric tetanus",
            (
                Setting("frequency_f05", "frequency", "f0.5", 2.0, F_LOW, F_HIGH),
                Setting("length_l0", "length", "L0", 1.0, L_LOW, L_HIGH),
                Setting("on_s", "stimulation", "s", 1.0, 0.01, 20.0),
                Setting("total_s", "duration", "s", 1.5, 0.02, 30.0),
            ),
        ),
        Experiment(
            "twitch",
            "Twitch (one interpulse interval)",
            (
                Setting("frequency_f05", "frequency", "f0.5", 1.0, 0.05, F_HIGH),
                Setting("length_l0", "length", "L0", 1.0, L_LOW, L_HIGH),
                Setting("total_s", "duration", "s", 0.5, 0.02, 10.0),
            ),
        ),
        Experiment(
            "sag",
            "Sag at constant frequency",
            (
                Setting("frequency_f05", "frequency", "f0.5", 0.4, 0.1, F_HIGH),
                Setting("length_l0", "length", "L0", 1.0, L_LOW, L_HIGH),
                Setting("total_s", "duration", "s", 1.5, 0.05, 30.0),
            ),
        ),
        Experiment(
            "yield",
            "Yield: isovelocity lengthening",
            (
                Setting("frequency_f05", "frequency", "f0.5", 1.0, F_LOW, F_HIGH),
                Setting("length_l0", "start length", "L0", 0.95, L_LOW, L_HIGH),
                Setting("velocity_l0_per_s", "velocity", "L0/s", 0.5, 0.001, 20.0),
                Setting("stretch_start_s", "stretch at", "s", 0.6, 0.0, 20.0),
                Setting("stretch_s", "stretch for", "s", 0.3, 0.001, 10.0),
                Setting("total_s", "duration", "s", 1.4, 0.02, 30.0),
            ),
        ),
        Experiment(
            "force_length",
            "Force-length at several frequencies",
            (
                Setting("frequencies_f05", "frequencies", "f0.5", (0.5, 1.0, 2.0), 0.0, F_HIGH, is_list=True),
                Setting("length_min_l0", "from length", "L0", 0.6, L_LOW, L_HIGH),
                Setting("length_max_l0", "to length", "L0", 1.6, L_LOW, L_HIGH),
                Setting("points", "lengths", "", 21, 3, 101, decimals=0),
                Setting("hold_s", "hold", "s", 1.0, 0.05, 10.0),
            ),
        ),
        Experiment(
            "force_velocity",
            "Force-velocity at several activations",
            (
                Setting("activations", "activations Af", "", (0.25, 0.5, 0.9), 0.01, 0.99, is_list=True),
                Setting("points", "velocities", "", 21, 3, 101, decimals=0),
                Setting("lengthening", "lengthening to", "|Vmax|", 0.5, 0.0, 2.0),
                Setting("hold_s", "isometric first", "s", 0.8, 0.05, 10.0),
            ),
        ),
    )
}


STYLE_NAMES = ("solid", "dashed", "dotted", "dash-dot")


def _styled(values: Sequence[float]) -> str:
    """ "0.5 (solid), 1 (dashed), 2 (dotted)": which line style draws which value."""
    return ", ".join(f"{v:g} ({STYLE_NAMES[k % len(STYLE_NAMES)]})" for k, v in enumerate(values))


def default_settings(key: str) -> dict[str, Any]:
    return {s.key: s.default for s in EXPERIMENTS[key].settings}


@dataclass
class LabCurve:
    """One curve: name, colour (the fibre type's) and line style index, data."""

    name: str
    color: int
    style: int
    x: np.ndarray
    y: np.ndarray
    legend: bool = True


@dataclass
class LabResult:
    """What an experiment plots, and its numbers (``summary[type name][quantity]``)."""

    experiment: str
    settings: dict[str, Any]
    title: str
    x_label: str
    x_units: str
    y_label: str
    y_units: str
    curves: list[LabCurve] = field(default_factory=list)
    summary: dict[str, dict[str, float]] = field(default_factory=dict)

    def summary_text(self) -> str:
        parts = []
        for name, values in self.summary.items():
            parts.append(f"{name}: " + ", ".join(f"{k} {v:.4g}" for k, v in values.items()))
        return "; ".join(parts)


def grid(total_s: float, dt_s: float, knots: Sequence[float] = ()) -> np.ndarray:
    """Sample times 0, dt, … up to ``total_s``, with the protocol's ``knots`` added (s)."""
    t = np.round(np.arange(0.0, total_s + dt_s / 2, dt_s), 12)
    extra = np.array([k for k in knots if 0.0 < k < t[-1]], dtype=float)
    return np.union1d(t, extra) if extra.size else t


def steady_frequency_f05(coefficients: dict[str, float], activation: float) -> float:
    """f_env (f0.5) whose isometric steady state at L = L_eff = 1 has Af = ``activation`` (Y = 1)."""
    c = coefficients
    sag = c["as2"] if c["as1"] != c["as2"] else 1.0
    nf = c["nf0"]
    return float(c["af"] * nf * (-math.log(1.0 - activation)) ** (1.0 / nf) / sag)


def _run(
    params: Any, t: NDArray[np.float64], f_env: ArrayLike, length: ArrayLike
) -> dict[str, NDArray[np.float64]]:
    from vm_studio.core import simulate_fiber

    return simulate_fiber(params, t, f_env, length)


def run_experiment(
    fiber_db: Any,
    type_indices: Sequence[int],
    key: str,
    settings: dict[str, Any],
    dt_s: float,
    lmax_l0: float,
) -> LabResult:
    """Run experiment ``key`` for each listed type of ``fiber_db`` (a private copy; worker thread)."""
    from vm_studio.model.compile import compile_fiber

    s = {**default_settings(key), **settings}
    run: Callable[..., LabResult] = {
        "tetanus": _tetanus,
        "twitch": _twitch,
        "sag": _sag,
        "yield": _yield,
        "force_length": _force_length,
        "force_velocity": _force_velocity,
    }[key]
    result = run(s, dt_s)
    for n, index in enumerate(type_indices):
        params = compile_fiber(fiber_db, index, lmax_l0)
        name = fiber_db.types[index]["name"] or f"type {index + 1}"
        run(s, dt_s, result, params, name, n)
    return result


# Each experiment is called once without a type (returns the empty LabResult with its labels), then once
# per type (adds curves and numbers to it).
def _tetanus(
    s: dict[str, Any],
    dt: float,
    result: LabResult | None = None,
    params: Any = None,
    name: str = "",
    n: int = 0,
) -> LabResult:
    if result is None:
        return LabResult(
            "tetanus",
            s,
            f"Isometric tetanus at {s['frequency_f05']:g} f0.5, L = {s['length_l0']:g} L0",
            "time",
            "s",
            "force",
            "F0",
        )
    t = grid(s["total_s"], dt, [s["on_s"]])
    f_env = np.where(t < s["on_s"], s["frequency_f05"], 0.0)
    force = _run(params, t, f_env, s["length_l0"])["force_F0"]
    result.curves.append(LabCurve(name, n, 0, t, force))
    last = int(np.flatnonzero(t < s["on_s"])[-1])
    result.summary[name] = {"plateau F0": float(force[last])}
    return result


def twitch_pulse_s(frequency_f05: float, f_half_pps: float) -> float:
    """One interpulse interval at ``frequency_f05`` (s)."""
    return 1.0 / (frequency_f05 * f_half_pps)


def _twitch(
    s: dict[str, Any],
    dt: float,
    result: LabResult | None = None,
    params: Any = None,
    name: str = "",
    n: int = 0,
) -> LabResult:
    if result is None:
        return LabResult(
            "twitch",
            s,
            f"Twitch: one interval at {s['frequency_f05']:g} f0.5, L = {s['length_l0']:g} L0",
            "time",
            "s",
            "force",
            "F0",
        )
    pulse = twitch_pulse_s(s["frequency_f05"], params.coefficients["f_half_pps"])
    t = grid(s["total_s"], dt, [pulse])
    f_env = np.where(t < pulse, s["frequency_f05"], 0.0)
    force = _run(params, t, f_env, s["length_l0"])["force_F0"]
    result.curves.append(LabCurve(f"{name} ({pulse * 1000:.3g} ms)", n, 0, t, force))
    k = int(np.argmax(force))
    result.summary[name] = {"peak F0": float(force[k]), "at ms": float(t[k] * 1000.0)}
    return result


def _sag(
    s: dict[str, Any],
    dt: float,
    result: LabResult | None = None,
    params: Any = None,
    name: str = "",
    n: int = 0,
) -> LabResult:
    if result is None:
        return LabResult(
            "sag",
            s,
            f"Sag at {s['frequency_f05']:g} f0.5, L = {s['length_l0']:g} L0",
            "time",
            "s",
            "force",
            "F0",
        )
    t = grid(s["total_s"], dt)
    force = _run(params, t, s["frequency_f05"], s["length_l0"])["force_F0"]
    result.curves.append(LabCurve(name, n, 0, t, force))
    peak = float(np.max(force))
    final = float(force[-1])
    result.summary[name] = {
        "peak F0": peak,
        "final F0": final,
        "sag %": 100.0 * (1 - final / peak) if peak else 0.0,
    }
    return result


def _yield(
    s: dict[str, Any],
    dt: float,
    result: LabResult | None = None,
    params: Any = None,
    name: str = "",
    n: int = 0,
) -> LabResult:
    start, span, v = s["stretch_start_s"], s["stretch_s"], s["velocity_l0_per_s"]
    if result is None:
        end_l = s["length_l0"] + v * span
        return LabResult(
            "yield",
            s,
            f"Yield: {s['length_l0']:g} → {end_l:.3g} L0 at {v:g} L0/s, {s['frequency_f05']:g} f0.5 "
            "(dashed: without yield)",
            "time",
            "s",
            "force",
            "F0",
        )
    t = grid(s["total_s"], dt, [start, start + span])
    knots_t = [0.0, start, start + span, max(t[-1], start + span) + 1.0]
    knots_l = [s["length_l0"], s["length_l0"], s["length_l0"] + v * span, s["length_l0"] + v * span]
    length = np.interp(t, knots_t, knots_l)
    if length.max() > L_HIGH:
        raise ValueError(f"the stretch reaches {length.max():.3g} L0, over {L_HIGH:g} L0: shorten it")
    force = _run(params, t, s["frequency_f05"], length)["force_F0"]
    result.curves.append(LabCurve(name, n, 0, t, force))
    end = int(np.searchsorted(t, start + span)) - 1  # the last sample still lengthening
    numbers = {"end of stretch F0": float(force[min(end, len(t) - 1)])}
    if params.coefficients["cy"] != 0.0:
        no_yield = replace(params, coefficients={**params.coefficients, "cy": 0.0})
        plain = _run(no_yield, t, s["frequency_f05"], length)["force_F0"]
        result.curves.append(LabCurve(f"{name} without yield", n, 1, t, plain, legend=False))
        numbers["without yield F0"] = float(plain[min(end, len(t) - 1)])
    result.summary[name] = numbers
    return result


def _force_length(
    s: dict[str, Any],
    dt: float,
    result: LabResult | None = None,
    params: Any = None,
    name: str = "",
    n: int = 0,
) -> LabResult:
    lengths = np.linspace(s["length_min_l0"], s["length_max_l0"], int(s["points"]))
    if result is None:
        if not s["length_max_l0"] > s["length_min_l0"]:
            raise ValueError("the length range must end above its start")
        freqs = _styled(s["frequencies_f05"])
        return LabResult(
            "force_length",
            s,
            f"Active force-length at {freqs} f0.5 (steady after {s['hold_s']:g} s; passive black)",
            "length",
            "L0",
            "force",
            "F0",
        )
    t = grid(s["hold_s"], dt)
    passive = np.array([float(_run(params, t[:2], 0.0, L)["force_F0"][-1]) for L in lengths])
    if n == 0:  # FPE1 is global: one passive curve
        result.curves.append(LabCurve("passive", 7, 3, lengths, passive))
    numbers = {}
    for k, f in enumerate(s["frequencies_f05"]):
        steady = np.array([float(_run(params, t, f, L)["force_F0"][-1]) for L in lengths])
        active = steady - passive
        result.curves.append(LabCurve(f"{name} {f:g} f0.5", n, k, lengths, active, legend=k == 0))
        numbers[f"L at peak ({f:g} f0.5)"] = float(lengths[int(np.argmax(active))])
    result.summary[name] = numbers
    return result


def _force_velocity(
    s: dict[str, Any],
    dt: float,
    result: LabResult | None = None,
    params: Any = None,
    name: str = "",
    n: int = 0,
) -> LabResult:
    if result is None:
        levels = _styled(s["activations"])
        return LabResult(
            "force_velocity",
            s,
            f"Force-velocity at Af = {levels} (force as the ramp passes L = 1)",
            "velocity",
            "L0/s",
            "force",
            "F0",
        )
    c = params.coefficients
    vmax = c["vmax_l0_per_s"]
    velocities = np.linspace(0.98 * vmax, -s["lengthening"] * vmax, int(s["points"]))
    numbers = {}
    for k, activation in enumerate(s["activations"]):
        f = min(steady_frequency_f05(c, activation), F_HIGH)
        forces = [_fv_point(params, s["hold_s"], dt, f, float(v)) for v in velocities]
        result.curves.append(
            LabCurve(
                f"{name} Af {activation:g} ({f:.3g} f0.5)", n, k, velocities, np.array(forces), legend=k == 0
            )
        )
        numbers[f"isometric F0 (Af {activation:g})"] = _fv_point(params, s["hold_s"], dt, f, 0.0)
    result.summary[name] = numbers
    return result


#: Half the length change of a force-velocity ramp (L0): the ramp runs from 1 - d to 1 + d (or back).
FV_HALF_RAMP_L0 = 0.05


def _fv_point(params: Any, hold_s: float, dt: float, f: float, velocity: float) -> float:
    """Force (F0) at L = 1 of an isovelocity ramp at ``velocity`` after ``hold_s`` isometric at f."""
    if velocity == 0.0:
        t = grid(hold_s, dt)
        return float(_run(params, t, f, 1.0)["force_F0"][-1])
    half = FV_HALF_RAMP_L0 / abs(velocity)
    mid = hold_s + half
    t = grid(hold_s + 2 * half + dt, dt, [hold_s, mid, hold_s + 2 * half])
    start_l = 1.0 - velocity * half
    length = np.interp(t, [0.0, hold_s, hold_s + 2 * half], [start_l, start_l, 1.0 + velocity * half])
    k = int(np.argmin(np.abs(t - mid)))
    return float(_run(params, t, f, length)["force_F0"][k])


__all__ = [
    "EXPERIMENTS",
    "Experiment",
    "LabCurve",
    "LabResult",
    "Setting",
    "default_settings",
    "grid",
    "run_experiment",
    "steady_frequency_f05",
    "twitch_pulse_s",
]
