"""Random muscles, input scenarios and exported cases of benchmarks/accuracy_campaign.py.

Everything here is deterministic: a muscle or a scenario is a function of its numpy ``Generator`` (or of
nothing, for the built-in case), so ``numpy.random.default_rng([seed, index])`` always gives the same
muscle. Muscles are built the way the application builds them: a
:class:`~vm_studio.model.muscles.MuscleDatabase` on one of the shipped fibre-type databases
(``databases/human.yaml``, ``databases/feline.yaml``), a :class:`~vm_studio.model.muscles.Muscle` row with
default-apportioned compositions, checked by :mod:`vm_studio.model.validation` (no errors) and compiled
by :func:`vm_studio.model.compile.compile_muscle`.

Scenario inputs are samples on a uniform grid of step ``dt`` starting at t = 0; between samples they are
linear (the core's convention), so a reference must be driven by ``np.interp`` of the same samples with
the sample times as knots (:func:`interpolant`).

The path of every randomised scenario carries a dither of :data:`PATH_DITHER_L0` (1e-6 L0) at
:data:`PATH_DITHER_HZ` (3.7 Hz). With exactly constant inputs the state becomes stationary to rounding,
and scipy's Radau then declares most of its Newton solves non-converged (the successive increments are
rounding noise, so their ratio is >= 1) and halves its step again and again: a 0.1 s passive hold could
take hours. The dither keeps the solution moving; it is part of the input that both the schemes and the
reference see.

Public functions
----------------
- :func:`fiber_database` (name) -> FiberTypeDatabase
- :func:`build_muscle` (fiber_db_name, mass_g, l0_cm, l0t_cm, fascicle_lmax_l0, ur, composition, mode,
  name) -> (info dict, BlockParameters)
- :func:`random_muscle` (rng, name) -> (info dict, BlockParameters)
- :func:`slack_case_muscle` () -> (info dict, BlockParameters)
- :func:`tendon_length_l0t`, :func:`fascicle_path_m`, :func:`rest_path_m`, :func:`path_lmax_m`
- scenario functions ``(params, dt, rng=None) -> Scenario``: :func:`slack_reengage`,
  :func:`fast_length_changes`, :func:`steps_and_bursts`, :func:`slow_activation_ramps`,
  :func:`passive_stretch`, :func:`fes_trains`, :func:`isometric_step`, and :func:`slack_builtin`
  (the built-in case); :data:`SCENARIOS`, :func:`applicable_scenarios`
- :func:`time_grid`, :func:`interpolant`
- :func:`save_exported_case` / :func:`load_exported_case`: the small .npz files of ``--export-worst``
"""

from __future__ import annotations

import ast
import bisect
import json
import math
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np

from vm_studio.core import BlockParameters
from vm_studio.model import derived, storage, validation
from vm_studio.model.compile import compile_muscle
from vm_studio.model.muscles import Muscle, MuscleDatabase

__all__ = [
    "FIBER_DATABASES",
    "RECRUITMENT_MODES",
    "SCENARIOS",
    "ExportedCase",
    "Scenario",
    "applicable_scenarios",
    "build_muscle",
    "fascicle_path_m",
    "fast_length_changes",
    "fes_trains",
    "fiber_database",
    "interpolant",
    "isometric_step",
    "load_exported_case",
    "passive_stretch",
    "path_lmax_m",
    "random_muscle",
    "rest_path_m",
    "save_exported_case",
    "slack_builtin",
    "slack_case_muscle",
    "slack_reengage",
    "slow_activation_ramps",
    "steps_and_bursts",
    "tendon_length_l0t",
    "time_grid",
]

REPO = Path(__file__).resolve().parents[1]
DATABASES = REPO / "databases"
#: Fibre-type databases a random muscle is drawn from (file stem -> file name under databases/).
FIBER_DATABASES = {"human": "human.yaml", "feline": "feline.yaml"}
#: Recruitment modes a random muscle is drawn from (uniformly).
RECRUITMENT_MODES = ("natural", "natural_no_leff", "natural_continuous", "fes")
#: Type names of the shipped databases, in rank order.
TYPE_NAMES = ("SS", "S", "F")
#: Random-muscle ranges (the log-uniform ones are drawn uniformly in log).
MASS_G_RANGE = (1.0, 500.0)
L0_CM_RANGE = (1.0, 30.0)
L0T_OVER_L0_RANGE = (0.05, 10.0)
UNITS_PER_TYPE_RANGE = (1, 20)
UR_RANGE = (0.3, 0.95)
FASCICLE_LMAX_L0_RANGE = (1.05, 1.5)
#: Probability that each of SS, S, F is among a random muscle's types (redrawn if none is).
TYPE_PROBABILITY = (0.3, 0.7, 0.7)
#: Resampling limit of :func:`random_muscle` (a draw failing validation is redrawn).
MAX_DRAWS = 100


