"""The branch-free motor-unit fast path of the "ros2" schemes (kernel._advance_unit_fast).

Contract: whenever _advance_unit_fast returns ok, its (f_int, f_eff, L_eff, S, f_env) are bit for bit
those of _advance_unit_exp for the same arguments; otherwise (a recruitment switch, a rise/fall flip or
a sag switch inside the step, or Tf < 16 h) the kernel redoes the unit with _advance_unit_exp.

1. Random unit states and inputs with the coefficients of a real muscle: the contract, compiled (the
   numba dispatchers, and _advance_unit_fast inlined into a compiled loop as in the kernel) and in plain
   Python (a subprocess with VM_STUDIO_NO_NUMBA=1, which must also give the same bits as the compiled
   code); a healthy share of ok and not-ok cases, every reason for not-ok represented on its own, and
   the not-ok cases exactly those with a reason.
2. End to end: a C-ordered ustate assigned to a "ros2" batch is stored Fortran-ordered and gives
   bit-identical forces (the kernel is compiled for one layout only), and recruitment crossings really
   take the slow path (X_SLOW).
"""

import math
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import MuscleBatch, _jit, kernel
from vm_studio.core.pack import Packed
from vm_studio.reference.fixtures import mixed_muscle

REPO_ROOT = Path(__file__).resolve().parents[2]
N_CASES = 20000
N_CASES_PLAIN = 6000  # plain-Python subprocess: the first cases only (~50 us per case)

# columns of a case row: every argument of the two functions
(H, MODE, U0, U1, S0, S1, THR, FSLOPE, LN, VN, FINT, FEFF, LEFF, SAG, AF, AFP, ESAG,
 TF1, TF2, TF3, TF4, FMIN, INVF, TL, AS1, AS2, TS, SAGON) = range(28)  # fmt: skip
N_COLS = 28
MODES = (kernel.MODE_NATURAL, kernel.MODE_NO_LEFF, kernel.MODE_CONTINUOUS, kernel.MODE_FES)
MODE_NAMES = {
    kernel.MODE_NATURAL: "natural",
    kernel.MODE_NO_LEFF: "natural_no_leff",
    kernel.MODE_CONTINUOUS: "natural_continuous",
    kernel.MODE_FES: "fes",
}
# unit upar columns -> case columns
_UNIT_COLUMNS = (
    (kernel.U_THRESHOLD, THR), (kernel.U_FSLOPE, FSLOPE), (kernel.U_TF1, TF1), (kernel.U_TF2, TF2),
    (kernel.U_TF3, TF3), (kernel.U_TF4, TF4), (kernel.U_FMIN, FMIN), (kernel.U_INV_FHALF, INVF),
    (kernel.U_TL, TL), (kernel.U_AS1, AS1), (kernel.U_AS2, AS2), (kernel.U_TS, TS), (kernel.U_SAG_ON, SAGON),
)  # fmt: skip


def _one_case(c):
    """Both functions on one case row, called as the kernel calls them (mode a float in the vectorised
    loop, an int on the scalar path; use_leff for the natural and FES modes; inv_h = 1/h)."""
    h = c[H]
    inv_h = 1.0 / h
    mode_f = c[MODE]
    mode = int(mode_f)
    use_leff = mode == kernel.MODE_NATURAL or mode == kernel.MODE_FES
    fast = kernel._advance_unit_fast(
        h, inv_h, mode_f, c[U0], c[U1], c[S0], c[S1], c[THR], c[FSLOPE], c[LN], c[VN], use_leff,
        c[FINT], c[FEFF], c[LEFF], c[SAG], c[AF], c[AFP], c[ESAG],
        c[TF1], c[TF2], c[TF3], c[TF4], c[FMIN], c[INVF], c[TL], c[AS1], c[AS2], c[TS], c[SAGON],
    )  # fmt: skip
    ref = kernel._advance_unit_exp(
        h, inv_h, mode, c[U0], c[U1], c[S0], c[S1], c[THR], c[FSLOPE], c[LN], c[VN], use_leff,
        c[FINT], c[FEFF], c[LEFF], c[SAG], c[AF], c[AFP], c[ESAG],
        c[TF1], c[TF2], c[TF3], c[TF4], c[FMIN], c[INVF], c[TL], c[AS1], c[AS2], c[TS], c[SAGON],
    )  # fmt: skip
    return fast, ref


