"""vmath.vexp / vlog (arithmetic-only exp and log of the "ros2" hot loops).

(a) Accuracy against ``math`` on fixed-seed random inputs over the documented ranges (exp <= 1 ulp on
[-708, 709], log <= 2 ulp on every finite x > 0 including subnormals) and the
documented special values (0 below -708, inf above 709, NaN -> NaN; log(+-0) = -inf, log(x < 0) = NaN,
log(inf) = inf, never raises).
(b) Bit-identity of the numba-compiled path (in process, numba installed) and the plain-Python path
(``VM_STUDIO_NO_NUMBA=1`` set before vm_studio is imported, so it runs in a subprocess).
"""

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import _jit, vmath

REPO_ROOT = Path(__file__).resolve().parents[2]
SQRT2 = math.sqrt(2.0)

#: Special and boundary inputs (evaluated by every function in the bit-identity test).
EDGE = np.array(
    [
        0.0, -0.0, 5e-324, 1e-323, 1e-310, 2.2250738585072014e-308,
        np.nextafter(2.2250738585072014e-308, 0.0), np.nextafter(2.2250738585072014e-308, 1.0), 1e-300,
        1e-20, 1e-16, 1.0, np.nextafter(1.0, 0.0), np.nextafter(1.0, 2.0), np.nextafter(SQRT2, 0.0), SQRT2,
        np.nextafter(SQRT2, 2.0),
        np.nextafter(np.nextafter(SQRT2, 2.0), 2.0), 1.0 / SQRT2, np.nextafter(1.0 / SQRT2, 0.0), 0.5, 2.0,
        709.0, np.nextafter(709.0, 0.0), np.nextafter(709.0, 1e3), -708.0, np.nextafter(-708.0, 0.0),
        np.nextafter(-708.0, -1e3), 709.78, 710.0, -745.0, -746.0, 1e300, 1.7976931348623157e308,
        -1.0, -5e-324, -1e300, np.inf, -np.inf, np.nan,
    ]
)  # fmt: skip


def _ordered(a):
    """float64 -> int64 keys that are monotonic in the value (-0.0 and 0.0 both 0): ulp distances."""
    i = np.asarray(a, dtype=np.float64).view(np.int64)
    return np.where(i < 0, np.int64(-(2**63)) - i, i)


def _ulp_distance(got, ref):
    return np.abs(_ordered(got) - _ordered(ref))


def _random_inputs():
    """Fixed-seed inputs over each function's documented range (a few extra hard spots)."""
    rng = np.random.default_rng(20240611)
    ln2 = math.log(2.0)
    k = rng.integers(-1021, 1023, 4000)
    exp_x = np.concatenate(
        [
            rng.uniform(-708.0, 709.0, 30000),
            rng.uniform(-1.0, 1.0, 6000),
            rng.uniform(-1e-3, 1e-3, 2000),
            # next to the range-reduction switch points x = (k + 1/2) ln 2
            (k + 0.5) * ln2 * (1.0 + rng.uniform(-1e-15, 1e-15, k.size)),
            rng.uniform(-40.0, 0.0, 4000),  # the kernel's use: exp(-r), exp(nf log base)
        ]
    )
    exp_x = np.clip(exp_x, -708.0, 709.0)
    log_x = np.concatenate(
        [
            np.exp(rng.uniform(math.log(5e-324), math.log(1.7e308), 30000)),  # log-uniform, subnormals too
            rng.uniform(5e-324, 2.2250738585072014e-308, 2000),  # subnormals, uniform
            rng.uniform(0.5, 2.0, 6000),
            1.0 + rng.uniform(-1e-6, 1e-6, 2000),
            # next to the sqrt 2 switch of the mantissa, at every scale
            SQRT2 * (1.0 + rng.uniform(-1e-15, 1e-15, 2000)) * np.exp2(rng.integers(-1000, 1000, 2000)),
            np.exp2(rng.integers(-1074, 1024, 1000).astype(float)),  # powers of two
        ]
    )
    log_x = log_x[np.isfinite(log_x) & (log_x > 0.0)]
    return exp_x, log_x


def _py_eval(func, xs):
    return np.array([func(float(x)) for x in xs], dtype=np.float64)


if _jit.HAVE_NUMBA:  # pragma: no cover - depends on the environment
    import numba

    @numba.njit(error_model="numpy")
    def _jit_eval_all(xs, which):
        out = np.empty(xs.shape[0])
        for i in range(xs.shape[0]):
            if which == 0:
                out[i] = vmath.vexp(xs[i])
            else:
                out[i] = vmath.vlog(xs[i])
        return out


_FUNCS = {"vexp": 0, "vlog": 1}


def _evaluate(name, xs):
    """The in-process implementation (compiled if vm_studio uses numba, else plain Python) over xs."""
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    if _jit.HAVE_NUMBA:
        return _jit_eval_all(xs, _FUNCS[name])
    return _py_eval(getattr(vmath, name), xs)


@pytest.fixture(scope="module")
def inputs():
    return _random_inputs()


# ---------------------------------------------------------------------------------------------- accuracy


@pytest.mark.parametrize(
    "index,name,ref_func,max_ulp,min_exact",
    [(0, "vexp", math.exp, 1, 0.8), (1, "vlog", math.log, 2, 0.7)],  # share exactly rounded (vexp: ~93 %)
)
def test_within_ulp_of_math(inputs, index, name, ref_func, max_ulp, min_exact):
    xs = inputs[index]
    got = _evaluate(name, xs)
    ref = _py_eval(ref_func, xs)
    dist = _ulp_distance(got, ref)
    worst = int(np.argmax(dist))
    assert dist.max() <= max_ulp, f"{name}({xs[worst]!r}) = {got[worst]!r}, math: {ref[worst]!r}"
    assert np.mean(dist == 0) > min_exact


