"""Held inputs (``interpolation="hold"``, ``step(..., hold=True)``; the FMI 2.0 co-simulation convention).

- Semantics, checked against the linear reading: a held run equals a linear run whose inputs jump to
  each sample within 1e-10 s of its time and stay there until the next one (the same piecewise-constant
  signal), to the step-size error of such a near-zero step.
- The stepping API and the whole-trace API give the same bits (one step per sample, and sub-steps of
  a held sample); a run cut into resumed pieces gives the bits of one call; a batch gives the bits of
  its muscles run alone.
- Constant inputs: held = linear, bit for bit (a jump to the last inputs changes nothing).
- numba and plain Python give the same bits.
"""

from __future__ import annotations

import numpy as np
import pytest

from vm_studio.core import MuscleBatch, MuscleBlock
from vm_studio.reference.fixtures import mixed_muscle

SCHEMES = ("auto", "ros2", "ros2_resolved", "sdirk2")


def _inputs(rng, n, rest_m, span_m=0.006):
    """Piecewise-constant samples: activation bursts in [0, 1] (zeros among them) and path steps."""
    act = rng.uniform(0.0, 1.0, n)
    act[rng.uniform(size=n) < 0.3] = 0.0
    path = rest_m + rng.uniform(-span_m, span_m, n)
    return act, path


@pytest.fixture(scope="module")
def params():
    return mixed_muscle()


@pytest.mark.parametrize("scheme", SCHEMES)
def test_hold_is_the_linear_reading_of_inputs_that_jump_at_the_samples(params, scheme):
    rng = np.random.default_rng(7)
    rest = params.l0t_m + params.l0_m
    t = np.arange(31) * 0.01  # 10 ms samples, 1 ms steps inside
    act, path = _inputs(rng, t.shape[0], rest)
    held = MuscleBlock(params, scheme=scheme).simulate(t, act, path, interpolation="hold")
    # the same signal for the linear reading: sample k reached 1e-10 s after t_k, kept until t_k+1
    eps = 1e-10
    t_lin = np.sort(np.concatenate((t, t[:-1] + eps)))
    a_lin = np.empty_like(t_lin)
    p_lin = np.empty_like(t_lin)
    a_lin[0::2], p_lin[0::2] = np.concatenate(([act[0]], act[:-1])), np.concatenate(([path[0]], path[:-1]))
    a_lin[1::2], p_lin[1::2] = act[:-1], path[:-1]
    linear = MuscleBlock(params, scheme=scheme).simulate(t_lin, a_lin, p_lin)
    at_samples = np.flatnonzero(np.isin(t_lin, t))
    assert at_samples.shape == t.shape
    force = linear.force_f0[at_samples]
    assert np.max(held.force_f0) > 0.1 and np.min(held.force_f0) < 1e-3  # bursts and near-slack
    assert np.max(np.abs(held.force_f0 - force)) < 1e-5  # F0 (measured 1e-9 sdirk2 to 1.3e-6 ros2)
    assert np.max(np.abs(held.fascicle_length_l0 - linear.fascicle_length_l0[at_samples])) < 1e-5  # L0
    # and the two readings of the same samples differ: the test can tell them apart
    plain = MuscleBlock(params, scheme=scheme).simulate(t, act, path)
    assert np.max(np.abs(plain.force_f0 - held.force_f0)) > 1e-2


@pytest.mark.parametrize("scheme", SCHEMES)
def test_step_hold_gives_the_bits_of_simulate_hold(params, scheme):
    rng = np.random.default_rng(11)
    rest = params.l0t_m + params.l0_m
    t = np.arange(201) * 1e-3
    act, path = _inputs(rng, t.shape[0], rest)
    act = np.repeat(act[::10], 10)[: t.shape[0]]  # steps of 10 ms
    path = np.repeat(path[::10], 10)[: t.shape[0]]
    whole = MuscleBlock(params, scheme=scheme).simulate(t, act, path, interpolation="hold")
    block = MuscleBlock(params, scheme=scheme)
    block.reset(path[0], act[0])
    stepped = [block.force_n] + [
        block.step(t[k] - t[k - 1], act[k - 1], path[k - 1], hold=True) for k in range(1, 201)
    ]
    assert np.array_equal(np.asarray(stepped), whole.force_n)
    # coarse samples: each 5 ms sample held over five 1 ms sub-steps
    tc = t[::5]
    coarse = MuscleBlock(params, scheme=scheme).simulate(tc, act[::5], path[::5], interpolation="hold")
    block.reset(path[0], act[0])
    forces = [block.force_n]
    for k in range(1, tc.shape[0]):
        h = (tc[k] - tc[k - 1]) / 5
        for j in range(5):
            block.step(h, act[::5][k - 1], path[::5][k - 1], hold=j == 0)
        forces.append(block.force_n)
    np.testing.assert_allclose(forces, coarse.force_n, rtol=1e-12, atol=1e-12 * params.f0_n)


