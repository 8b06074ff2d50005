"""The phased "ros2" motor-unit update (vectorised common case, scalar slow path, vectorised Af; see
kernel._ros2_step) against a per-unit reference, and the whole kernel in numba against plain Python.

Batch: natural, FES, natural-continuous and no-L_eff muscles, pectoralis_major_clavicular (ros2_resolved)
and sdirk2 muscles between the ros2 ones; dt changes every step (1, 0.7, 2, 0.3 ms) so
the per-type decay factors are recomputed; activation and FES stimulus swing so that units are recruited,
de-recruited, flip between rise and fall and switch sag.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import MuscleBatch
from vm_studio.core import kernel as K  # noqa: N812
from vm_studio.model.compile import compile_muscle
from vm_studio.model.storage import load_muscle_db
from vm_studio.reference.fixtures import mixed_muscle

DATABASES = Path(__file__).resolve().parents[2] / "databases"
SCHEMES = np.array(
    [
        K.SCHEME_ROS2,
        K.SCHEME_SDIRK2,
        K.SCHEME_ROS2,
        K.SCHEME_SDIRK2,
        K.SCHEME_ROS2_RESOLVED,
        K.SCHEME_ROS2,
    ],
    dtype=np.int64,
)


def _muscles():
    pec = compile_muscle(load_muscle_db(DATABASES / "human_arm.yaml"), "pectoralis_major_clavicular")
    return pec, [
        mixed_muscle(),
        mixed_muscle(mode="fes", name="b"),
        mixed_muscle(mode="natural_continuous", name="c"),
        mixed_muscle(mode="natural_no_leff", name="d"),
        pec,
        mixed_muscle(mode="fes", name="e", composition=(("S", 0.3, 3), ("F", 0.7, 4))),
    ]


def _inputs(k, pec, n_m):
    t = k * 1e-3
    act = np.clip(0.5 + 0.5 * np.sin(2 * np.pi * 3 * t + np.arange(n_m)), 0.0, 1.0)
    stim = 20.0 + 15.0 * np.sin(2 * np.pi * 5 * t + np.arange(n_m))
    path = np.array(
        [0.30 + 0.01 * np.sin(2 * np.pi * 2 * t)] * 4
        + [pec.l0t_m + pec.l0_m * (1.0 + 0.05 * np.sin(2 * np.pi * 2 * t))]
        + [0.3 + 0.01 * np.sin(7 * t)]
    )
    return [1e-3, 7e-4, 2e-3, 3e-4][k % 4], act, path, stim


def test_phased_units_equal_a_per_unit_reference_bit_for_bit():
    pec, muscles = _muscles()
    batch = MuscleBatch(muscles, dt=1e-3)
    batch._scheme_codes = SCHEMES  # per-muscle codes, as the kernel API takes them
    p = batch.packed
    batch.reset(np.array([0.30] * 4 + [pec.l0t_m + pec.l0_m] + [0.3]), 0.0, 10.0)
    compared = slow = 0
    for k in range(1, 700):
        dt, act, path, stim = _inputs(k, pec, len(muscles))
        ms0, us0, ts0 = batch.mstate.copy(), batch.ustate.copy(), batch.tstate.copy()
        batch.step(dt, act, path, stim)
        for m in np.flatnonzero(SCHEMES >= K.SCHEME_ROS2):
            mode = int(p.mpar[m, K.M_MODE])
            use_leff = mode in (K.MODE_NATURAL, K.MODE_FES)
            u0, s0, l_n, v_n = ms0[m, K.S_UPREV], ms0[m, K.S_STIMPREV], ms0[m, K.S_L], ms0[m, K.S_V]
            for ku in range(p.ustart[m], p.ustart[m + 1]):
                ti = p.utype[ku]
                tp = p.tpar[ti]
                on_y, on_s = tp[K.T_YIELD_ON] != 0.0, tp[K.T_SAG_ON] != 0.0
                if abs(ts0[ti, K.Y_DT] - dt) > 1e-9 * dt:
                    eh = math.exp(-0.5 * dt / tp[K.T_TY]) if on_y else 1.0
                    esag = math.exp(-dt / tp[K.T_TS]) if on_s else 1.0
                else:
                    eh, esag = ts0[ti, K.Y_EHALF], ts0[ti, K.Y_ESAG]
                # the yield target at V_n is held from the previous step's end (Y_TARGET); Af uses Y decayed
                # towards it, and the unit's yield column then gets the type's state, decayed towards the
                # mean of the targets at V_n and V_new
                yt = K._yield_target(v_n, tp[K.T_CY], tp[K.T_VY]) if on_y else 1.0
                assert ts0[ti, K.Y_TARGET] == yt
                y_end = yt + (ts0[ti, K.Y_YIELD] - yt) * (eh * eh)
                yt_mean = 0.5 * (yt + K._yield_target(batch.mstate[m, K.S_V], tp[K.T_CY], tp[K.T_VY]))
                y_state = yt_mean + (ts0[ti, K.Y_YIELD] - yt_mean) * (eh * eh) if on_y else ts0[ti, K.Y_YIELD]
                af_n = us0[ku, K.X_AF]
                fint, feff, leff, sag, f_end = K._advance_unit_exp(
                    dt, 1.0 / dt, mode, u0, act[m], s0, stim[m], p.upar[ku, K.U_THRESHOLD],
                    p.upar[ku, K.U_FSLOPE], l_n, v_n, use_leff, us0[ku, K.X_FINT], us0[ku, K.X_FEFF],
                    us0[ku, K.X_LEFF], us0[ku, K.X_SAG], af_n, us0[ku, K.X_AFPREV], esag, tp[K.T_TF1],
                    tp[K.T_TF2], tp[K.T_TF3], tp[K.T_TF4], tp[K.T_FMIN], p.upar[ku, K.U_INV_FHALF],
                    tp[K.T_TL], tp[K.T_AS1], tp[K.T_AS2], tp[K.T_TS], tp[K.T_SAG_ON],
                )  # fmt: skip
                if not use_leff:
                    leff = l_n + v_n * dt
                af = K._af_value(feff, leff, y_end, sag, tp[K.T_AF], tp[K.T_NF0], tp[K.T_NF1])
                ref = np.array([fint, feff, leff, sag, af, f_end, y_state, af_n])
                got = np.ascontiguousarray(batch.ustate[ku, : K.N_USTATE])
                assert np.array_equal(ref.view(np.int64), got.view(np.int64)), (k, m, ku, ref - got)
                compared += 1
                slow += batch.ustate[ku, K.X_SLOW] != 0.0
    assert compared > 15000 and slow > 100  # both paths exercised


_BITS = r"""
import sys, numpy as np
from pathlib import Path
sys.path.insert(0, {tests!r})
from core.test_phases_reference import _muscles, _inputs, SCHEMES
from vm_studio.core import MuscleBatch, kernel, _jit
pec, muscles = _muscles()
out = {{}}
for cfg in ("auto", "mixed"):
    b = MuscleBatch(muscles, dt=1e-3)
    if cfg == "mixed":
        b._scheme_codes = SCHEMES
    steps = np.tile([1e-3, 7e-4, 2.5e-3, 3e-4, 1e-3, 1e-3], 40)  # 2.5 ms is split by simulate()
    t = np.concatenate([[0.0], np.cumsum(steps)])
    ins = [_inputs(k, pec, len(muscles)) for k in range(t.size)]
    act = np.array([i[1] for i in ins])
    path = np.array([i[2] for i in ins])
    stim = np.array([i[3] for i in ins])
    r = b.simulate(t, act, path, stimulus_pps=stim, internals=True)
    f2 = [b.step(1e-3 if k % 3 else 4e-4, act[k], path[k], stim[k]) for k in range(1, 60)]
    out[cfg + "_force"] = r.force_n
    out[cfg + "_lv"] = np.stack([r.fascicle_length_l0, r.fascicle_velocity_l0_per_s])
    out[cfg + "_units"] = np.stack([r.units[k] for k in sorted(r.units)])
    out[cfg + "_steps"] = np.array(f2)
    out[cfg + "_state"] = b.ustate[:, : kernel.N_USTATE]