def test_vexp_special_values():
    xs = np.array(
        [-708.0, 709.0, 0.0, -0.0, np.nextafter(709.0, 1e3), 709.78, 710.0, 1e300, np.inf,
         np.nextafter(-708.0, -1e3), -708.4, -745.0, -1e300, -np.inf, np.nan]
    )  # fmt: skip
    got = _evaluate("vexp", xs)
    assert _ulp_distance(got[:2], [math.exp(-708.0), math.exp(709.0)]).max() <= 1
    assert got[2] == 1.0 and got[3] == 1.0
    assert np.all(got[4:9] == np.inf)  # above 709: inf
    assert np.all(got[9:14] == 0.0) and not np.any(np.signbit(got[9:14]))  # below -708: +0.0
    assert np.isnan(got[14])


def test_vlog_special_values_and_subnormals():
    xs = np.array([0.0, -0.0, -5e-324, -1.0, -np.inf, np.nan, np.inf, 1.0, 2.0, 0.5])
    got = _evaluate("vlog", xs)
    assert got[0] == -np.inf and got[1] == -np.inf
    assert np.all(np.isnan(got[2:6]))
    assert got[6] == np.inf
    assert got[7] == 0.0 and not np.signbit(got[7])
    assert got[8] == math.log(2.0) and got[9] == -math.log(2.0)  # exact e ln 2 reconstruction
    sub = np.array([5e-324, 1e-323, 1e-320, 1e-310, np.nextafter(2.2250738585072014e-308, 0.0),
                    2.2250738585072014e-308, np.nextafter(2.2250738585072014e-308, 1.0)])  # fmt: skip
    assert _ulp_distance(_evaluate("vlog", sub), _py_eval(math.log, sub)).max() <= 2


def test_vlog_never_raises():
    """Where math.log raises (0, negatives) or for inf/NaN, vlog returns a value; called one by one from
    Python (the compiled dispatcher, or the plain source without numba; the plain source under numba is
    run in the subprocess of test_compiled_and_plain_python_bit_identical)."""
    for x in (0.0, -0.0, -1.0, -5e-324, -1e300, -math.inf, math.inf, math.nan):
        y = vmath.vlog(x)
        assert isinstance(y, float)


# ---------------------------------------------------------------------------------------- bit identity

_SUBPROCESS = textwrap.dedent(
    """
    import sys
    import numpy as np
    from vm_studio.core import _jit, vmath
    assert not _jit.HAVE_NUMBA, "VM_STUDIO_NO_NUMBA=1 must select the plain-Python path"
    assert not hasattr(vmath.vexp, "py_func"), type(vmath.vexp)
    data = np.load(sys.argv[1])
    out = {}
    for name in ("vexp", "vlog"):
        func = getattr(vmath, name)
        out[name] = np.array([func(float(x)) for x in data[name]], dtype=np.float64)
    np.savez(sys.argv[2], **out)
    """
)


def _bit_identity_inputs(inputs):
    exp_x, log_x = inputs
    return {
        "vexp": np.concatenate([exp_x, EDGE, np.linspace(-760.0, 760.0, 2001)]),
        "vlog": np.concatenate([log_x, EDGE, -log_x[:200]]),
    }


def test_compiled_and_plain_python_bit_identical(inputs, tmp_path, run_python):
    data = _bit_identity_inputs(inputs)
    src = tmp_path / "inputs.npz"
    dst = tmp_path / "plain.npz"
    np.savez(src, **data)
    run_python(_SUBPROCESS, src, dst)
    plain = np.load(dst)
    for name, xs in data.items():
        got = _evaluate(name, xs)
        ref = plain[name]
        assert ref.shape == xs.shape
        # same bits, NaNs included (sign and payload)
        mismatch = np.flatnonzero(got.view(np.int64) != ref.view(np.int64))
        assert mismatch.size == 0, (
            f"{name}: {mismatch.size} differences, first at x = {xs[mismatch[0]]!r}: "
            f"in process {got[mismatch[0]]!r}, plain Python {ref[mismatch[0]]!r}"
        )


@pytest.mark.skipif(not _jit.HAVE_NUMBA, reason="numba is not installed")
def test_compiled_libm_calls_equal_python_math():
    """The kernel's scalar math.exp / math.log / math.log1p, compiled (numba binds them to its helper
    library's C functions), give the bits of CPython's ``math`` on fixed-seed random arguments over the
    kernel's ranges and the edge values (numba = plain Python rests on it wherever the mechanics calls
    them)."""
    import numba

    @numba.njit(cache=False)
    def compiled(x, out):
        for i in range(x.shape[0]):
            out[0, i] = math.exp(x[i])
            out[1, i] = math.log(x[i]) if x[i] > 0.0 else 0.0
            out[2, i] = math.log1p(x[i]) if x[i] > -1.0 else 0.0

    rng = np.random.default_rng(20261218)
    x = np.concatenate(
        [
            rng.uniform(-745.0, 710.0, 20000),
            rng.uniform(-1.0, 1.0, 20000),
            np.exp(rng.uniform(-700, 700, 20000)),
            EDGE,
        ]
    )
    x = x[np.isfinite(x)]
    out = np.empty((3, x.shape[0]))
    compiled(x, out)

    def exp_or_inf(v):
        try:
            return math.exp(v)
        except OverflowError:  # CPython raises where the C function returns inf
            return math.inf

    want = np.array(
        [
            [exp_or_inf(v) for v in x],
            [math.log(v) if v > 0.0 else 0.0 for v in x],
            [math.log1p(v) if v > -1.0 else 0.0 for v in x],
        ]
    )
    assert np.array_equal(out.view(np.int64), want.view(np.int64))