def _run_cases(cases):
    """Both functions on every case row, called from Python with Python floats: the compiled numba
    dispatchers in process (vm_studio caches their standalone compilation), the plain source in the
    VM_STUDIO_NO_NUMBA=1 subprocess."""
    out_fast = np.empty((len(cases), 5))
    out_ref = np.empty((len(cases), 5))
    out_ok = np.empty(len(cases), dtype=np.bool_)
    for i, row in enumerate(np.asarray(cases).tolist()):
        fast, ref = _one_case(row)
        out_fast[i] = fast[:5]
        out_ok[i] = bool(fast[5])
        out_ref[i] = ref
    return out_fast, out_ref, out_ok


def _fast_loop(cases, out):
    """_advance_unit_fast over the case rows in one loop, as in kernel._advance_units_vectorised (where
    numba inlines it); out[:, :5] = results, out[:, 5] = ok."""
    for i in range(cases.shape[0]):
        mode = cases[i, MODE]
        use_leff = (mode == kernel.MODE_NATURAL) | (mode == kernel.MODE_FES)
        h = cases[i, H]
        r = kernel._advance_unit_fast(
            h, 1.0 / h, mode, cases[i, U0], cases[i, U1], cases[i, S0], cases[i, S1], cases[i, THR],
            cases[i, FSLOPE], cases[i, LN], cases[i, VN], use_leff, cases[i, FINT], cases[i, FEFF],
            cases[i, LEFF], cases[i, SAG], cases[i, AF], cases[i, AFP], cases[i, ESAG], cases[i, TF1],
            cases[i, TF2], cases[i, TF3], cases[i, TF4], cases[i, FMIN], cases[i, INVF], cases[i, TL],
            cases[i, AS1], cases[i, AS2], cases[i, TS], cases[i, SAGON],
        )  # fmt: skip
        out[i, 0] = r[0]
        out[i, 1] = r[1]
        out[i, 2] = r[2]
        out[i, 3] = r[3]
        out[i, 4] = r[4]
        out[i, 5] = 1.0 if r[5] else 0.0


if _jit.HAVE_NUMBA:  # pragma: no cover - depends on the environment
    import numba

    # a small wrapper (~2 s to compile): _advance_unit_fast inlined into a loop over arrays, the form the
    # kernel runs. (_advance_unit_exp is tested through its own compiled dispatcher: inlined into a test
    # wrapper it takes ~40 s to compile, uncached.)
    _fast_loop_compiled = numba.njit(error_model="numpy")(_fast_loop)
else:
    _fast_loop_compiled = _fast_loop


def _unit_pools():
    """upar rows of mixed_muscle() packed in each recruitment mode (same fibre types, the mode's
    thresholds and envelope slopes)."""
    return {mode: Packed([mixed_muscle(mode=MODE_NAMES[mode])]).upar for mode in MODES}


