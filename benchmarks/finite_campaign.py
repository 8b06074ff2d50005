"""Random legal-input campaign: every output of the musculotendon block must be finite.

Usage::

    python benchmarks/finite_campaign.py --n 5000 [--seed 1] [--illegal 500] [--steps-ms 0.5,1,2]
        [--show 10]

Exit status 0 when every legal scenario ran finite without an error and every illegal one was refused.

Each scenario draws a muscle of the shipped databases ``databases/human_arm.yaml`` and
``databases/feline_hindlimb.yaml`` with a random recruitment mode, a scheme ("auto", "ros2",
"ros2_resolved", "sdirk2") and a step of 0.5, 1 or 2 ms, then runs ``MuscleBlock.simulate`` on

- a random piecewise-linear path inside 0.5 - 1.2 x the muscle's path Lmax, with jumps within one
  sample (0.9 -> 0.5 and 0.5 -> 1.2 x path Lmax among them);
- random activation bursts in 0..1 (ramps or steps, plateaus, full activation);
- in FES mode, random stimulus trains of 0 - 80 pulses/s.

These are legal inputs (inside :attr:`vm_studio.core.MuscleBlock.path_length_range_m`): a scenario
passes when it runs without an exception and every output is finite. ``--illegal N`` adds N scenarios
that leave the legal path range (a jump to 0.1 x path Lmax, a path above the range's top): each must stop
with :class:`vm_studio.core.SimulationError` naming the time and the input, never return a non-finite
number. The scenario generator :func:`random_scenario` is shared with ``tests/core/test_input_ranges.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATABASE_FILES = ("human_arm.yaml", "feline_hindlimb.yaml")
RECRUITMENT_MODES = ("natural", "natural_no_leff", "natural_continuous", "fes")
SCHEMES = ("auto", "ros2", "ros2_resolved", "sdirk2")
STEPS_S = (0.5e-3, 1e-3, 2e-3)
#: Legal path range of the scenarios, in units of the muscle's path Lmax.
PATH_RANGE_LPATH = (0.5, 1.2)


@dataclass(frozen=True)
class CampaignMuscle:
    """One shipped muscle compiled in one recruitment mode; ``path_lmax_m`` from its database row."""

    database: str
    name: str
    mode: str
    params: object
    path_lmax_m: float


@dataclass(frozen=True)
class Scenario:
    """Sampled inputs (linear between samples) of one run and how to run it."""

    muscle: CampaignMuscle
    scheme: str
    dt: float
    t: np.ndarray
    activation: np.ndarray
    path_m: np.ndarray
    stimulus_pps: np.ndarray | None
    legal: bool


def campaign_muscles() -> list[CampaignMuscle]:
    """Every muscle of :data:`DATABASE_FILES` in every recruitment mode."""
    from vm_studio.model.compile import compile_muscle
    from vm_studio.model.storage import load_muscle_db

    out = []
    for filename in DATABASE_FILES:
        for mode in RECRUITMENT_MODES:
            db = load_muscle_db(REPO / "databases" / filename)
            db.set_field("recruitment_mode", mode)
            for row in db.muscles:
                params = compile_muscle(db, row.name)
                out.append(CampaignMuscle(filename, row.name, mode, params, float(row.path_lmax_cm) / 100.0))
    return out


def _bursts(rng: np.random.Generator, t: np.ndarray, high: float) -> np.ndarray:
    """0 with 0-5 random bursts of level 0..``high`` (one in four at ``high``), each with random rise and
    fall ramps of 0-50 ms (0 = a step within one sample)."""
    out = np.zeros_like(t)
    duration = float(t[-1])
    for _ in range(int(rng.integers(0, 6))):
        start = rng.uniform(0.0, duration)
        stop = min(duration, start + rng.uniform(0.02, 0.5))
        level = high if rng.random() < 0.25 else rng.uniform(0.0, high)
        rise, fall = rng.uniform(0.0, 0.05, size=2)
        up = np.clip((t - start) / rise, 0.0, 1.0) if rise > 0.0 else (t >= start).astype(float)
        down = np.clip((stop - t) / fall, 0.0, 1.0) if fall > 0.0 else (t <= stop).astype(float)
        out = np.maximum(out, level * np.minimum(up, down))
    return out


def random_scenario(
    rng: np.random.Generator, muscle: CampaignMuscle, legal: bool = True, steps_s=STEPS_S
) -> Scenario:
    """One random scenario for ``muscle`` (see the module docstring), its step drawn from ``steps_s``;
    ``legal=False`` adds a jump to 0.1 x path Lmax or a stretch to 3 x the top of the muscle's legal path
    range."""
    dt = float(rng.choice(steps_s))
    scheme = str(rng.choice(SCHEMES))
    duration = round(float(rng.uniform(0.1, 0.6)), 2)
    n = max(2, round(duration / dt))
    t = np.round(np.arange(n + 1) * dt, 12)
    lo, hi = PATH_RANGE_LPATH
    lpath = muscle.path_lmax_m
    n_knots = int(rng.integers(2, 7))
    knot_t = np.concatenate(([0.0], np.sort(rng.uniform(0.0, t[-1], n_knots)), [t[-1]]))
    knot_v = rng.uniform(lo, hi, knot_t.shape[0])
    path = np.interp(t, knot_t, knot_v)
    # jumps within one sample: the legal extremes 0.9 -> 0.5 and 0.5 -> 1.2, and random ones
    for _ in range(int(rng.integers(0, 4))):
        k = int(rng.integers(1, t.shape[0]))
        kind = rng.random()
        if kind < 0.3:
            a, b = 0.9, lo
        elif kind < 0.5:
            a, b = lo, hi
        else:
            a, b = rng.uniform(lo, hi, size=2)
        path[k - 1], path[k] = a, b
        hold = int(rng.integers(1, max(2, t.shape[0] - k)))
        path[k : k + hold] = b
    path = np.clip(path, lo, hi) * lpath
    if not legal:
        k = int(rng.integers(1, t.shape[0]))
        if rng.random() < 0.5:
            path[k:] = 0.1 * lpath
        else:
            path[k:] = 3.0 * muscle.params.path_length_range_m[1]
    activation = _bursts(rng, t, 1.0)
    if rng.random() < 0.2:
        activation = np.clip(activation + 0.5 * (1.0 + np.sin(2 * np.pi * rng.uniform(0.5, 10.0) * t)), 0, 1)
    stimulus = _bursts(rng, t, 80.0) if muscle.mode == "fes" else None
    return Scenario(muscle, scheme, dt, t, activation, path, stimulus, legal)


def run_scenario(scenario: Scenario):
    """``MuscleBlock.simulate`` of the scenario: returns the SimulationResult (raises what the core
    raises)."""
    from vm_studio.core import MuscleBlock

    block = MuscleBlock(scenario.muscle.params, dt=scenario.dt, scheme=scenario.scheme)
    return block.simulate(scenario.t, scenario.activation, scenario.path_m, scenario.stimulus_pps)


def all_finite(result) -> bool:
    """True if every output trace of ``result`` is finite."""
    return bool(
        np.all(np.isfinite(result.force_n))
        and np.all(np.isfinite(result.fascicle_length_l0))
        and np.all(np.isfinite(result.fascicle_velocity_l0_per_s))
    )


def describe(index: int, scenario: Scenario) -> str:
    m = scenario.muscle
    return f"#{index} {m.database}:{m.name} {m.mode} {scenario.scheme} dt {scenario.dt * 1e3:g} ms"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=1000, help="legal scenarios (default 1000)")
    parser.add_argument("--illegal", type=int, default=0, help="scenarios leaving the legal path range")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--show", type=int, default=10, help="failures listed (default 10)")
    parser.add_argument(
        "--steps-ms", default="0.5,1,2", help="steps drawn from, in ms, comma-separated (default 0.5,1,2)"
    )
    args = parser.parse_args(argv)
    steps = tuple(float(x) * 1e-3 for x in args.steps_ms.split(","))
    from vm_studio.core import SimulationError

    muscles = campaign_muscles()
    started = time.perf_counter()
    counts = {"finite": 0, "non-finite": 0, "raised": 0, "refused": 0, "illegal-finite": 0}
    shown = 0
    for index in range(args.n + args.illegal):
        legal = index < args.n
        rng = np.random.default_rng([args.seed, index])
        muscle = muscles[int(rng.integers(len(muscles)))]
        scenario = random_scenario(rng, muscle, legal=legal, steps_s=steps)
        try:
            result = run_scenario(scenario)
        except SimulationError as exc:
            key = "raised" if legal else "refused"
            counts[key] += 1
            if legal and shown < args.show:
                shown += 1
                print(f"RAISED {describe(index, scenario)}: {exc}")
            continue
        if all_finite(result):
            counts["finite" if legal else "illegal-finite"] += 1
        else:
            counts["non-finite"] += 1
            if shown < args.show:
                shown += 1
                print(f"NON-FINITE {describe(index, scenario)}")
    elapsed = time.perf_counter() - started
    print(
        f"{args.n} legal scenarios: {counts['finite']} finite, {counts['non-finite']} non-finite, "
        f"{counts['raised']} raised; {args.illegal} illegal: {counts['refused']} refused with an error, "
        f"{counts['illegal-finite']} ran finite ({elapsed:.0f} s)"
    )
    failed = counts["non-finite"] + counts["raised"] + counts["illegal-finite"]
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
