"""Scheme "auto" (error-controlled, kernel._advance_ros2_family): where it refines, and what stays exact.

- On the slack-tendon case it refines a few steps (into 2..64 sub-steps) and leaves most alone; on the
  gentle throughput scenario fewer than 10 % of the steps.
- A refined muscle's trace in a batch is bit for bit its trace alone (the error control is per muscle).
- numba = plain Python, bit for bit, with refined steps.
- A step that is never refined gives exactly the base scheme's result.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

from vm_studio.core import BlockParameters, MuscleBatch, MuscleBlock, kernel
from vm_studio.model.compile import compile_muscle
from vm_studio.model.storage import load_muscle_db
from vm_studio.reference.fixtures import mixed_muscle

DATA = Path(__file__).resolve().parent / "data"
DATABASES = Path(__file__).resolve().parents[2] / "databases"


def _slack_case():
    with np.load(DATA / "slack_reengage_natural.npz", allow_pickle=False) as z:
        params = BlockParameters.from_literal(ast.literal_eval(str(z["params_literal"])))
        return params, z["t"].copy(), z["activation"].copy(), z["path_m"].copy()


def _substeps(params_list, t, act, path):
    batch = MuscleBatch(params_list, dt=1e-3)
    batch.reset(path[0], act[0])
    n_sub = np.zeros((t.size, len(params_list)))
    for k in range(1, t.size):
        batch.step(t[k] - t[k - 1], act[k], path[k])
        n_sub[k] = batch.mstate[:, kernel.S_NSUB]
    return n_sub[1:]


def test_slack_case_refines_a_few_steps_and_the_gentle_benchmark_few():
    params, t, act, path = _slack_case()
    n_sub = _substeps([params], t, act[:, None], path[:, None])[:, 0]
    refined = n_sub > 1
    assert 0 < refined.sum() < 0.15 * refined.size, refined.sum()  # 282 of 3000 steps
    assert set(np.unique(n_sub)) <= {1, 2, 4, 8, 16, 32, 64}

    gentle = [mixed_muscle(mass_g=80.0 + i, composition=(("S", 0.6, 5), ("F", 0.4, 5))) for i in range(3)]
    tg = np.round(np.arange(0.0, 2.0 + 5e-4, 1e-3), 12)
    u = np.repeat((0.5 + 0.4 * np.sin(2 * np.pi * tg))[:, None], 3, axis=1)
    p = np.repeat((0.30 + 0.01 * np.sin(3 * np.pi * tg))[:, None], 3, axis=1)
    gentle_sub = _substeps(gentle, tg, u, p)
    assert (gentle_sub > 1).mean() < 0.1, (gentle_sub > 1).mean()
    # until its first refined step, a muscle's trace is the base scheme's, bit for bit
    u[:, :] = 0.3
    p[:, :] = 0.30
    steady_sub = _substeps(gentle, tg, u, p)
    first = int(np.argmax(steady_sub.max(axis=1) > 1)) if steady_sub.max() > 1 else steady_sub.shape[0]
    # (the onset from rest shortens the fascicle at 0.5 L0/s against < 5e-3 F0 for ~50 ms: the unloading
    # band of the slack tolerances, refined from step 52 on)
    assert first > 40
    auto = MuscleBatch(gentle).simulate(tg, u, p)
    base = MuscleBatch(gentle, scheme="ros2").simulate(tg, u, p)
    np.testing.assert_array_equal(auto.force_n[: first + 1], base.force_n[: first + 1])


def test_refined_muscle_in_a_batch_equals_it_alone_bit_for_bit():
    params, t, act, path = _slack_case()
    pec = compile_muscle(load_muscle_db(DATABASES / "human_arm.yaml"), "pectoralis_major_clavicular")
    biceps = compile_muscle(load_muscle_db(DATABASES / "human_arm.yaml"), "biceps_long")
    t = t[:1200]
    paths = [
        path[:1200],
        pec.l0t_m + pec.l0_m * (1.0 + 0.1 * np.sin(2 * np.pi * 2 * t)),
        biceps.l0t_m + biceps.l0_m * (1.0 + 0.05 * np.sin(2 * np.pi * t)),
    ]
    acts = [act[:1200], np.clip(np.sin(2 * np.pi * 6 * t), 0, 1), 0.5 + 0.4 * np.sin(2 * np.pi * t)]
    batch = MuscleBatch([params, pec, biceps])
    mixed = batch.simulate(t, np.column_stack(acts), np.column_stack(paths))
    for m, bp in enumerate((params, pec, biceps)):
        alone = MuscleBlock(bp).simulate(t, acts[m], paths[m])
        np.testing.assert_array_equal(mixed.force_n[:, m], alone.force_n)
        np.testing.assert_array_equal(
            mixed.fascicle_velocity_l0_per_s[:, m], alone.fascicle_velocity_l0_per_s
        )


_BITS = r"""
import ast, sys, numpy as np
from vm_studio.core import BlockParameters, MuscleBatch, kernel, _jit
with np.load(sys.argv[1], allow_pickle=False) as z:
    p = BlockParameters.from_literal(ast.literal_eval(str(z["params_literal"])))
    t, a, x = z["t"][:900], z["activation"][:900], z["path_m"][:900]
b = MuscleBatch([p, p.copy()])
r = b.simulate(t, np.column_stack([a, a[::-1]]), np.column_stack([x, x]), internals=True)
steps = [b.step(1e-3 if k % 3 else 4e-4, a[k], x[k]) for k in range(1, 80)]
np.savez(sys.argv[2], numba=_jit.HAVE_NUMBA, force=r.force_n, l=r.fascicle_length_l0,
         v=r.fascicle_velocity_l0_per_s, units=np.stack([r.units[k] for k in sorted(r.units)]),
         steps=np.array(steps), nsub=b.mstate[:, kernel.S_NSUB])
"""


def test_auto_numba_equals_plain_python_bit_for_bit_with_refined_steps(tmp_path, run_python):
    results = {}
    for label in ("numba", "python"):
        out = tmp_path / f"{label}.npz"
        run_python(_BITS, DATA / "slack_reengage_natural.npz", out, numba=label == "numba", timeout=550)
        results[label] = np.load(out)
    assert bool(results["numba"]["numba"]) and not bool(results["python"]["numba"])
    for key in ("force", "l", "v", "units", "steps", "nsub"):
        a, b = results["numba"][key], results["python"][key]
        assert np.array_equal(a.view(np.int64), b.view(np.int64)), key