def make_cases(n=N_CASES, seed=1234):
    """Random unit states and inputs, weighted towards the switches the fast path must refuse."""
    rng = np.random.default_rng(seed)
    pools = _unit_pools()
    c = np.zeros((n, N_COLS))
    mode = rng.choice(np.array(MODES), n)
    c[:, MODE] = mode
    for m in MODES:
        sel = np.flatnonzero(mode == m)
        rows = pools[m][rng.integers(0, pools[m].shape[0], sel.size)]
        for ucol, col in _UNIT_COLUMNS:
            c[sel, col] = rows[:, ucol]
    c[:, H] = rng.choice(np.array([1e-3, 5e-3, 2e-2]), n, p=[0.8, 0.1, 0.1])
    # activations: slow ramps, threshold straddles (either way), independent draws, exact rest
    thr = c[:, THR]
    on = np.where(mode == kernel.MODE_FES, thr, np.maximum(thr, 0.001))
    kind = rng.choice(4, n, p=[0.45, 0.25, 0.15, 0.15])
    u0 = rng.uniform(0.0, 1.0, n)
    u1 = np.clip(u0 + rng.uniform(-0.02, 0.02, n), 0.0, 1.0)
    below = np.clip(on - rng.uniform(0.0, 0.05, n), 0.0, 1.0)
    above = np.clip(on + rng.uniform(0.0, 0.05, n), 0.0, 1.0)
    up = rng.random(n) < 0.5
    u0 = np.where(kind == 1, np.where(up, below, above), u0)
    u1 = np.where(kind == 1, np.where(up, above, below), u1)
    u1 = np.where(kind == 2, rng.uniform(0.0, 1.0, n), u1)
    u0 = np.where(kind == 3, 0.0, u0)
    u1 = np.where(kind == 3, np.where(rng.random(n) < 0.5, 0.0, u1), u1)
    c[:, U0], c[:, U1] = u0, u1
    s0 = rng.uniform(0.0, 40.0, n)
    c[:, S0] = s0
    c[:, S1] = np.where(
        rng.random(n) < 0.7, np.clip(s0 + rng.uniform(-2.0, 2.0, n), 0.0, 40.0), rng.uniform(0, 40, n)
    )
    # f_int, f_eff in [0, 2]: independent, both exactly 0, one 0, nearly equal (flips), f_eff near 0.1 (sag)
    fkind = rng.choice(5, n, p=[0.3, 0.15, 0.1, 0.25, 0.2])
    fint = rng.uniform(0.0, 2.0, n)
    feff = rng.uniform(0.0, 2.0, n)
    near = np.clip(fint + rng.uniform(-0.03, 0.03, n), 0.0, 2.0)
    feff = np.where(fkind == 3, near, feff)
    fint = np.where(fkind == 1, 0.0, fint)
    feff = np.where(fkind == 1, 0.0, feff)
    zero_one = rng.random(n) < 0.5
    fint = np.where((fkind == 2) & zero_one, 0.0, fint)
    feff = np.where((fkind == 2) & ~zero_one, 0.0, feff)
    feff = np.where(fkind == 4, 0.1 + rng.uniform(-0.02, 0.02, n), feff)
    fint = np.where(fkind == 4, feff + rng.uniform(-0.3, 0.3, n).clip(-feff, None), fint)
    c[:, FINT], c[:, FEFF] = fint, feff
    c[:, LN] = rng.uniform(0.6, 1.4, n)
    c[:, VN] = rng.uniform(-3.0, 3.0, n)
    c[:, LEFF] = rng.uniform(0.6, 1.4, n)
    c[:, AF] = np.where(rng.random(n) < 0.1, 0.0, rng.uniform(0.0, 1.0, n))
    c[:, AFP] = np.where(rng.random(n) < 0.1, c[:, AF], rng.uniform(0.0, 1.0, n))
    sag_on = c[:, SAGON] != 0.0
    c[:, SAG] = np.where(sag_on, rng.uniform(0.9, 1.8, n), 1.0)
    c[:, ESAG] = np.where(sag_on, np.exp(-c[:, H] / c[:, TS]), 1.0)  # as the kernel's Y_ESAG
    return c


