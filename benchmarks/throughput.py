"""Throughput of the VM Studio core versus OpenSim 4.6 Millard2012EquilibriumMuscle, with accuracy beside it.

Scenario (10 s by default): activation 0.5 + 0.4 sin(2 pi t), path 0.30 + 0.01 sin(3 pi t) m, for
1x1, 8x10 and 100x10 (muscles x motor units) at a 1 ms step, reported as motor-unit x simulated
seconds per wall second (per core: the kernel is single-threaded), and x real time; the whole
human_arm.yaml batch on its own paths. In the same run, 8 OpenSim Millard muscles on the same scenario
(prescribed slider coordinates give the path length, a PrescribedController the excitation), integrated
free-running and in 1 ms chunks (needs the optional ``opensim`` package).

No speed without its accuracy: next to each scheme's speed the benchmark prints that scheme's worst
errors (force F0, length L0, velocity L0/s, against the stored Radau references) over the hard cases
in ``--cases`` (default ``tests/core/data``: the accuracy campaign's worst cases and the slack-tendon
cases, see ``benchmarks/accuracy_campaign.py``). The floor checked at the end: the default scheme
("auto") at >= 8,000 MU-s per wall s for 8x10 and >= 9x free-running OpenSim.

    python benchmarks/throughput.py [--duration 10] [--schemes auto,ros2,ros2_resolved,sdirk2]
        [--cases tests/core/data] [--repeats 3]

Each case runs ``--repeats`` times (the numba cache loaded first) and the fastest run is reported, for
the VM core and OpenSim alike: the minimum is the estimator least disturbed by the machine's other load.

Measured figures are in the README ("Speed").
"""

from __future__ import annotations

import argparse
import ast
import math
import time
from pathlib import Path

import numpy as np

from vm_studio.core import BlockParameters, MuscleBatch, MuscleBlock
from vm_studio.reference.fixtures import mixed_muscle

REPO = Path(__file__).resolve().parents[1]
FLOOR_MU_S_PER_S = 8000.0
FLOOR_VS_OPENSIM = 9.0


def activation(t):
    return 0.5 + 0.4 * np.sin(2 * np.pi * t)


def path_m(t):
    return 0.30 + 0.01 * np.sin(3 * np.pi * t)


