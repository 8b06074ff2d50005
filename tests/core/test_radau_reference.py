"""The Radau reference (vm_studio.reference.radau) against the kernel's "sdirk2" at a 10 us step, on two
stored campaign cases where the reference's switch logic matters: motor units that switch branch together,
and a fascicle that reaches its hard stop (ranges.FASCICLE_LENGTH_MIN_L0)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from vm_studio.core import FASCICLE_LENGTH_MIN_L0, MuscleBlock
from vm_studio.reference.radau import reference_simulate

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import campaign_cases as cc

DATA = Path(__file__).resolve().parent / "data"
FINE_DT_S = 1e-5


def _both(name: str, until_s: float):
    """(reference, kernel at FINE_DT_S) over [0, until_s] of stored case ``name``, on its sample grid."""
    case = cc.load_exported_case(DATA / f"{name}.npz")
    keep = case.t <= until_s + 1e-12
    t = case.t[keep]
    act = cc.interpolant(case.t, case.activation)
    path = cc.interpolant(case.t, case.path_m)
    stim = cc.interpolant(case.t, case.stimulus_pps) if case.stimulus_pps is not None else None
    ref = reference_simulate(case.params, t, act, path, stim, knots_s=t[1:-1], rtol=1e-9, atol=1e-11)
    fine = np.round(np.arange(0.0, t[-1] + FINE_DT_S / 2, FINE_DT_S), 12)
    got = MuscleBlock(case.params, dt=FINE_DT_S, scheme="sdirk2").simulate(
        fine,
        np.array([act(x) for x in fine]),
        np.array([path(x) for x in fine]),
        None if stim is None else np.array([stim(x) for x in fine]),
    )
    on_grid = np.rint(t / FINE_DT_S).astype(int)
    return ref, got, on_grid


def test_units_that_switch_together_are_each_switched():
    """m0044: seven FES units of one type; the train stops at 1 s and all of them turn from rise to fall
    within 1e-9 s. A look-ahead that puts one on its new branch early must not hide the others' switches
    from the event (before: two units kept the rising Tf for 1 ms, 0.37 % F0 and 0.06 L0/s off)."""
    ref, got, i = _both("m0044-fes_trains-1ms", 1.05)
    assert np.max(np.abs(ref.force_f0 - got.force_f0[i])) < 2e-5
    assert np.max(np.abs(ref.fascicle_velocity_l0_per_s - got.fascicle_velocity_l0_per_s[i])) < 1e-3


def test_the_fascicle_stops_at_the_kernels_stop():
    """m0038: a natural_no_leff muscle with a long compliant tendon; an activation step shortens the
    fascicle into its hard stop, which the reference has as an inelastic stop like the kernel (before:
    no stop, 0.469 L0 and 2.4 L0/s off)."""
    ref, got, i = _both("m0038-isometric_step-1ms", 0.3)
    assert np.min(ref.fascicle_length_l0) >= FASCICLE_LENGTH_MIN_L0 - 1e-12
    assert np.min(ref.fascicle_length_l0) < FASCICLE_LENGTH_MIN_L0 + 1e-3  # the case does reach it
    assert np.max(np.abs(ref.fascicle_length_l0 - got.fascicle_length_l0[i])) < 1e-4
    assert np.max(np.abs(ref.force_f0 - got.force_f0[i])) < 1e-5