def reasons(c):
    """Why each case is not the common case, computed from the inputs alone (numpy): recruitment switch,
    Tf < 16 h, rise/fall flip and sag switch inside the step (the last two from the exact single-branch
    cascade), a rise Tf that changes by more than CASCADE_TF_CHANGE over the step; ``ambiguous`` marks
    cases within rounding of a flip, sag or Tf-change decision."""
    mode = c[:, MODE]
    fes = mode == kernel.MODE_FES
    on = np.where(fes, c[:, THR], np.maximum(c[:, THR], 0.001))
    on_a = c[:, U0] >= on
    on_b = c[:, U1] >= on

    def f_on(u, s):
        return np.where(fes, s * c[:, INVF], c[:, FMIN] + c[:, FSLOPE] * (u - c[:, THR]))

    fa = np.where(on_a, f_on(c[:, U0], c[:, S0]), 0.0)
    fb = np.where(on_b, f_on(c[:, U1], c[:, S1]), 0.0)
    fint, feff, h = c[:, FINT], c[:, FEFF], c[:, H]
    rest = (fint == 0.0) & (feff == 0.0) & (fa == 0.0) & (fb == 0.0)
    af_n, af_p = c[:, AF], c[:, AFP]
    af_mid = np.clip(af_n + 0.5 * (af_n - af_p), 0.0, af_n + 0.5 * (1.0 - af_n))
    lm = c[:, LN] + c[:, VN] * (0.5 * h)
    rising = fint >= feff
    tf = np.where(
        rising, c[:, TF1] * lm * lm + c[:, TF2] * (0.5 * (fa + fb)), (c[:, TF3] + c[:, TF4] * af_mid) / lm
    )
    r = h / tf
    a = tf * (fb - fa) / h
    d1 = fint - fa + a
    e = np.exp(-r)
    x1 = fb - a + d1 * e
    x2 = fb - 2.0 * a + (feff - fa + 2.0 * a + d1 * r) * e
    switch = on_a != on_b
    tf_small = ~rest & (r > 0.0625)
    flip = ~rest & ((x1 >= x2) != rising)
    x2_end = np.where(rest, feff, x2)
    sag = (c[:, SAGON] != 0.0) & ((feff < 0.1) != (x2_end < 0.1))
    # the rise Tf = TF1 L^2 + TF2 f_env changes by more than CASCADE_TF_CHANGE of its smaller end
    lb = c[:, LN] + c[:, VN] * h
    tf_rise_a = c[:, TF1] * c[:, LN] ** 2 + c[:, TF2] * fa
    tf_rise_b = c[:, TF1] * lb**2 + c[:, TF2] * fb
    tf_margin = np.abs(tf_rise_b - tf_rise_a) - kernel.CASCADE_TF_CHANGE * np.minimum(tf_rise_a, tf_rise_b)
    tf_change = ~rest & (tf_margin > 0.0)
    ambiguous = ~rest & (
        (np.abs(x1 - x2) < 1e-9)
        | (np.abs(x2_end - 0.1) < 1e-9)
        | (np.abs(r - 0.0625) < 1e-9)
        | (np.abs(tf_margin) < 1e-12)
    )
    why = {"switch": switch, "tf_small": tf_small, "flip": flip, "sag": sag, "tf_change": tf_change}
    return why, ambiguous, rest


_ARG_NAMES = (
    "h", "mode", "u0", "u1", "s0", "s1", "threshold", "fslope", "l0", "lslope", "fint", "feff", "leff",
    "sag", "af_n", "af_prev", "esag", "tf1", "tf2", "tf3", "tf4", "fmin", "inv_fhalf", "tl", "as1", "as2",
    "ts", "sag_on",
)  # fmt: skip


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def _check_contract(cases, fast, ref, ok, label):
    assert np.all(np.isfinite(ref)), label
    same = np.all(_bits(fast) == _bits(ref), axis=1)
    bad = np.flatnonzero(ok & ~same)
    if bad.size:
        i = bad[0]
        pytest.fail(
            f"{label}: {bad.size} ok cases differ from _advance_unit_exp; first, case {i}: "
            f"args {dict(zip(_ARG_NAMES, cases[i].tolist(), strict=True))}, fast {fast[i].tolist()}, "
            f"exp {ref[i].tolist()}"
        )


@pytest.fixture(scope="module")
def cases():
    return make_cases()


@pytest.fixture(scope="module")
def results(cases):
    return _run_cases(cases)