# =============================================================================== muscles
@cache
def _fiber_db_cached(name: str):
    return storage.load_fiber_db(DATABASES / FIBER_DATABASES[name])


def fiber_database(name: str):
    """The shipped fibre-type database ``name`` ("human" or "feline"), loaded once per process.

    The returned object is shared: do not edit it.
    """
    if name not in FIBER_DATABASES:
        raise KeyError(f"unknown fibre-type database {name!r}; expected one of {', '.join(FIBER_DATABASES)}")
    return _fiber_db_cached(name)


def build_muscle(
    fiber_db_name: str,
    mass_g: float,
    l0_cm: float,
    l0t_cm: float,
    fascicle_lmax_l0: float,
    ur: float,
    composition: dict,
    mode: str,
    name: str = "muscle",
) -> tuple[dict, BlockParameters]:
    """Build, validate and compile one muscle through the model layer.

    Parameters
    ----------
    fiber_db_name : {"human", "feline"}
    mass_g, l0_cm, l0t_cm : float
        Muscle mass (g), optimal fascicle length (cm), tendon length at F0 (cm).
    fascicle_lmax_l0 : float
        Wanted fascicle Lmax (L0); the path Lmax is set to L0T·LT* + Lmax·L0 (spec 3.2, LT* from
        :func:`vm_studio.model.derived.tendon_length_at_lmax_l0t`), so the compiled
        ``fascicle_lmax_l0`` equals it to rounding.
    ur : float
        Activation at which all units are recruited.
    composition : dict
        ``{type name: (PCSA fraction, number of units)}``; units are apportioned with the database
        default method (spec 4.1).
    mode : str
        Recruitment mode of the muscle database.

    Returns
    -------
    (info, params)
        ``info``: the muscle's parameters as flat CSV-ready values (derived F0 and fascicle Lmax
        included); ``params``: the compiled :class:`~vm_studio.core.BlockParameters`.

    Raises
    ------
    ValueError
        If validation reports an error or compilation fails (the message names the problems).
    """
    fiber_db = fiber_database(fiber_db_name)
    lt_star = derived.tendon_length_at_lmax_l0t(fiber_db.globals)
    path_lmax_cm = l0t_cm * lt_star + fascicle_lmax_l0 * l0_cm
    db = MuscleDatabase(fiber_db, FIBER_DATABASES[fiber_db_name], recruitment_mode=mode)
    db.insert_muscle(
        0, Muscle(name, float(mass_g), float(l0_cm), float(l0t_cm), float(path_lmax_cm), float(ur))
    )
    for type_name, (fraction, n_units) in composition.items():
        db.set_composition(0, type_name, float(fraction), int(n_units))
    issues = validation.errors(validation.validate_fiber_db(fiber_db) + validation.validate_muscle(db, 0))
    if issues:
        raise ValueError("; ".join(issue.message for issue in issues))
    params = compile_muscle(db, 0)
    muscle = db.muscles[0]
    info = {
        "muscle": name,
        "fiber_db": fiber_db_name,
        "mode": mode,
        "mass_g": float(mass_g),
        "l0_cm": float(l0_cm),
        "l0t_cm": float(l0t_cm),
        "l0t_over_l0": float(l0t_cm) / float(l0_cm),
        "path_lmax_cm": float(path_lmax_cm),
        "fascicle_lmax_l0": float(params.fascicle_lmax_l0),
        "ur": float(ur),
        "types": ";".join(f"{t}:{c.fraction:.4g}/{c.n_units}" for t, c in muscle.composition.items()),
        "n_units": int(params.n_units),
        "f0_n": float(params.f0_n),
        "tendon_stiffness_f0_per_l0": float(params.globals["ct"] * params.l0_m / params.l0t_m),
    }
    return info, params