def _best_wall(run, repeats: int) -> float:
    """The shortest of ``repeats`` wall times of ``run()`` (s): the estimator least disturbed by the
    machine's other load (as ``timeit`` reports it)."""
    best = math.inf
    for _ in range(max(1, repeats)):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def vm_case(n_muscles: int, n_units: int, duration_s: float, scheme: str = "auto", repeats: int = 1) -> dict:
    if n_units == 1:
        composition = (("S", 1.0, 1),)
    else:
        composition = (("S", 0.6, n_units // 2), ("F", 0.4, n_units - n_units // 2))
    params = [mixed_muscle(mass_g=80.0 + i, composition=composition, name=f"m{i}") for i in range(n_muscles)]
    t = np.round(np.arange(0.0, duration_s + 5e-4, 1e-3), 12)
    batch = MuscleBatch(params, dt=1e-3, scheme=scheme)
    batch.simulate(t[:5], activation(t[:5]), path_m(t[:5]))  # compile / load the numba cache
    act, path = activation(t), path_m(t)
    wall = _best_wall(lambda: batch.simulate(t, act, path), repeats)
    mu_s = n_muscles * n_units * duration_s / wall
    return {
        "case": f"VM core {n_muscles}x{n_units} (1 ms, {scheme})",
        "scheme": scheme,
        "wall_s": wall,
        "x_real_time": duration_s / wall,
        "mu_s_per_s": mu_s,
    }


def arm_case(duration_s: float, scheme: str = "auto", repeats: int = 1) -> dict:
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
    act = activation(t)
    wall = _best_wall(lambda: batch.simulate(t, act, paths), repeats)
    n_units = sum(p.n_units for p in params)
    return {
        "case": f"VM human_arm {len(params)} muscles/{n_units} units ({scheme})",
        "scheme": scheme,
        "wall_s": wall,
        "x_real_time": duration_s / wall,
        "mu_s_per_s": n_units * duration_s / wall,
    }


def opensim_cases(duration_s: float, repeats: int = 1) -> list[dict]:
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

    def timed(integrate) -> float:
        """The shortest wall time of ``integrate(manager)`` over ``repeats`` runs, each from a freshly
        built and equilibrated model (not timed)."""
        best = math.inf
        for _ in range(max(1, repeats)):
            model, state = build()
            manager = osim.Manager(model)
            state.setTime(0.0)
            manager.initialize(state)
            start = time.perf_counter()
            integrate(manager)
            best = min(best, time.perf_counter() - start)
        return best

    def chunks(manager) -> None:
        for k in range(1, round(duration_s / 1e-3) + 1):
            manager.integrate(k * 1e-3)

    results = []
    for case, integrate in (
        ("OpenSim 8 Millard, free-running", lambda manager: manager.integrate(duration_s)),
        ("OpenSim 8 Millard, 1 ms chunks", chunks),
    ):
        wall = timed(integrate)
        results.append(
            {"case": case, "wall_s": wall, "x_real_time": duration_s / wall, "mu_s_per_s": float("nan")}
        )
    return results


def hard_case_errors(cases_dir: Path, scheme: str) -> dict:
    """Worst errors of ``scheme`` over the stored hard cases (``*.npz`` written by the accuracy campaign):
    max |dF| (F0), |dL| (L0), |dV| (L0/s) and the case of the worst force error."""
    worst = {"force_f0": 0.0, "length_l0": 0.0, "velocity_l0_per_s": 0.0, "case": "-", "n_cases": 0}
    for path in sorted(cases_dir.glob("*.npz")):
        with np.load(path, allow_pickle=False) as z:
            params = BlockParameters.from_literal(ast.literal_eval(str(z["params_literal"])))
            stim = z["stimulus_pps"] if bool(z["has_stimulus"]) else None
            got = MuscleBlock(params, dt=float(z["dt"]), scheme=scheme).simulate(
                z["t"], z["activation"], z["path_m"], stim
            )
            d_f = float(np.max(np.abs(got.force_f0 - z["ref_force_f0"])))
            d_l = float(np.max(np.abs(got.fascicle_length_l0 - z["ref_fascicle_length_l0"])))
            d_v = float(np.max(np.abs(got.fascicle_velocity_l0_per_s - z["ref_fascicle_velocity_l0_per_s"])))
        if not np.isfinite(d_f) or d_f > worst["force_f0"]:
            worst["force_f0"], worst["case"] = d_f, path.stem
        worst["length_l0"] = max(worst["length_l0"], d_l)
        worst["velocity_l0_per_s"] = max(worst["velocity_l0_per_s"], d_v)
        worst["n_cases"] += 1
    return worst


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    parser.add_argument(
        "--schemes",
        default="auto,ros2,ros2_resolved,sdirk2",
        help="comma-separated kernel schemes (auto = the default)",
    )
    parser.add_argument(
        "--cases", type=Path, default=REPO / "tests" / "core" / "data", help="folder of hard cases (*.npz)"
    )
    parser.add_argument(
        "--repeats",
        type=int,
        default=3,
        help="runs per case, the fastest reported (default 3; VM and OpenSim alike)",
    )
    args = parser.parse_args(argv)
    schemes = [s for s in args.schemes.split(",") if s]
    accuracy = {scheme: hard_case_errors(args.cases, scheme) for scheme in schemes}
    vm_rows = []
    for scheme in schemes:
        vm_rows += [
            vm_case(n_m, n_u, args.duration, scheme, args.repeats)
            for n_m, n_u in ((1, 1), (8, 10), (100, 10))
        ]
    arm_rows = [arm_case(args.duration, scheme, args.repeats) for scheme in schemes]
    osim_rows = opensim_cases(args.duration, args.repeats)
    rows = vm_rows + arm_rows + osim_rows
    print(f"{'case':40s} {'wall s':>9s} {'x real time':>12s} {'MU-s / wall s':>14s}   worst on hard cases")
    for r in rows:
        acc = accuracy.get(r.get("scheme", ""))
        note = ""
        if acc is not None:
            note = (
                f"   {100 * acc['force_f0']:.3f} % F0, {100 * acc['length_l0']:.3f} % L0, "
                f"{acc['velocity_l0_per_s']:.4f} L0/s ({acc['n_cases']} cases)"
            )
        print(f"{r['case']:40s} {r['wall_s']:9.3f} {r['x_real_time']:12.1f} {r['mu_s_per_s']:14.0f}{note}")
    print()
    for scheme, acc in accuracy.items():
        print(
            f"{scheme:14s} worst on {acc['n_cases']} hard cases: {100 * acc['force_f0']:.4f} % F0 "
            f"({acc['case']}), {100 * acc['length_l0']:.4f} % L0, {acc['velocity_l0_per_s']:.4f} L0/s"
        )
    for vm8 in vm_rows[1::3]:
        ok = vm8["mu_s_per_s"] >= FLOOR_MU_S_PER_S
        print(
            f"floor 8x10 >= {FLOOR_MU_S_PER_S:.0f} MU-s/s: {vm8['case']} {vm8['mu_s_per_s']:.0f} "
            f"({vm8['x_real_time']:.0f}x real time) {'met' if ok else 'NOT met'}"
        )
        for r in osim_rows:
            ratio = vm8["x_real_time"] / r["x_real_time"]
            mark = ""
            if "free-running" in r["case"]:
                mark = " (floor 9x: met)" if ratio >= FLOOR_VS_OPENSIM else " (floor 9x: NOT met)"
            print(f"ratio {vm8['case']} / {r['case']}: {ratio:.2f} (>1 = VM faster){mark}")


if __name__ == "__main__":
    main()