def test_fast_path_equals_exp_path_whenever_ok(cases, results):
    """The contract on 20000 random cases, through the compiled dispatchers and through a compiled loop
    with _advance_unit_fast inlined; the ok cases are common and cover every mode and state."""
    fast, ref, ok = results
    _check_contract(cases, fast, ref, ok, "compiled" if _jit.HAVE_NUMBA else "plain Python")
    # the same with _advance_unit_fast inlined into a compiled loop over arrays (as in the kernel)
    loop = np.empty((cases.shape[0], 6))
    _fast_loop_compiled(np.ascontiguousarray(cases), loop)
    np.testing.assert_array_equal(loop[:, 5] != 0.0, ok)
    np.testing.assert_array_equal(_bits(loop[:, :5]), _bits(fast))
    _check_contract(cases, loop[:, :5], ref, loop[:, 5] != 0.0, "compiled loop")
    # the common case is common, and the test can fail both ways
    assert 0.3 < ok.mean() < 0.9, ok.mean()
    # the ok cases cover every mode, resting units and active ones, each step length
    _, _, rest = reasons(cases)
    for m in MODES:
        assert np.sum(ok & (cases[:, MODE] == m) & ~rest) > 500, m
    assert np.sum(ok & rest) > 100
    assert np.sum(ok & (cases[:, H] == 1e-3) & ~rest) > 5000
    for h in (5e-3, 2e-2):  # Tf < 16 h for nearly every active unit: only units at rest stay ok
        assert np.sum(ok & (cases[:, H] == h) & rest) > 20, h
    # ... and units whose sag or L_eff actually changed
    assert np.sum(ok & (cases[:, SAGON] != 0.0) & (ref[:, 3] != cases[:, SAG])) > 500
    assert np.sum(ok & (ref[:, 2] != cases[:, LEFF])) > 2000


def test_not_ok_cases_are_exactly_those_with_a_reason(cases, results):
    """ok is refused exactly for the five documented reasons (classified independently from the inputs),
    and each reason alone is frequent enough that dropping its test from ok would break the contract."""
    fast, ref, ok = results
    why, ambiguous, _ = reasons(cases)
    any_reason = np.logical_or.reduce(list(why.values()))
    clear = ~ambiguous
    # a reason makes the fast path refuse (else its result would be that of the wrong branch) ...
    for name, mask in why.items():
        wrong = np.flatnonzero(mask & clear & ok)
        assert wrong.size == 0, f"{name}: {wrong.size} cases accepted, first {cases[wrong[0]].tolist()}"
    # ... and it refuses only for a reason (the common case stays on the fast path)
    spurious = np.flatnonzero(~ok & ~any_reason & clear)
    assert spurious.size == 0, f"{spurious.size} refused without reason, first {cases[spurious[0]].tolist()}"
    # every reason occurs on its own among the refused cases (so each condition of ok is exercised)
    for name, mask in why.items():
        alone = mask & ~np.logical_or.reduce([m for k, m in why.items() if k != name])
        assert np.sum(alone & ~ok & clear) >= 30, (name, int(np.sum(alone & ~ok)))
    # Tf < 16 h also occurs at h = 1 ms (fast F-type rise), not only at the long steps
    assert np.sum(why["tf_small"] & (cases[:, H] == 1e-3) & ~ok) >= 30
    # the refused cases are real: there, the single-branch result is not that of _advance_unit_exp
    differs = ~np.all(_bits(fast) == _bits(ref), axis=1)
    assert np.sum(~ok & differs) > 0.9 * np.sum(~ok)


_PLAIN_SCRIPT = """
import importlib.util, sys
import numpy as np
spec = importlib.util.spec_from_file_location("fast_path_plain", sys.argv[1])
mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mod)
from vm_studio.core import _jit, kernel
assert not _jit.HAVE_NUMBA, "VM_STUDIO_NO_NUMBA=1 must select the plain-Python path"
assert not hasattr(kernel._advance_unit_fast, "py_func")
fast, ref, ok = mod._run_cases(np.load(sys.argv[2]))
np.savez(sys.argv[3], fast=fast, ref=ref, ok=ok)
"""