def _log_uniform(rng, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _draw(rng, name: str) -> tuple:
    db_name = str(rng.choice(list(FIBER_DATABASES)))
    mass_g = _log_uniform(rng, *MASS_G_RANGE)
    l0_cm = _log_uniform(rng, *L0_CM_RANGE)
    l0t_cm = l0_cm * _log_uniform(rng, *L0T_OVER_L0_RANGE)
    lmax = float(rng.uniform(*FASCICLE_LMAX_L0_RANGE))
    ur = float(rng.uniform(*UR_RANGE))
    mode = str(rng.choice(RECRUITMENT_MODES))
    # one to three types: a non-empty subset of {SS, S, F}, each type in with probability TYPE_PROBABILITY
    while True:
        mask = rng.random(3) < np.array(TYPE_PROBABILITY)
        if mask.any():
            break
    names = [t for t, m in zip(TYPE_NAMES, mask, strict=True) if m]
    fractions = rng.dirichlet(np.ones(len(names)))
    composition = {}
    lo, hi = UNITS_PER_TYPE_RANGE
    for t, x in zip(names, fractions, strict=True):
        # log-uniform integer in [lo, hi]: small unit counts are as common as large ones in ratio
        n = 1 if mode == "natural_continuous" else int(min(hi, math.floor(_log_uniform(rng, lo, hi + 1))))
        composition[t] = (float(x), n)
    return db_name, mass_g, l0_cm, l0t_cm, lmax, ur, composition, mode, name


def random_muscle(rng: np.random.Generator, name: str = "random") -> tuple[dict, BlockParameters]:
    """A random valid muscle from ``rng`` (same generator state -> same muscle).

    Ranges: mass 1-500 g and L0 1-30 cm (log-uniform); L0T/L0 0.05-10 (log-uniform); fascicle Lmax
    1.05-1.5 L0 (uniform, through the path Lmax, see :func:`build_muscle`); Ur 0.3-0.95; one fibre-type
    database (human or feline); a non-empty subset of its types SS, S, F (each in with probability
    :data:`TYPE_PROBABILITY`, redrawn when empty) with Dirichlet(1) PCSA fractions
    and 1-20 units per type (log-uniform integer; 1 unit per type in natural_continuous mode, which lumps
    each type into one unit as the VM 4.0 GUI does); recruitment mode uniform over natural,
    natural_no_leff, natural_continuous and fes. A draw that fails validation or compilation is redrawn
    (at most :data:`MAX_DRAWS` times, then ValueError).

    Returns
    -------
    (info, params)
        See :func:`build_muscle`; ``info`` has also ``draws`` (1 = first draw accepted).
    """
    last = ""
    for attempt in range(1, MAX_DRAWS + 1):
        args = _draw(rng, name)
        try:
            info, params = build_muscle(*args)
        except ValueError as exc:
            last = str(exc)
            continue
        info["draws"] = attempt
        return info, params
    raise ValueError(f"no valid random muscle in {MAX_DRAWS} draws; last problem: {last}")


#: The built-in slack/re-engagement muscle: human S only, 1 unit, L0T/L0 = 1.5, Ur 0.4, natural.
SLACK_CASE_MUSCLE = {
    "fiber_db_name": "human",
    "mass_g": 1.0,
    "l0_cm": 1.0,
    "l0t_cm": 1.5,
    "fascicle_lmax_l0": 1.3,
    "ur": 0.4,
    "composition": {"S": (1.0, 1)},
    "mode": "natural",
    "name": "slack_case",
}


def slack_case_muscle() -> tuple[dict, BlockParameters]:
    """The small single-unit slow muscle of the built-in case (see :data:`SLACK_CASE_MUSCLE`)."""
    info, params = build_muscle(**SLACK_CASE_MUSCLE)
    info["draws"] = 0
    return info, params


# =============================================================================== lengths
def tendon_length_l0t(params: BlockParameters, force_f0: float) -> float:
    """Tendon length (L0T) carrying ``force_f0`` (F0 > 0): the inverse of FSE (spec 1.1)."""
    g = params.globals
    y = float(force_f0) / (g["ct"] * g["kt"])
    if not y > 0.0:
        raise ValueError(f"the tendon force must be > 0 F0, got {force_f0!r}")
    inner = y + math.log(-math.expm1(-y)) if y > 30.0 else math.log(math.expm1(y))
    return g["kt"] * inner + g["lrt"]


def _fpe1_f0(params: BlockParameters, l_l0: float) -> float:
    g = params.globals
    return g["c1"] * g["k1"] * derived.softplus((l_l0 / params.fascicle_lmax_l0 - g["lr1"]) / g["k1"])


def fascicle_path_m(params: BlockParameters, l_l0: float, tendon_force_f0: float | None = None) -> float:
    """Path length (m) with the fascicle at ``l_l0`` (L0) and the tendon carrying ``tendon_force_f0``
    (F0; default: the passive force FPE1(l_l0, V = 0), i.e. the passive equilibrium at that fascicle
    length)."""
    force = _fpe1_f0(params, l_l0) if tendon_force_f0 is None else float(tendon_force_f0)
    return float(l_l0) * params.l0_m + params.l0t_m * tendon_length_l0t(params, force)


def rest_path_m(params: BlockParameters) -> float:
    """Passive rest path (m): the path whose passive equilibrium puts the fascicle at 1 L0."""
    return fascicle_path_m(params, 1.0)


def path_lmax_m(params: BlockParameters) -> float:
    """Path (m) whose passive equilibrium puts the fascicle at its Lmax (= the muscle's path Lmax)."""
    return fascicle_path_m(params, params.fascicle_lmax_l0)


# =============================================================================== scenarios
@dataclass(frozen=True)
class Scenario:
    """Sampled inputs of one run: ``t`` (s, uniform grid of step ``dt`` from 0), ``activation``,
    ``path_m`` (m) and ``stimulus_pps`` (pps, or None outside FES mode); linear between samples.
    ``info`` holds the scenario's drawn parameters (JSON-serialisable)."""

    name: str
    dt: float
    t: np.ndarray
    activation: np.ndarray
    path_m: np.ndarray
    stimulus_pps: np.ndarray | None
    info: dict = field(default_factory=dict)

    def inputs(self) -> tuple:
        """(t, activation, path_m, stimulus_pps)."""
        return self.t, self.activation, self.path_m, self.stimulus_pps


def time_grid(duration_s: float, dt: float) -> np.ndarray:
    """0, dt, 2 dt, ..., n dt with n = round(duration/dt) (rounded to 1e-12 s)."""
    n = max(1, round(float(duration_s) / float(dt)))
    return np.round(np.arange(n + 1) * float(dt), 12)


def interpolant(t: np.ndarray, samples: np.ndarray):
    """The piecewise-linear function through (t, samples) as a scalar callable.

    Same values as ``np.interp(x, t, samples)`` (constant beyond the ends) to rounding, ~10x faster per
    scalar call (the Radau reference calls it a few hundred thousand times per case).
    """
    ts = [float(x) for x in np.asarray(t, dtype=float)]
    ys = [float(y) for y in np.asarray(samples, dtype=float)]
    if len(ts) != len(ys) or len(ts) < 1:
        raise ValueError("t and samples must be non-empty and of the same length")
    first, last, n = ts[0], ts[-1], len(ts)

    def f(x: float) -> float:
        x = float(x)
        if x <= first:
            return ys[0]
        if x >= last:
            return ys[-1]
        j = bisect.bisect_right(ts, x) - 1
        if j >= n - 1:
            return ys[-1]
        x0 = ts[j]
        return ys[j] + (ys[j + 1] - ys[j]) / (ts[j + 1] - x0) * (x - x0)

    return f


def _u(rng, lo: float, hi: float, nominal: float | None = None) -> float:
    """Uniform draw, or the nominal value (default mid-range) without a generator."""
    if rng is None:
        return 0.5 * (lo + hi) if nominal is None else float(nominal)
    return float(rng.uniform(lo, hi))


def _round_duration(d: float) -> float:
    """Durations are whole multiples of 10 ms so that every dt of the campaign divides them."""
    return math.ceil(d * 100.0 - 1e-9) / 100.0


def _piecewise(t: np.ndarray, knots: list[tuple[float, float]]) -> np.ndarray:
    ts, vs = zip(*knots, strict=True)
    return np.interp(t, np.asarray(ts, dtype=float), np.asarray(vs, dtype=float))


def _steps(t: np.ndarray, changes: list[tuple[float, float]], start: float = 0.0) -> np.ndarray:
    """Value ``start``, then each (time, value) from that time on (sampled: a ramp over one dt)."""
    out = np.full_like(t, float(start))
    for when, value in changes:
        out[t >= when - 1e-12] = value
    return out


def _fes_stimulus(params: BlockParameters, t: np.ndarray) -> np.ndarray | None:
    """Constant stimulus at f0.5 of the fastest type for FES muscles, None for the other modes."""
    if params.recruitment_mode != "fes":
        return None
    return np.full_like(t, float(np.max(params.types["f_half_pps"])))


#: Amplitude (L0) and frequency (Hz) of the path dither of the randomised scenarios (module docstring).
PATH_DITHER_L0 = 1e-6
PATH_DITHER_HZ = 3.7


def _scenario(name, params, dt, t, act, path, stim=None, info=None, dither=True) -> Scenario:
    if stim is None:
        stim = _fes_stimulus(params, t)
    if dither:
        path = path + PATH_DITHER_L0 * params.l0_m * np.sin(2.0 * np.pi * PATH_DITHER_HZ * t)
    return Scenario(
        name=name,
        dt=float(dt),
        t=t,
        activation=np.asarray(act, dtype=float),
        path_m=np.asarray(path, dtype=float),
        stimulus_pps=None if stim is None else np.asarray(stim, dtype=float),
        info={k: (round(v, 6) if isinstance(v, float) else v) for k, v in (info or {}).items()},
    )


def slack_reengage(params: BlockParameters, dt: float, rng=None) -> Scenario:
    """Slack tendon and re-engagement under activation (2-3 s).

    Activation 0.3 - 0.3 cos(2π 1.5 t) (0..0.6); path = centre + A sin(2π t) at 1 Hz with
    A = clip(0.1 + 0.02 L0T/L0, 0.1, 0.3) L0 (x 0.8-1.2), at most half the range from 0.6 L0 to the
    fascicle Lmax; centre = the passive rest path, lowered if needed so that the top stays below the
    path Lmax. On each shortening half-cycle the (passive or weakly active) fascicle does not follow the
    path and the tendon goes slack; activation then takes up the slack and re-engages the tendon.
    """
    lt_ratio = params.l0t_m / params.l0_m
    amp_l0 = min(0.3, max(0.1, 0.1 + 0.02 * lt_ratio)) * _u(rng, 0.8, 1.2, 1.0)
    amp_l0 = min(amp_l0, 0.5 * (params.fascicle_lmax_l0 - 0.6))
    amp = amp_l0 * params.l0_m
    centre = min(rest_path_m(params), path_lmax_m(params) - amp)
    duration = _round_duration(_u(rng, 2.0, 3.0, 2.5))
    t = time_grid(duration, dt)
    act = 0.3 - 0.3 * np.cos(2.0 * np.pi * 1.5 * t)
    path = centre + amp * np.sin(2.0 * np.pi * t)
    return _scenario(
        "slack_reengage", params, dt, t, act, path, info={"amp_l0": amp_l0, "duration_s": duration}
    )


def slack_builtin(params: BlockParameters, dt: float, rng=None) -> Scenario:
    """The built-in case: 3 s of activation 0.3 - 0.3 cos(2π 1.5 t) and a 1 Hz path sinusoid of
    :data:`SLACK_BUILTIN_AMPLITUDE_M` around the passive rest path (see :func:`slack_case_muscle`).

    With the built-in muscle, on each shortening half-cycle the tendon goes slack (force ~0) while the
    unit is recruited, the fascicle shortens freely at ~2 L0/s and then re-engages the tendon.
    The path has no dither (it never holds still). ``rng`` is ignored.
    """
    t = time_grid(3.0, dt)
    act = 0.3 - 0.3 * np.cos(2.0 * np.pi * 1.5 * t)
    path = rest_path_m(params) + SLACK_BUILTIN_AMPLITUDE_M * np.sin(2.0 * np.pi * t)
    info = {"amp_m": SLACK_BUILTIN_AMPLITUDE_M}
    return _scenario("slack_builtin", params, dt, t, act, path, info=info, dither=False)


#: Path amplitude of :func:`slack_builtin` (m).
SLACK_BUILTIN_AMPLITUDE_M = 0.003


def _active_path(params: BlockParameters, l_l0: float) -> float:
    """Path with the fascicle at ``l_l0`` and the tendon at its length at F0 (full activation)."""
    return l_l0 * params.l0_m + params.l0t_m


def fast_length_changes(params: BlockParameters, dt: float, rng=None) -> Scenario:
    """Fast shortening and stretch to the ends of the range at full activation (~0.8-1.6 s).

    Passive rest path for 50 ms while the activation ramps 0 -> 1 over 50 ms from t = 20 ms, then the path
    ramps (at 1-3 L0/s, fascicle equivalent) to the fascicle-equivalent short end 0.55-0.7 L0, holds
    0.1 s, ramps to 0.95-1.0 fascicle Lmax, holds 0.1 s, and ramps back to 1 L0 (tendon at L0T) and holds
    0.1 s. Activation stays 1.
    """
    l0 = params.l0_m
    lo = _u(rng, 0.55, 0.7)
    hi = params.fascicle_lmax_l0 * _u(rng, 0.95, 1.0, 0.98)
    v1, v2, v3 = (_u(rng, 1.0, 3.0, 2.0) for _ in range(3))
    p_rest = rest_path_m(params)
    p_lo, p_hi, p_mid = _active_path(params, lo), _active_path(params, hi), _active_path(params, 1.0)
    knots = [(0.0, p_rest), (0.05, p_rest)]
    tk = 0.05
    for target, v, hold in ((p_lo, v1, 0.1), (p_hi, v2, 0.1), (p_mid, v3, 0.1)):
        tk += abs(target - knots[-1][1]) / (v * l0)
        knots.append((tk, target))
        tk += hold
        knots.append((tk, target))
    duration = _round_duration(tk)
    t = time_grid(duration, dt)
    path = _piecewise(t, knots)
    act = _piecewise(t, [(0.0, 0.0), (0.02, 0.0), (0.07, 1.0), (duration, 1.0)])
    info = {"lo_l0": lo, "hi_l0": hi, "v1_l0_per_s": v1, "v2_l0_per_s": v2, "v3_l0_per_s": v3}
    return _scenario("fast_length_changes", params, dt, t, act, path, info=info)


def steps_and_bursts(params: BlockParameters, dt: float, rng=None) -> Scenario:
    """Activation steps and a 5-10 Hz burst train on a moving path (1.2 s).

    Steps 0 -> a1 (t = 0.05) -> a2 (0.2) -> a3 (0.35) -> 0 (0.5) with a1..a3 in 0.05-1; then a square
    burst train 0 / 0.3-1 at 5-10 Hz (duty 0.5) from 0.6 to 1.1 s; 0 afterwards. Path: the fascicle
    equivalent of 0.9-1.1 L0 at 0.3 F0 plus a 0.5-2 Hz sinusoid of 0.03-0.1 L0.
    """
    a1, a2, a3 = (_u(rng, 0.05, 1.0) for _ in range(3))
    burst_hz = _u(rng, 5.0, 10.0)
    burst_level = _u(rng, 0.3, 1.0)
    l_mid = _u(rng, 0.9, 1.1, 1.0)
    amp_l0 = _u(rng, 0.03, 0.1)
    path_hz = _u(rng, 0.5, 2.0)
    phase = _u(rng, 0.0, 2.0 * np.pi, 0.0)
    t = time_grid(1.2, dt)
    act = _steps(t, [(0.05, a1), (0.2, a2), (0.35, a3), (0.5, 0.0)])
    in_train = (t >= 0.6 - 1e-12) & (t < 1.1 - 1e-12)
    on = ((t - 0.6) * burst_hz) % 1.0 < 0.5
    act = np.where(in_train & on, burst_level, act)
    centre = fascicle_path_m(params, l_mid, 0.3)
    path = centre + amp_l0 * params.l0_m * np.sin(2.0 * np.pi * path_hz * t + phase)
    info = {"a1": a1, "a2": a2, "a3": a3, "burst_hz": burst_hz, "burst_level": burst_level, "l_mid_l0": l_mid,
            "amp_l0": amp_l0, "path_hz": path_hz}  # fmt: skip
    return _scenario("steps_and_bursts", params, dt, t, act, path, info=info)


def slow_activation_ramps(params: BlockParameters, dt: float, rng=None) -> Scenario:
    """Slow activation ramp 0 -> 1 -> 0 through every recruitment threshold, on a constant path.

    0 until 0.05 s, linear to 1 over 0.5-1 s, linear back to 0 over 0.5-1 s, then 0.1 s at 0
    (total 1.2-2.2 s). Path: fascicle equivalent of 0.85-1.15 L0 at 0.5 F0.
    """
    up = _u(rng, 0.5, 1.0)
    down = _u(rng, 0.5, 1.0)
    l_mid = min(_u(rng, 0.85, 1.15, 1.0), params.fascicle_lmax_l0)
    duration = _round_duration(0.05 + up + down + 0.1)
    t = time_grid(duration, dt)
    act = _piecewise(t, [(0.0, 0.0), (0.05, 0.0), (0.05 + up, 1.0), (0.05 + up + down, 0.0), (duration, 0.0)])
    path = np.full_like(t, fascicle_path_m(params, l_mid, 0.5))
    info = {"up_s": up, "down_s": down, "l_mid_l0": l_mid}
    return _scenario("slow_activation_ramps", params, dt, t, act, path, info=info)


def passive_stretch(params: BlockParameters, dt: float, rng=None) -> Scenario:
    """Passive stretch-release (activation 0): rest path for 50 ms, ramp (0.5-3 L0/s) to the passive
    path of 0.95-1.0 fascicle Lmax, hold 0.1-0.2 s, ramp back (0.5-3 L0/s), hold 0.1 s."""
    top = params.fascicle_lmax_l0 * _u(rng, 0.95, 1.0, 0.98)
    v1, v2 = _u(rng, 0.5, 3.0), _u(rng, 0.5, 3.0)
    hold = _u(rng, 0.1, 0.2)
    p_rest, p_top = rest_path_m(params), fascicle_path_m(params, top)
    t1 = 0.05 + (p_top - p_rest) / (v1 * params.l0_m)
    t2 = t1 + hold
    t3 = t2 + (p_top - p_rest) / (v2 * params.l0_m)
    duration = _round_duration(t3 + 0.1)
    t = time_grid(duration, dt)
    path = _piecewise(
        t, [(0.0, p_rest), (0.05, p_rest), (t1, p_top), (t2, p_top), (t3, p_rest), (duration, p_rest)]
    )
    info = {"top_l0": top, "v1_l0_per_s": v1, "v2_l0_per_s": v2, "hold_s": hold}
    return _scenario("passive_stretch", params, dt, t, np.zeros_like(t), path, info=info)


def fes_trains(params: BlockParameters, dt: float, rng=None) -> Scenario:
    """FES stimulus trains (FES muscles only; 1.2 s).

    Activation (the recruited fraction) ramps 0 -> 1 over 0.5 s and holds. Stimulus (pps): 0, then trains
    at f1 from 0.05 to 0.45 s and at f2 from 0.6 to 1.0 s, 0 between and after; f1, f2 are 0.5-2 x the
    largest f0.5 of the muscle's types. Path: fascicle equivalent of 0.9-1.1 L0 at 0.3 F0.
    """
    if params.recruitment_mode != "fes":
        raise ValueError("fes_trains needs a muscle in fes recruitment mode")
    f_top = float(np.max(params.types["f_half_pps"]))
    f1, f2 = f_top * _u(rng, 0.5, 2.0, 1.0), f_top * _u(rng, 0.5, 2.0, 2.0)
    l_mid = _u(rng, 0.9, 1.1, 1.0)
    t = time_grid(1.2, dt)
    act = _piecewise(t, [(0.0, 0.0), (0.5, 1.0), (1.2, 1.0)])
    stim = _steps(t, [(0.05, f1), (0.45, 0.0), (0.6, f2), (1.0, 0.0)])
    path = np.full_like(t, fascicle_path_m(params, l_mid, 0.3))
    info = {"f1_pps": f1, "f2_pps": f2, "l_mid_l0": l_mid}
    return _scenario("fes_trains", params, dt, t, act, path, stim=stim, info=info)


def isometric_step(params: BlockParameters, dt: float, rng=None) -> Scenario:
    """Constant path (the passive path of 0.7-1.2 L0, at most the fascicle Lmax) with an activation step
    0 -> 0.2-1 at 0.1 s and back to 0 at 0.5 s (0.8 s)."""
    l_fix = min(_u(rng, 0.7, 1.2, 1.0), params.fascicle_lmax_l0)
    level = _u(rng, 0.2, 1.0, 1.0)
    t = time_grid(0.8, dt)
    act = _steps(t, [(0.1, level), (0.5, 0.0)])
    path = np.full_like(t, fascicle_path_m(params, l_fix))
    return _scenario("isometric_step", params, dt, t, act, path, info={"l_l0": l_fix, "level": level})


#: The randomised scenarios by name, with their stable codes (the codes seed each scenario's generator).
SCENARIOS = {
    "slack_reengage": (1, slack_reengage),
    "fast_length_changes": (2, fast_length_changes),
    "steps_and_bursts": (3, steps_and_bursts),
    "slow_activation_ramps": (4, slow_activation_ramps),
    "passive_stretch": (5, passive_stretch),
    "fes_trains": (6, fes_trains),
    "isometric_step": (7, isometric_step),
}


def applicable_scenarios(params: BlockParameters) -> list[str]:
    """Names of :data:`SCENARIOS` that apply to ``params`` (fes_trains only in fes mode), in code order."""
    return [n for n in SCENARIOS if n != "fes_trains" or params.recruitment_mode == "fes"]


# =============================================================================== exported cases
@dataclass
class ExportedCase:
    """A case exported by ``accuracy_campaign.py --export-worst``: inputs, params and reference traces.

    ``reference`` maps ``force_f0``, ``fascicle_length_l0``, ``fascicle_velocity_l0_per_s`` to arrays over
    ``t``; ``reference_kind`` is "radau" (the campaign's tolerances), "radau rtol <r>" (scipy's Radau,
    recomputed by ``rereference_cases.py``), "radau_sampled rtol <r>" (the compiled Radau,
    vm_studio.reference.radau_sampled) or, in files of earlier campaigns, "sdirk2_dt/64"; ``errors``
    holds the errors per scheme against that reference (max |dF| F0, |dL| L0, |dV| L0/s).
    """

    case_id: str
    dt: float
    t: np.ndarray
    activation: np.ndarray
    path_m: np.ndarray
    stimulus_pps: np.ndarray | None
    params: BlockParameters
    reference: dict
    reference_kind: str
    info: dict
    errors: dict


def save_exported_case(path, case: ExportedCase) -> None:
    """Write ``case`` as an .npz (params as the ``repr`` of ``params.to_literal()``; no pickles)."""
    np.savez_compressed(
        path,
        case_id=np.array(case.case_id),
        dt=np.array(case.dt),
        t=case.t,
        activation=case.activation,
        path_m=case.path_m,
        has_stimulus=np.array(case.stimulus_pps is not None),
        stimulus_pps=case.stimulus_pps if case.stimulus_pps is not None else np.zeros(0),
        params_literal=np.array(repr(case.params.to_literal())),
        ref_force_f0=case.reference["force_f0"],
        ref_fascicle_length_l0=case.reference["fascicle_length_l0"],
        ref_fascicle_velocity_l0_per_s=case.reference["fascicle_velocity_l0_per_s"],
        reference_kind=np.array(case.reference_kind),
        info_json=np.array(json.dumps(case.info, sort_keys=True, default=str)),
        errors_json=np.array(json.dumps(case.errors, sort_keys=True)),
    )


def load_exported_case(path) -> ExportedCase:
    """Read a file written by :func:`save_exported_case` (``allow_pickle=False``)."""
    with np.load(path, allow_pickle=False) as z:
        params = BlockParameters.from_literal(ast.literal_eval(str(z["params_literal"])))
        return ExportedCase(
            case_id=str(z["case_id"]),
            dt=float(z["dt"]),
            t=z["t"].copy(),
            activation=z["activation"].copy(),
            path_m=z["path_m"].copy(),
            stimulus_pps=z["stimulus_pps"].copy() if bool(z["has_stimulus"]) else None,
            params=params,
            reference={
                "force_f0": z["ref_force_f0"].copy(),
                "fascicle_length_l0": z["ref_fascicle_length_l0"].copy(),
                "fascicle_velocity_l0_per_s": z["ref_fascicle_velocity_l0_per_s"].copy(),
            },
            reference_kind=str(z["reference_kind"]),
            info=json.loads(str(z["info_json"])),
            errors=json.loads(str(z["errors_json"])),
        )