def test_resumed_pieces_and_batches_give_the_bits_of_one_run(params):
    rng = np.random.default_rng(3)
    rest = params.l0t_m + params.l0_m
    t = np.arange(0, 401) * 2.5e-3  # 2.5 ms samples: 3 sub-steps of 0.833 ms each
    act, path = _inputs(rng, t.shape[0], rest)
    one = MuscleBlock(params).simulate(t, act, path, interpolation="hold")
    block = MuscleBlock(params)
    first = block.simulate(t[:150], act[:150], path[:150], interpolation="hold")
    rest_run = block.simulate(t[149:], act[149:], path[149:], interpolation="hold", resume=True)
    assert np.array_equal(np.concatenate((first.force_n, rest_run.force_n[1:])), one.force_n)
    other = mixed_muscle(composition=(("S", 0.5, 3), ("F", 0.5, 2)), mode="fes", name="fes")
    act2, path2 = _inputs(rng, t.shape[0], other.l0t_m + other.l0_m)
    stim2 = rng.uniform(0.0, 80.0, t.shape[0])
    batch = MuscleBatch([params, other]).simulate(
        t, np.column_stack((act, act2)), np.column_stack((path, path2)),
        np.column_stack((np.zeros_like(t), stim2)), interpolation="hold",
    )  # fmt: skip
    alone = MuscleBlock(other).simulate(t, act2, path2, stim2, interpolation="hold")
    assert np.array_equal(batch.force_n[:, 0], one.force_n)
    assert np.array_equal(batch.force_n[:, 1], alone.force_n)


@pytest.mark.parametrize("scheme", ["auto", "ros2", "ros2_resolved"])
def test_constant_inputs_held_are_the_linear_run_bit_for_bit(params, scheme):
    t = np.arange(301) * 1e-3
    rest = params.l0t_m + params.l0_m
    linear = MuscleBlock(params, scheme=scheme).simulate(t, 0.7, rest - 0.004)
    held = MuscleBlock(params, scheme=scheme).simulate(t, 0.7, rest - 0.004, interpolation="hold")
    assert np.array_equal(linear.force_n, held.force_n)
    assert np.array_equal(linear.fascicle_velocity_l0_per_s, held.fascicle_velocity_l0_per_s)


def test_unknown_interpolation_is_refused(params):
    with pytest.raises(ValueError, match="interpolation must be one of linear, hold, got 'cubic'"):
        MuscleBlock(params).simulate([0.0, 1e-3], 0.5, 0.3, interpolation="cubic")


_BITS = """
import sys
import numpy as np
from vm_studio.core import MuscleBlock, _jit
from vm_studio.reference.fixtures import mixed_muscle
p = mixed_muscle()
rng = np.random.default_rng(5)
t = np.arange(0, 151) * 2e-3  # 150 held steps with random jumps: refined steps throughout
act = rng.uniform(0, 1, t.shape[0])
path = p.l0t_m + p.l0_m + rng.uniform(-0.006, 0.006, t.shape[0])
out = {}
for scheme in ("auto", "sdirk2"):
    r = MuscleBlock(p, scheme=scheme).simulate(t, act, path, interpolation="hold")
    out[scheme] = np.column_stack((r.force_f0, r.fascicle_length_l0, r.fascicle_velocity_l0_per_s))
np.savez(sys.argv[1], numba=_jit.HAVE_NUMBA, **out)
"""


def test_hold_numba_equals_plain_python_bit_for_bit(tmp_path, run_python):
    results = {}
    for label in ("numba", "python"):
        out = tmp_path / f"{label}.npz"
        run_python(_BITS, out, numba=label == "numba", timeout=550)
        results[label] = np.load(out)
    assert not bool(results["python"]["numba"])
    for key in ("auto", "sdirk2"):
        a, b = results["numba"][key], results["python"][key]
        assert np.array_equal(a.view(np.int64), b.view(np.int64)), key
