"""The "ros2" mechanics' lane functions (kernel.mechanics._vsoftplus_logistic, _vfl_pair) and their lanes.

(a) Accuracy against the element functions (libm): softplus and logistic of FSE / FPE1 arguments from
deep slack to far beyond the knee, FL and dFL/dL over the fascicle's whole range for the shipped fibre
types' coefficients, each within a few ulp (relative, or absolute near zero where the value is tiny).
(b) The lanes' vectorised loops (``ros2._stage_lanes``, ``ros2._end_lanes``, numba-compiled as in the
kernel) give bit for bit the values of the scalar calls a redone attempt evaluates in place
(``_end_softplus_call``, ``_vfl_pair_call``): the guarantee ``_ros2_step`` states for its rounds.
"""

import math

import numpy as np
import pytest

from vm_studio.core import _jit, elements
from vm_studio.core import kernel as kern
from vm_studio.core.kernel import ros2

RNG_SEED = 20261218


def _softplus_args(rng, n):
    """FSE / FPE1 softplus arguments (LT - LrT)/kT: a slack tendon gives down to about -700, a stretched
    one up to a few hundred; plus small magnitudes and exact zeros."""
    return np.concatenate(
        [
            rng.uniform(-700.0, 300.0, n),
            rng.uniform(-40.0, 40.0, n),
            rng.normal(0.0, 1e-3, n),
            np.array([0.0, -0.0, 1e-300, -1e-300, 36.0, -36.0, 37.5, -37.5, 709.0, -745.0]),
        ]
    )


def _fl_cases(rng, n):
    """(L, omega, beta, rho): L over the fascicle's range (its hard stop to beyond Lmax), the shipped
    fibre types' FL coefficients and random ones around them; L = 1 exactly (x = 0) included."""
    lengths = np.concatenate([rng.uniform(0.05, 2.2, n), np.array([1.0, np.nextafter(1.0, 2.0), 0.05])])
    omega = rng.uniform(0.5, 1.6, lengths.shape[0])
    beta = rng.uniform(0.8, 3.0, lengths.shape[0])
    rho = rng.uniform(1.2, 3.0, lengths.shape[0])
    return lengths, omega, beta, rho


def test_softplus_and_logistic_lanes_are_within_a_few_ulp_of_libm():
    rng = np.random.default_rng(RNG_SEED)
    worst_sp = worst_lg = 0.0
    for x in _softplus_args(rng, 4000):
        sp, lg = kern._vsoftplus_logistic(float(x))
        ref_sp = elements.softplus(float(x))
        ref_lg = elements.logistic(float(x))
        worst_sp = max(worst_sp, abs(sp - ref_sp) / max(abs(ref_sp), 1e-300))
        worst_lg = max(worst_lg, abs(lg - ref_lg) / max(abs(ref_lg), 1e-300))
    assert worst_sp < 4 * 2.2e-16, worst_sp  # measured 2.3 ulp
    assert worst_lg < 4 * 2.2e-16, worst_lg  # measured 1.8 ulp


def test_fl_lane_is_within_a_few_ulp_of_the_element_function():
    rng = np.random.default_rng(RNG_SEED + 1)
    worst_f = worst_s = 0.0
    for l_l0, om, be, rh in zip(*_fl_cases(rng, 4000), strict=True):
        f_l, f_l_l = kern._vfl_pair(float(l_l0), float(om), float(be), float(rh))
        ref_f = elements.fl(float(l_l0), float(om), float(be), float(rh))
        ref_s = elements.fl_slope(float(l_l0), float(om), float(be), float(rh))
        # relative where the value is of use, absolute (1e-15 of FL's maximum 1) where it is tiny
        worst_f = max(worst_f, abs(f_l - ref_f) / max(abs(ref_f), 1e-3))
        worst_s = max(worst_s, abs(f_l_l - ref_s) / max(abs(ref_s), 1e-3))
    # exp(-|x|^rho) amplifies the relative error of |x|^rho by |x|^rho
    assert worst_f < 5e-14, worst_f  # measured 8.1e-15
    assert worst_s < 5e-14, worst_s  # measured 9.8e-15


def test_fl_lane_at_the_optimum_is_exact():
    assert kern._vfl_pair(1.0, 0.8, 2.0, 2.0) == (1.0, 0.0)


@pytest.mark.skipif(not _jit.HAVE_NUMBA, reason="the lanes' loops vectorise only when numba compiles them")
def test_vectorised_lanes_give_the_bits_of_the_in_place_calls():
    rng = np.random.default_rng(RNG_SEED + 2)
    n_m = 37  # a vector body and a scalar remainder
    x_se, x1, x_se2 = (_softplus_args(rng, 20)[:n_m] for _ in range(3))
    rng.shuffle(x_se)
    lengths, omega, beta, rho = (a[: 2 * n_m] for a in _fl_cases(rng, 2 * n_m))
    ustate = np.zeros((2 * n_m, kern.N_USTATE_ALL), order="F")
    ustate[:n_m, kern.X_ML_XSE] = x_se
    ustate[:n_m, kern.X_ML_X1] = x1
    ustate[:n_m, kern.X_ML_XSE2] = x_se2
    ustate[:, kern.X_TL_L] = lengths
    ustate[:, kern.X_TL_OMEGA] = omega
    ustate[:, kern.X_TL_BETA] = beta
    ustate[:, kern.X_TL_RHO] = rho

    @_jit.jit
    def run_lanes(us, n_muscles, n_types):
        ros2._stage_lanes(us, 0, n_muscles)
        ros2._end_lanes(us, 0, n_muscles, 0, n_types)

    run_lanes(ustate, n_m, 2 * n_m)
    for m in range(n_m):
        sp, lg, sp1, lg1 = kern._end_softplus_call(float(x_se[m]), float(x1[m]))
        sp2, _lg2 = kern._end_softplus_call(float(x_se2[m]), 0.0)[:2]
        got = ustate[m, [kern.X_ML_SP, kern.X_ML_LG, kern.X_ML_SP1, kern.X_ML_LG1, kern.X_ML_SP2]]
        assert got.tobytes() == np.array([sp, lg, sp1, lg1, sp2]).tobytes(), m
    for ti in range(2 * n_m):
        args = (float(lengths[ti]), float(omega[ti]), float(beta[ti]), float(rho[ti]))
        f_l, f_l_l = kern._vfl_pair_call(*args)
        got = ustate[ti, [kern.X_TL_FL, kern.X_TL_FLL]]
        assert got.tobytes() == np.array([f_l, f_l_l]).tobytes(), ti
    assert math.isfinite(float(np.sum(ustate[:, kern.X_TL_FLL])))
