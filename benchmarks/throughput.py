"""Throughput of the VM Studio core versus OpenSim 4.6 Millard2012EquilibriumMuscle (issue 3 item 8).

Scenario (10 s by default): activation 0.5 + 0.4 sin(2 pi t), path 0.30 + 0.01 sin(3 pi t) m, for
1x1, 8x10 and 100x10 (muscles x motor units) at a fixed 1 ms step, reported as motor-unit x simulated
seconds per wall second (per core: the kernel is single-threaded), and x real time. In the same run,
8 OpenSim Millard muscles on the same scenario (prescribed slider coordinates give the path length,
a PrescribedController the excitation), integrated free-running and in 1 ms chunks.

    python benchmarks/throughput.py [--duration 10] [--schemes auto,sdirk2]

Measured on the 2-core benchmark machine (10 s; wall times vary ~20 % with machine load):

| case (one run, 03:25)              | wall s | x real time | MU-s / wall s | vs OpenSim free / 1 ms chunks |
|------------------------------------|--------|-------------|---------------|-------------------------------|
| VM 8x10, sdirk2, before (issue)    |  0.697 |      14     |     1,147     |             -                 |
| VM 8x10, sdirk2 (then default), after | 0.577 |   17     |     1,387     |       1.4x / 42x              |
| VM 8x10, ros2 (then opt-in)        |  0.128 |      78     |     6,268     |       6.4x / 190x             |
| VM 8x10, ros2 + stiff fallback, 04:30 | 0.158 |   63     |     5,059     |       5.0x / 148x             |
| VM 100x10, sdirk2 / ros2           | 8.76 / 1.58 | 1.1 / 6.3 | 1,141 / 6,341 |         -                 |
| VM 8x10, ros2, one-function batch step (session 2) | 0.114 | 88 | 7,046 |  7.0x / 206x        |
| VM 100x10, ros2 (session 2)        |  1.41  |      7.1    |     7,117     |             -                 |
| VM 8x10, auto (default, session 3; ros2 here) | 0.108 | 92 | 7,397 |     7.3x / 206x            |
| VM 100x10, auto (session 3)        |  1.39  |      7.2    |     7,217     |             -                 |
| VM 8x10, sdirk2 (session 3, mechanics sub-steps at omega h <= 0.2) | 0.615 | 16 | 1,301 | 1.3x / 36x |
| VM human_arm 12 muscles / 120 units, auto / sdirk2 (session 3) | 0.314 / 1.38 | 32 / 7.2 | 3,827 / 868 | - |
| VM 8x10, auto, units in SIMD phases with libm-free exp/log (session 4) | 0.083 | 120 | 9,590 | 9.7x / 271x |
| VM 100x10, auto (session 4)        |  0.992 |      10.1   |    10,082     |             -                 |
| VM human_arm 12 muscles / 120 units, auto (session 4) | 0.271 | 37 | 4,425 | -             |
| OpenSim 8 Millard, free-running    |  0.812 |      12     |       -       |             -                 |
| OpenSim 8 Millard, 1 ms chunks     |  24.2  |      0.41   |       -       |             -                 |

(Each session's ratios are against the OpenSim times of its own run; session 3: 0.790 s / 22.3 s;
session 4: 0.806 s / 22.6 s.)

("before" = the issue's measurement; "after" for sdirk2 = the simulate() grid fix only: a time grid
like round(arange(0, T, dt), 12) no longer splits ~6 % of its intervals into two steps in a Python
loop; "auto" is the default since session 3 and runs ros2 on these muscles.) Target (issue 3): >= 2e4
MU-s/s for 8x10 at 1 ms, not reached.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from vm_studio.core import MuscleBatch
from vm_studio.reference.fixtures import mixed_muscle


def activation(t):
    return 0.5 + 0.4 * np.sin(2 * np.pi * t)


def path_m(t):
    return 0.30 + 0.01 * np.sin(3 * np.pi * t)


def vm_case(n_muscles: int, n_units: int, duration_s: float, scheme: str = "auto") -> dict:
    if n_units == 1:
        composition = (("S", 1.0, 1),)
    else:
        composition = (("S", 0.6, n_units // 2), ("F", 0.4, n_units - n_units // 2))
    params = [mixed_muscle(mass_g=80.0 + i, composition=composition, name=f"m{i}") for i in range(n_muscles)]
    t = np.round(np.arange(0.0, duration_s + 5e-4, 1e-3), 12)
    batch = MuscleBatch(params, dt=1e-3, scheme=scheme)
    batch.simulate(t[:5], activation(t[:5]), path_m(t[:5]))  # compile / load the numba cache
    start = time.perf_counter()
    batch.simulate(t, activation(t), path_m(t))
    wall = time.perf_counter() - start
    mu_s = n_muscles * n_units * duration_s / wall
    return {
        "case": f"VM core {n_muscles}x{n_units} (1 ms, {scheme})",
        "wall_s": wall,
        "x_real_time": duration_s / wall,
        "mu_s_per_s": mu_s,
    }


def arm_case(duration_s: float, scheme: str = "auto") -> dict:
    """The 12 muscles of the shipped databases/human_arm.yaml in one batch (a whole-arm model; "auto"
    integrates pectoralis_major_clavicular with ros2_resolved), each near its optimal length:
    path = 0.98 L0T + L0 + 0.05 L0 sin(3 pi t), the same activation as above."""
    from pathlib import Path

    from vm_studio.model.compile import compile_muscle
    from vm_studio.model.storage import load_muscle_db

    db = load_muscle_db(Path(__file__).resolve().parents[1] / "databases" / "human_arm.yaml")
    params = [compile_muscle(db, m.name) for m in db.muscles]
    t = np.round(np.arange(0.0, duration_s + 5e-4, 1e-3), 12)
    paths = np.column_stack([0.98 * p.l0t_m + p.l0_m + 0.05 * p.l0_m * np.sin(3 * np.pi * t) for p in params])
    batch = MuscleBatch(params, dt=1e-3, scheme=scheme)
    batch.simulate(t[:5], activation(t[:5]), paths[:5])  # compile / load the numba cache
    start = time.perf_counter()
    batch.simulate(t, activation(t), paths)
    wall = time.perf_counter() - start
    n_units = sum(p.n_units for p in params)
    return {
        "case": f"VM human_arm {len(params)} muscles/{n_units} units ({scheme})",
        "wall_s": wall,
        "x_real_time": duration_s / wall,
        "mu_s_per_s": n_units * duration_s / wall,
    }


def opensim_cases(duration_s: float) -> list[dict]:
    try:
        import opensim as osim
    except Exception as exc:  # pragma: no cover - optional dependency
        print(f"OpenSim not available ({exc}); install with 'pip install opensim' (4.6 on PyPI)")
        return []
    osim.Logger.setLevelString("Warn")  # not an [info] report per 1 ms chunk on stdout

    def build():
        model = osim.Model()
        model.setGravity(osim.Vec3(0, 0, 0))
        controller = osim.PrescribedController()
        for i in range(8):
            body = osim.Body(f"b{i}", 1.0, osim.Vec3(0), osim.Inertia(1, 1, 1))
            model.addBody(body)
            joint = osim.SliderJoint(
                f"j{i}", model.getGround(), osim.Vec3(0), osim.Vec3(0), body, osim.Vec3(0), osim.Vec3(0)
            )
            coord = joint.updCoordinate()
            coord.setName(f"q{i}")
            coord.setPrescribedFunction(osim.Sine(0.01, 3 * math.pi, 0.0, 0.30))
            coord.setDefaultIsPrescribed(True)
            coord.setDefaultValue(0.30)
            model.addJoint(joint)
            muscle = osim.Millard2012EquilibriumMuscle(f"m{i}", 300.0, 0.10, 0.20, 0.0)
            muscle.addNewPathPoint(f"o{i}", model.getGround(), osim.Vec3(0, 0, 0))
            muscle.addNewPathPoint(f"i{i}", body, osim.Vec3(0, 0, 0))
            model.addForce(muscle)
            controller.addActuator(muscle)
            controller.prescribeControlForActuator(f"m{i}", osim.Sine(0.4, 2 * math.pi, 0.0, 0.5))
        model.addController(controller)
        state = model.initSystem()
        model.equilibrateMuscles(state)
        return model, state

    results = []
    model, state = build()
    manager = osim.Manager(model)
    state.setTime(0.0)
    manager.initialize(state)
    start = time.perf_counter()
    manager.integrate(duration_s)
    wall = time.perf_counter() - start
    results.append(
        {
            "case": "OpenSim 8 Millard, free-running",
            "wall_s": wall,
            "x_real_time": duration_s / wall,
            "mu_s_per_s": float("nan"),
        }
    )
    model, state = build()
    manager = osim.Manager(model)
    state.setTime(0.0)
    manager.initialize(state)
    n_steps = round(duration_s / 1e-3)
    start = time.perf_counter()
    for k in range(1, n_steps + 1):
        manager.integrate(k * 1e-3)
    wall = time.perf_counter() - start
    results.append(
        {
            "case": "OpenSim 8 Millard, 1 ms chunks",
            "wall_s": wall,
            "x_real_time": duration_s / wall,
            "mu_s_per_s": float("nan"),
        }
    )
    return results


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    parser.add_argument(
        "--schemes", default="auto,sdirk2", help="comma-separated kernel schemes (auto = the default)"
    )
    args = parser.parse_args(argv)
    schemes = [s for s in args.schemes.split(",") if s]
    vm_rows = []
    for scheme in schemes:
        vm_rows += [vm_case(n_m, n_u, args.duration, scheme) for n_m, n_u in ((1, 1), (8, 10), (100, 10))]
    arm_rows = [arm_case(args.duration, scheme) for scheme in schemes]
    osim_rows = opensim_cases(args.duration)
    rows = vm_rows + arm_rows + osim_rows
    print(f"{'case':40s} {'wall s':>9s} {'x real time':>12s} {'MU-s / wall s':>14s}")
    for r in rows:
        print(f"{r['case']:40s} {r['wall_s']:9.3f} {r['x_real_time']:12.1f} {r['mu_s_per_s']:14.0f}")
    for vm8 in vm_rows[1::3]:
        print(
            f"target 8x10: >= 2e4 MU-s/s per core (250x real time): {vm8['case']} measured "
            f"{vm8['mu_s_per_s']:.0f} ({vm8['x_real_time']:.0f}x real time)"
        )
        for r in osim_rows:
            ratio = vm8["x_real_time"] / r["x_real_time"]
            print(f"ratio {vm8['case']} / {r['case']}: {ratio:.2f} (>1 = VM faster)")


if __name__ == "__main__":
    main()