def test_fast_path_contract_in_plain_python(cases, results, tmp_path, run_python):
    """Without numba (subprocess, VM_STUDIO_NO_NUMBA=1): the same contract, and the same bits as the
    compiled functions for both paths (the plain-Python export reproduces the app)."""
    sub = cases[:N_CASES_PLAIN]
    src, dst = tmp_path / "cases.npy", tmp_path / "plain.npz"
    np.save(src, sub)
    run_python(_PLAIN_SCRIPT, __file__, src, dst)
    plain = np.load(dst)
    _check_contract(sub, plain["fast"], plain["ref"], plain["ok"], "plain Python")
    assert 0.3 < plain["ok"].mean() < 0.9
    fast, ref, ok = (x[:N_CASES_PLAIN] for x in results)
    np.testing.assert_array_equal(plain["ok"], ok)
    np.testing.assert_array_equal(_bits(plain["ref"]), _bits(ref))
    np.testing.assert_array_equal(_bits(plain["fast"]), _bits(fast))


# -------------------------------------------------------------------------------------------- end to end

DURATION_S = 2.0
DT_S = 1e-3


def _batch_muscles():
    return [
        mixed_muscle(),
        mixed_muscle(
            mass_g=40.0,
            l0_cm=8.0,
            l0t_cm=15.0,
            path_lmax_cm=25.0,
            ur=0.6,
            composition=(("S", 0.3, 3), ("F", 0.7, 4)),
            name="fast",
        ),
        mixed_muscle(
            mass_g=250.0,
            l0_cm=12.0,
            l0t_cm=25.0,
            path_lmax_cm=39.0,
            ur=0.9,
            composition=(("S", 0.8, 6), ("F", 0.2, 1)),
            name="slow",
        ),
    ]


def _inputs(t):
    """[time, muscle] activation ramps up to full and back to 0 (every unit recruited and de-recruited,
    at different rates per muscle) and slowly varying paths."""
    ramps = []
    for peak_s, width_s in ((0.7, 0.6), (1.0, 0.9), (1.2, 0.5)):
        ramps.append(np.clip(1.0 - np.abs(t - peak_s) / width_s, 0.0, 1.0) ** 1.5)
    act = np.column_stack(ramps)
    path = np.column_stack(
        [
            0.30 + 0.01 * np.sin(2 * np.pi * 1.5 * t),
            0.23 + 0.008 * np.sin(2 * np.pi * 2.0 * t + 1.0),
            0.36 + 0.012 * np.sin(2 * np.pi * 0.8 * t),
        ]
    )
    return act, path


def _time_grid():
    return np.round(np.arange(0.0, DURATION_S + 0.5 * DT_S, DT_S), 12)


def _unit_arg_layouts():
    """Layouts of the upar and ustate arguments (positions 7 and 12) of every compiled run_batch
    signature."""
    return {(sig[7].layout, sig[12].layout) for sig in getattr(kernel.run_batch, "signatures", ())}


def test_a_c_ordered_unit_state_is_stored_fortran_ordered_and_gives_the_same_bits():
    """3 "ros2" muscles, 2 s of recruiting and de-recruiting ramps: a C-ordered ustate assigned to the
    batch is stored as a Fortran-ordered copy of the same values, the forces are bit-identical to the
    default batch's, and the kernel is never compiled for a C-ordered ustate (nor for a one-unit batch,
    whose one-row arrays would be C-contiguous as well)."""
    t = _time_grid()
    act, path = _inputs(t)
    default = MuscleBatch(_batch_muscles(), dt=DT_S, scheme="ros2")
    assert default.ustate.flags.f_contiguous and not default.ustate.flags.c_contiguous
    ref = default.simulate(t, act, path)
    c_order = MuscleBatch(_batch_muscles(), dt=DT_S, scheme="ros2")
    given = np.ascontiguousarray(c_order.ustate)
    given[:, 0] = np.arange(given.shape[0])  # values are copied, not the array
    c_order.ustate = given
    assert c_order.ustate is not given and c_order.ustate.flags.f_contiguous
    np.testing.assert_array_equal(c_order.ustate, given)
    got = c_order.simulate(t, act, path)
    one_unit = MuscleBatch([mixed_muscle(composition=(("S", 1.0, 1),), name="one")], dt=DT_S, scheme="ros2")
    assert one_unit.n_units == 1 and one_unit.ustate.shape == (1, kernel.N_USTATE_ALL)
    single = one_unit.simulate(t, act[:, :1], path[:, :1], internals=True)
    assert single.units["f_eff"].shape == (t.size, 1) and np.ptp(single.force_n) > 0.0
    if _jit.HAVE_NUMBA:  # one layout compiled, one-unit batches included
        assert _unit_arg_layouts() == {("F", "F")}
    assert np.ptp(ref.force_n[:, 0]) > 0.3 * default.f0_n[0]  # a real contraction
    np.testing.assert_array_equal(got.force_n.view(np.int64), ref.force_n.view(np.int64))
    np.testing.assert_array_equal(got.fascicle_length_l0, ref.fascicle_length_l0)
    np.testing.assert_array_equal(c_order.ustate[:, : kernel.N_USTATE], default.ustate[:, : kernel.N_USTATE])
    with pytest.raises(ValueError, match=r"ustate must have shape"):
        c_order.ustate = given[:-1]
    with pytest.raises(ValueError, match=r"mstate must have shape"):
        c_order.mstate = np.zeros((1, 1))