np.savez({out!r}, numba=_jit.HAVE_NUMBA, **out)
"""


@pytest.mark.timeout(600)
def test_whole_kernel_numba_equals_plain_python_bit_for_bit(tmp_path, run_python):
    tests = str(Path(__file__).resolve().parents[1])
    results = {}
    for label in ("numba", "python"):
        out = tmp_path / f"{label}.npz"
        run_python(_BITS.format(tests=tests, out=str(out)), numba=label == "numba", timeout=550)
        results[label] = np.load(out)
    assert bool(results["numba"]["numba"]) and not bool(results["python"]["numba"])
    for key in results["numba"].files:
        if key != "numba":
            a, b = results["numba"][key], results["python"][key]
            assert np.array_equal(a.view(np.int64), b.view(np.int64)), key


def test_plain_python_mixed_batch_raises_no_floating_point_warning(run_python):
    code = (
        "import warnings, numpy as np; warnings.simplefilter('error'); np.seterr(all='raise');"
        "from vm_studio.core import MuscleBatch, kernel;"
        "from vm_studio.reference.fixtures import mixed_muscle;"
        "ms = [mixed_muscle(), mixed_muscle(mode='fes', name='b'),"
        " mixed_muscle(mode='natural_continuous', name='c')];"
        "b = MuscleBatch(ms, dt=1e-3);"
        "b._scheme_codes = np.array("
        " [kernel.SCHEME_SDIRK2, kernel.SCHEME_ROS2, kernel.SCHEME_AUTO_ROS2]);"
        "t = np.round(np.arange(0, 0.1, 1e-3), 12);"
        "print(b.simulate(t, np.clip(t * 10, 0, 1), 0.3, stimulus_pps=20.0).force_n[-1])"
    )
    run_python(code)


def test_kernel_refuses_unit_arrays_without_the_scratch_columns():
    batch = MuscleBatch([mixed_muscle()], dt=1e-3)
    batch.reset(0.3)
    p = batch.packed
    # Fortran-ordered like the batch's own ustate, so the refusal is checked on the compiled signature
    # the batch uses (a C-ordered array would compile the whole step again for that layout first)
    short = np.zeros((p.n_units, K.N_USTATE), order="F")
    with pytest.raises(ValueError, match="N_USTATE_ALL"):
        K.step_batch(
            1e-3, np.array([0.5]), np.array([0.3]), np.array([0.0]), batch._scheme_codes, p.mpar, p.tpar,
            p.upar, p.utype, p.tstart, p.ustart, batch.mstate, short, batch.tstate,
        )  # fmt: skip
