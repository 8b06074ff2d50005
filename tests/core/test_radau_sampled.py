"""The compiled Radau IIA reference (vm_studio.reference.radau_sampled) against the scipy one.

The stored campaign cases (tests/core/data) carry references computed by
:func:`vm_studio.reference.radau.reference_simulate` (scipy's Radau, rtol 1e-9 or tighter, events at
every switch); the compiled integrator must reproduce them on cases where every part of the switch logic
matters: slack flights and impacts, units switching together, the fascicle's stop, FES trains, bursts.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import FASCICLE_LENGTH_MIN_L0, MuscleBlock
from vm_studio.core.elements import RECRUITMENT_FLOOR
from vm_studio.reference.radau import reference_simulate
from vm_studio.reference.radau_sampled import (
    ReferenceBudgetError,
    radau_iia_coefficients,
    reference_simulate_sampled,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import campaign_cases as cc

DATA = Path(__file__).resolve().parent / "data"

#: (stored case, what it exercises)
CASES = {
    "m0000-slack_builtin-1ms": "slack flight and re-engagement under activation",
    "m0001-slack_reengage-1ms": "slack flights, natural_no_leff, 6 units",
    "m0027-isometric_step-1ms": "FES, 26 units, reference at rtol 1e-10",
    "m0027-passive_stretch-1ms": "impact after a slack flight on a stiff light muscle",
    "m0038-isometric_step-1ms": "the fascicle's stop",
    "m0044-fes_trains-1ms": "seven units turning from rise to fall together",
    "m0013-fes_trains-2ms": "FES trains at 2 ms, 22 units",
    "m0004-steps_and_bursts-1ms": "activation bursts, 11 units",
}


def test_coefficients_are_radau_iia():
    co = radau_iia_coefficients()
    s6 = math.sqrt(6.0)
    np.testing.assert_allclose(co["c"], [(4 - s6) / 10, (4 + s6) / 10, 1.0], rtol=1e-15)
    np.testing.assert_allclose(co["a"].sum(axis=1), co["c"], rtol=1e-14)  # row sums = nodes
    # order 5: b = A's last row integrates t^k exactly for k <= 4 with the nodes c (collocation, 3 stages)
    for k in range(5):
        assert co["a"][2] @ co["c"] ** k == pytest.approx(1.0 / (k + 1), rel=1e-13)
    # the published error-estimate weights (Hairer & Wanner II, IV.8)
    np.testing.assert_allclose(co["e"], np.array([-13 - 7 * s6, -13 + 7 * s6, -1.0]) / 3.0, rtol=1e-12)
    assert co["lam"][0] == pytest.approx(3.0 + 3.0 ** (2 / 3) - 3.0 ** (1 / 3), rel=1e-13)
    # dense output: the polynomial passes through the stages
    for i, c in enumerate(co["c"]):
        np.testing.assert_allclose(co["p"] @ np.array([c, c * c, c**3]), np.eye(3)[i], atol=1e-13)


@pytest.mark.parametrize("name", sorted(CASES))
def test_matches_the_scipy_reference(name):
    case = cc.load_exported_case(DATA / f"{name}.npz")
    ref = reference_simulate_sampled(
        case.params, case.t, case.activation, case.path_m, case.stimulus_pps, rtol=1e-9, atol=1e-11
    )
    assert np.max(np.abs(ref.force_f0 - case.reference["force_f0"])) < 1e-7
    assert np.max(np.abs(ref.fascicle_length_l0 - case.reference["fascicle_length_l0"])) < 1e-8
    assert (
        np.max(np.abs(ref.fascicle_velocity_l0_per_s - case.reference["fascicle_velocity_l0_per_s"])) < 1e-6
    )
    if name.startswith("m0038"):
        assert np.min(ref.fascicle_length_l0) >= FASCICLE_LENGTH_MIN_L0 - 1e-12


def test_statistics_count_the_work():
    case = cc.load_exported_case(DATA / "m0038-isometric_step-1ms.npz")
    stats = {}
    ref = reference_simulate_sampled(
        case.params, case.t, case.activation, case.path_m, rtol=1e-9, atol=1e-11, statistics=stats
    )
    assert stats["segments"] == ref.n_segments >= case.t.shape[0] - 1  # a segment per sample at least
    assert stats["rhs"] == ref.n_rhs
    assert stats["steps"] >= stats["segments"] and 0 <= stats["rejected"] < stats["steps"]
    assert 1 <= stats["jacobians"] <= stats["factorisations"] <= stats["steps"] + stats["rejected"]


def test_converges_with_its_tolerance():
    case = cc.load_exported_case(DATA / "m0000-slack_builtin-1ms.npz")
    args = (case.params, case.t, case.activation, case.path_m, case.stimulus_pps)
    loose = reference_simulate_sampled(*args, rtol=1e-6, atol=1e-8)
    tight = reference_simulate_sampled(*args, rtol=1e-11, atol=1e-13)
    d_loose = np.max(np.abs(loose.force_f0 - case.reference["force_f0"]))
    d_tight = np.max(np.abs(tight.force_f0 - case.reference["force_f0"]))
    assert d_tight < 1e-8
    assert d_tight < d_loose


def test_initial_length_override():
    case = cc.load_exported_case(DATA / "m0044-fes_trains-1ms.npz")
    keep = slice(0, 50)
    base = reference_simulate_sampled(
        case.params, case.t[keep], case.activation[keep], case.path_m[keep], case.stimulus_pps[keep]
    )
    moved = reference_simulate_sampled(
        case.params,
        case.t[keep],
        case.activation[keep],
        case.path_m[keep],
        case.stimulus_pps[keep],
        initial_length_l0_value=base.fascicle_length_l0[0] + 1e-6,
    )
    assert moved.fascicle_length_l0[0] == base.fascicle_length_l0[0] + 1e-6
    assert 0.0 < np.max(np.abs(moved.force_f0 - base.force_f0)) < 1e-3


def test_bad_input_is_refused():
    case = cc.load_exported_case(DATA / "m0044-fes_trains-1ms.npz")
    t, a, p = case.t[:10], case.activation[:10], case.path_m[:10]
    with pytest.raises(ValueError, match="strictly increasing"):
        reference_simulate_sampled(case.params, t[::-1], a, p)
    with pytest.raises(ValueError, match="path_length_m"):
        reference_simulate_sampled(case.params, t, a, p[:-1])
    with pytest.raises(ValueError, match="activation"):
        reference_simulate_sampled(case.params, t, np.where(t > 0.004, np.nan, a), p)
    with pytest.raises(ValueError, match=r"activation must lie in \[0, 1\]"):
        reference_simulate_sampled(case.params, t, a + 1.5, p)
    with pytest.raises(ValueError, match="stimulus_pps must be >= 0"):
        reference_simulate_sampled(case.params, t, a, p, -case.stimulus_pps[:10] - 1.0)
    with pytest.raises(ValueError, match="'fes' needs stimulus_pps"):
        reference_simulate_sampled(case.params, t, a, p)
    with pytest.raises(ValueError, match="initial_length_l0_value"):
        reference_simulate_sampled(case.params, t, a, p, case.stimulus_pps[:10], initial_length_l0_value=0.1)
    with pytest.raises(ReferenceBudgetError, match="budget"):
        reference_simulate_sampled(
            case.params, case.t, case.activation, case.path_m, case.stimulus_pps, budget_s=0.0
        )


def test_an_event_within_rounding_of_a_knot():
    """A recruitment event 5e-16 s before a sample time leaves a segment shorter than the time grid
    resolves; the integration goes on at the knot (before: a step-size underflow ended the run)."""
    case = cc.load_exported_case(DATA / "m0003-steps_and_bursts-1ms.npz")
    params = case.params
    on = float(np.min(np.maximum(params.units["unit_threshold"], RECRUITMENT_FLOOR)))
    dt, j, delta = 1e-3, 10, 5e-16
    t = np.round(np.arange(31) * dt, 12)
    path = np.full(t.shape, case.path_m[0])
    act = np.zeros(t.shape)
    act[j + 1 :] = (on + 1e-11) * dt / (dt - delta)  # u - on reaches +1e-11 (the event) delta before t_j+1
    ref = reference_simulate_sampled(params, t, act, path, rtol=1e-9, atol=1e-11)
    scipy_ref = reference_simulate(
        params, t, cc.interpolant(t, act), cc.interpolant(t, path), knots_s=t[1:-1], rtol=1e-9, atol=1e-11
    )
    assert np.max(np.abs(ref.force_f0 - scipy_ref.force_f0)) < 1e-9


def test_natural_continuous_passive_matches_the_scipy_reference():
    """m0012 is a natural_continuous muscle under zero activation, whose stored reference was computed by
    scipy with the mode set to natural (with U = U_eff = 0 every mode is the same passive muscle)."""
    case = cc.load_exported_case(DATA / "m0012-passive_stretch-1ms.npz")
    assert case.params.recruitment_mode == "natural_continuous"
    ref = reference_simulate_sampled(case.params, case.t, case.activation, case.path_m, rtol=1e-9, atol=1e-11)
    assert np.max(np.abs(ref.force_f0 - case.reference["force_f0"])) < 1e-8


@pytest.mark.parametrize("name", ["m0017-steps_and_bursts-1ms", "m0140-fast_length_changes-1ms"])
def test_the_kernel_converges_to_it_on_natural_continuous_muscles(name):
    """No scipy reference covers natural_continuous recruitment (U_eff filter, U_eff-weighted lumped
    types, spec 6): the kernel's "sdirk2" must approach the compiled reference as its step shrinks (at
    dt/64 1.3e-5 and 5.4e-4 F0 off on these two, at dt/512 8x closer on m0017, 4.5x on m0140)."""
    case = cc.load_exported_case(DATA / f"{name}.npz")
    assert case.params.recruitment_mode == "natural_continuous"
    ref = reference_simulate_sampled(
        case.params, case.t, case.activation, case.path_m, case.stimulus_pps, rtol=1e-9, atol=1e-11
    )

    def off(fraction):
        block = MuscleBlock(case.params, dt=case.dt * fraction, scheme="sdirk2")
        got = block.simulate(case.t, case.activation, case.path_m, case.stimulus_pps)
        return float(np.max(np.abs(got.force_f0 - ref.force_f0)))

    coarse, fine = off(1 / 64), off(1 / 512)
    assert fine < 0.3 * coarse, (coarse, fine)
    assert fine < 2e-4, fine


def test_the_fascicle_held_at_its_stop():
    """A path shortened by ~0.8 L0 under activation 0.6 with the tendon slack: the fascicle reaches the
    stop (FASCICLE_LENGTH_MIN_L0) and stays pressed against it (L and V frozen) for ~0.2 s until the
    path lengthens again; the compiled reference and the scipy one agree through the hold and release."""
    case = cc.load_exported_case(DATA / "m0038-isometric_step-1ms.npz")
    params = case.params
    g = params.globals
    t = np.round(np.arange(401) * 1e-3, 12)
    p0 = case.path_m[0]
    short = p0 - (0.5 * params.l0_m + params.l0t_m * (g["lrt"] - 900 * g["kt"]))
    path = p0 - short * np.clip(t / 0.15, 0, 1) + short * np.clip((t - 0.25) / 0.1, 0, 1)
    act = np.where(t > 0.01, 0.6, 0.0)
    ref = reference_simulate_sampled(params, t, act, path, rtol=1e-9, atol=1e-11)
    assert np.sum(ref.fascicle_length_l0 == FASCICLE_LENGTH_MIN_L0) > 100
    scipy_ref = reference_simulate(
        params, t, cc.interpolant(t, act), cc.interpolant(t, path), knots_s=t[1:-1], rtol=1e-9, atol=1e-11
    )
    assert np.max(np.abs(ref.force_f0 - scipy_ref.force_f0)) < 1e-9
    assert np.max(np.abs(ref.fascicle_length_l0 - scipy_ref.fascicle_length_l0)) < 1e-8
    assert np.max(np.abs(ref.fascicle_velocity_l0_per_s - scipy_ref.fascicle_velocity_l0_per_s)) < 1e-7