def test_recruitment_crossings_take_the_slow_path():
    """Stepping the same batch tick by tick: X_SLOW is set for every unit at each step in which the
    activation crosses its threshold, and the slow path stays rare."""
    t = _time_grid()
    act, path = _inputs(t)
    batch = MuscleBatch(_batch_muscles(), dt=DT_S, scheme="ros2")
    p = batch.packed
    batch.reset(path[0], act[0])
    thresholds = p.upar[:, kernel.U_THRESHOLD]
    muscle_of_unit = np.repeat(np.arange(p.n_muscles), np.diff(p.ustart))
    on = np.maximum(thresholds, 0.001)  # natural mode
    slow = np.zeros((t.size - 1, p.n_units), dtype=bool)
    crossing = np.zeros_like(slow)
    force = np.zeros((t.size, p.n_muscles))
    force[0] = batch.force_n
    for n in range(1, t.size):
        force[n] = batch.step(t[n] - t[n - 1], act[n], path[n])
        slow[n - 1] = batch.ustate[:, kernel.X_SLOW] != 0.0
        u0, u1 = act[n - 1, muscle_of_unit], act[n, muscle_of_unit]
        crossing[n - 1] = (u0 >= on) != (u1 >= on)
    # every unit is recruited and de-recruited at least once, and each such step went the slow path
    assert np.all(crossing.sum(axis=0) >= 2)
    assert np.all(slow[crossing]), np.argwhere(crossing & ~slow)[:5]
    # the slow path stays rare: most unit steps take the vectorised common case
    assert slow.mean() < 0.05, slow.mean()  # measured 0.2 %
    assert np.sum(slow & ~crossing) > 0  # flips and sag switches too, not only recruitment
    # stepping one tick at a time is the same simulation as simulate()
    ref = MuscleBatch(_batch_muscles(), dt=DT_S, scheme="ros2").simulate(t, act, path)
    np.testing.assert_array_equal(force, ref.force_n)


def test_reason_classifier_on_a_hand_made_switch():
    """The test's own reason classifier agrees with the kernel's threshold test on a hand-made case."""
    upar = _unit_pools()[kernel.MODE_NATURAL]
    c = np.zeros((1, N_COLS))
    for ucol, col in _UNIT_COLUMNS:
        c[0, col] = upar[0, ucol]
    c[0, [H, MODE, U0, U1, LN, LEFF, SAG, ESAG]] = [1e-3, kernel.MODE_NATURAL, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    why, _, rest = reasons(c)
    assert why["switch"][0] and not rest[0]
    _, ref, ok = _run_cases(c)
    assert not ok[0] and ref[0, 4] == upar[0, kernel.U_FMIN] + upar[0, kernel.U_FSLOPE] * (
        1.0 - upar[0, kernel.U_THRESHOLD]
    )
    assert math.isfinite(ref[0, 0])
