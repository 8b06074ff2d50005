"""Compiled Radau IIA (order 5) reference for sampled, piecewise-linear inputs.

The same model, branch logic and event semantics as :func:`vm_studio.reference.radau.reference_simulate`
(decisions item 8: every branch held fixed inside a segment, a terminal event where one would flip,
branches re-selected by a look-ahead at a switch sitting at zero, each switch's event threshold offset so
that the event function starts positive; the fascicle's stop at ranges.FASCICLE_LENGTH_MIN_L0 as a
switch), for inputs given as samples at the output times and linearly interpolated between them (the
inputs every fixed-step scheme of the core sees). It also covers the natural-continuous mode, which the
scipy one does not (spec 6: the U_eff filter with its rise/fall switch U - U_eff, and the lumped types
weighted by (U_eff - theta_t)+, a switch per type). Every sample time is a knot, so the inputs are linear
inside a segment and the whole integration runs compiled (numba; plain Python without it).

The integrator is the three-stage Radau IIA collocation method (Hairer & Wanner, Solving Ordinary
Differential Equations II, sections IV.5 and IV.8): simplified Newton iterations on the transformed
stage system (one real and one complex linear system of the state's size), the embedded third-order
error estimate filtered by (I - h gamma0 J)^-1, the collocation polynomial as dense output. The
coefficients are derived below from the collocation conditions, not tabulated. Departures from the
textbook code, each a matter of cost, not of accuracy: the Jacobian is a forward difference of the
fixed-branch vector field (it only drives the Newton iteration and the error filter), and it, the LU
factors and the step size are carried from one segment to the next while the branches stay the same;
a switch is looked for at the three collocation points of every step as well as at its end (a switch
crossed twice inside one step is still found if it is negative at one of them).

:func:`reference_simulate_sampled` is tested against the scipy implementation on stored cases
(tests/core/test_radau_sampled.py); it is the reference of benchmarks/accuracy_campaign.py.
"""

from __future__ import annotations

import math
import time

import numpy as np

from vm_studio.core import BlockParameters
from vm_studio.core._jit import jit
from vm_studio.core.elements import RECRUITMENT_FLOOR
from vm_studio.core.initial import initial_length_l0
from vm_studio.core.kernel import TAU_UEFF_FALL_S, TAU_UEFF_RISE_S
from vm_studio.core.ranges import FASCICLE_LENGTH_MIN_L0

from .radau import ReferenceResult

__all__ = ["ReferenceBudgetError", "radau_iia_coefficients", "reference_simulate_sampled"]


class ReferenceBudgetError(RuntimeError):
    """The integration ran longer than its wall-time budget."""


# ------------------------------------------------------------------------------------ coefficients
def radau_iia_coefficients() -> dict[str, np.ndarray]:
    """Radau IIA (3 stages) from its collocation conditions: nodes c, matrix A, the transformation T
    with T^-1 A^-1 T = [[gamma, 0, 0], [0, alpha, -sigma], [0, sigma, alpha]], the error-estimate
    weights E (err = (gamma/h - J)^-1 (f0 + sum_j E_j Z_j / h)) and the dense-output matrix P
    (Y(t0 + tau h) = y0 + sum_j Z_j sum_k P[j, k] tau^(k+1))."""
    s6 = math.sqrt(6.0)
    c = np.array([(4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0])
    vander = np.vander(c, 3, increasing=True)  # vander[i, k] = c_i^k
    lagrange = np.linalg.solve(vander, np.eye(3))  # column j: coefficients of the j-th Lagrange basis
    powers = np.arange(1, 4)
    a = np.array([[np.sum(lagrange[:, j] * c[i] ** powers / powers) for j in range(3)] for i in range(3)])
    ainv = np.linalg.inv(a)
    values, vectors = np.linalg.eig(ainv)
    real = int(np.argmin(np.abs(values.imag)))
    cplx = int(np.argmax(values.imag))
    t = np.column_stack([vectors[:, real].real, vectors[:, cplx].real, vectors[:, cplx].imag])
    tinv = np.linalg.inv(t)
    lam = tinv @ ainv @ t
    gamma, alpha, sigma = lam[0, 0], lam[1, 1], lam[2, 1]
    expected = np.array([[gamma, 0.0, 0.0], [0.0, alpha, -sigma], [0.0, sigma, alpha]])
    if not np.allclose(lam, expected, atol=1e-12):
        raise AssertionError("Radau IIA transformation is not block diagonal")
    # embedded order-3 solution y0 + h (gamma0 f0 + sum_i bhat_i f_i), gamma0 = 1 / gamma
    gamma0 = 1.0 / gamma
    bhat = np.linalg.solve(np.vstack([np.ones(3), c, c * c]), np.array([1.0 - gamma0, 0.5, 1.0 / 3.0]))
    b = a[2]
    e = gamma * ((bhat - b) @ ainv)
    p = np.linalg.inv(np.column_stack([c, c * c, c**3])).T
    return {"c": c, "a": a, "t": t, "tinv": tinv, "lam": np.array([gamma, alpha, sigma]), "e": e, "p": p}


_CO = radau_iia_coefficients()
_C = _CO["c"]
_T = _CO["t"]
_TI = _CO["tinv"]
_LAM = _CO["lam"]
_E = _CO["e"]
_P = _CO["p"]
_MAXIT = 7
_EPS = float(np.finfo(float).eps)

# columns of the per-unit table U
_U_TYPE_KEYS = (
    "nf0",
    "nf1",
    "af",
    "tf1_s",
    "tf2_s",
    "tf3_s",
    "tf4_s",
    "tl_s",
    "as1",
    "as2",
    "ts_s",
    "fmin_f05",
    "fmax_f05",
    "f_half_pps",
)
_U_PCSA, _U_THETA, _U_ON, _U_SAG_ON = 14, 15, 16, 17
# columns of the per-type table T
_T_KEYS = (
    "cy",
    "vy_l0_per_s",
    "ty_s",
    "beta",
    "omega",
    "rho",
    "av0",
    "av1",
    "av2",
    "bv_l0_per_s",
    "vmax_l0_per_s",
    "cv0",
    "cv1",
)
_T_YIELD_ON = 13
# the global vector G: c1 k1 lr1 c2 k2 lr2 ct kt lrt viscosity lmax l0_m l0t_m K use_leff fes l_stop
# continuous tau_rise tau_fall. State: L, V, F_int (n), F_eff (n), L_eff (n), sag (n), yield (n_types),
# and U_eff (natural_continuous only). Switches (4 n + 6): recruited, rising, sag high, U_eff above the
# unit's threshold (natural_continuous only; per unit), then V, -F_CE, lr2 - L, L - 1, U - U_eff
# (natural_continuous only) and the stop, last.


# ------------------------------------------------------------------------------------ model (compiled)
@jit
def _softplus(z):
    if z > 0.0:
        return z + math.log1p(math.exp(-z))
    return math.log1p(math.exp(z))


@jit
def _rhs(t, y, dy, U, ti, T, G, BU, BG, inp, at):
    """Fixed-branch vector field (spec 1.1-1.2, 4.4-4.5, 5.3-5.4, 6) into ``dy``; ``at`` is work (n_types)."""
    n = U.shape[0]
    nt = T.shape[0]
    L = y[0]
    V = y[1]
    dtt = t - inp[0]
    u = inp[1] + inp[2] * dtt
    path = inp[3] + inp[4] * dtt
    stim = inp[5] + inp[6] * dtt
    use_leff = G[14] != 0.0
    fes = G[15] != 0.0
    continuous = G[17] != 0.0
    ueff = 0.0
    denominator = 1.0
    if continuous:  # spec 6: A_t = U_eff sum_u w_u Af_u, w_u = (U_eff - theta_u)+ / sum_s (U_eff - theta_s)+
        ueff = y[2 + 4 * n + nt]
        total_excess = 0.0
        for i in range(n):
            if BU[3, i] != 0:
                total_excess += ueff - U[i, _U_THETA]
        if total_excess > 0.0:
            denominator = total_excess
    for k in range(nt):
        at[k] = 0.0
    for i in range(n):
        fint = y[2 + i]
        feff = y[2 + n + i]
        leff = y[2 + 2 * n + i]
        sag = y[2 + 3 * n + i]
        k = ti[i]
        yy = y[2 + 4 * n + k]
        fenv = 0.0
        if BU[0, i] != 0:
            if fes:
                fenv = stim / U[i, 13]
            else:
                th = U[i, _U_THETA]
                fenv = U[i, 11] + (U[i, 12] - U[i, 11]) * (u - th) / (1.0 - th)
        lf = leff if use_leff else L
        nf = U[i, 0] + U[i, 1] * (1.0 / lf - 1.0)
        base = yy * sag * feff / (U[i, 2] * nf)
        z = math.exp(nf * math.log(base)) if base > 0.0 else 0.0
        e = math.exp(-z)
        af = 1.0 - e
        tf = U[i, 3] * L * L + U[i, 4] * fenv if BU[1, i] != 0 else (U[i, 5] + U[i, 6] * af) / L
        dy[2 + i] = (fenv - fint) / tf
        dy[2 + n + i] = (fint - feff) / tf
        if use_leff:
            d = L - leff
            dy[2 + 2 * n + i] = d * d * d / (U[i, 7] * e)
        else:
            dy[2 + 2 * n + i] = 0.0
        if U[i, _U_SAG_ON] != 0.0:
            target = U[i, 9] if BU[2, i] != 0 else U[i, 8]
            dy[2 + 3 * n + i] = (target - sag) / U[i, 10]
        else:
            dy[2 + 3 * n + i] = 0.0
        if continuous:
            if BU[3, i] != 0:
                at[k] += ueff * (ueff - U[i, _U_THETA]) / denominator * af
        else:
            at[k] += U[i, _U_PCSA] * af
    if continuous:
        dy[2 + 4 * n + nt] = (u - ueff) / (G[18] if BG[5] != 0 else G[19])
    sv = 1.0 if BG[0] != 0 else -1.0
    sx = 1.0 if BG[3] != 0 else -1.0
    fpe2 = G[3] * (math.exp(G[4] * (L - G[5])) - 1.0) if BG[2] != 0 else 0.0
    total = 0.0
    for k in range(nt):
        yk = y[2 + 4 * n + k]
        if T[k, _T_YIELD_ON] != 0.0:
            ytarget = 1.0 - T[k, 0] * (1.0 - math.exp(-(sv * V) / T[k, 1]))
            dy[2 + 4 * n + k] = (ytarget - yk) / T[k, 2]
        else:
            dy[2 + 4 * n + k] = 0.0
        ax = sx * (L ** T[k, 3] - 1.0) / T[k, 4]
        flv = math.exp(-(ax ** T[k, 5])) if ax > 0.0 else 1.0
        if BG[0] != 0:
            a = T[k, 6] + T[k, 7] * L + T[k, 8] * L * L
            fvv = (T[k, 9] - a * V) / (T[k, 9] + V)
        else:
            fvv = (T[k, 10] - V) / (T[k, 10] + (T[k, 11] + T[k, 12] * L) * V)
        total += at[k] * (flv * fvv + fpe2)
    raw = G[0] * G[1] * _softplus((L / G[10] - G[2]) / G[1]) + G[9] * V + total
    fce = 0.0 if BG[1] != 0 else raw
    lt = (path - L * G[11]) / G[12]
    fse = G[6] * G[7] * _softplus((lt - G[8]) / G[7])
    if BG[4] != 0:  # pressed against the fascicle's stop: L and V frozen
        dy[0] = 0.0
        dy[1] = 0.0
    else:
        dy[0] = V
        dy[1] = G[13] * (fse - fce)


@jit
def _switches(t, y, stopped, h, U, ti, T, G, inp, at):
    """Signed distances to every switch into ``h`` (4 n + 6; positive = the 'upper' branch), as
    radau._Model.raw_switches: recruited, rising, sag high, U_eff - theta (per unit), then V, -F_CE
    (clip), lr2 - L (FPE2 on), L - 1 (FL long side), U - U_eff (the U_eff filter rising), and the stop
    (L - L_stop while free; the net force FSE - max(F_CE, 0) while ``stopped``). The two
    natural-continuous switches are 1 (never met) in the other modes."""
    n = U.shape[0]
    nt = T.shape[0]
    L = y[0]
    V = y[1]
    dtt = t - inp[0]
    u = inp[1] + inp[2] * dtt
    path = inp[3] + inp[4] * dtt
    use_leff = G[14] != 0.0
    continuous = G[17] != 0.0
    ueff = y[2 + 4 * n + nt] if continuous else 0.0
    denominator = 0.0
    for i in range(n):
        if continuous and ueff - U[i, _U_THETA] > 0.0:
            denominator += ueff - U[i, _U_THETA]
    if denominator == 0.0:
        denominator = 1.0
    for k in range(nt):
        at[k] = 0.0
    for i in range(n):
        fint = y[2 + i]
        feff = y[2 + n + i]
        leff = y[2 + 2 * n + i]
        sag = y[2 + 3 * n + i]
        k = ti[i]
        lf = leff if use_leff else L
        nf = U[i, 0] + U[i, 1] * (1.0 / lf - 1.0)
        base = y[2 + 4 * n + k] * sag * feff / (U[i, 2] * nf)
        af = -math.expm1(-(base**nf)) if base > 0.0 else 0.0
        if continuous:
            excess = ueff - U[i, _U_THETA]
            if excess > 0.0:
                at[k] += ueff * excess / denominator * af
            h[3 * n + i] = excess
        else:
            at[k] += U[i, _U_PCSA] * af
            h[3 * n + i] = 1.0  # no such switch
        h[i] = u - U[i, _U_ON]
        h[n + i] = fint - feff
        h[2 * n + i] = feff - 0.1
    fpe2 = min(0.0, G[3] * (math.exp(G[4] * (L - G[5])) - 1.0))
    total = 0.0
    for k in range(nt):
        x = (L ** T[k, 3] - 1.0) / T[k, 4]
        flv = math.exp(-(abs(x) ** T[k, 5]))
        if V > 0.0:
            fvv = (T[k, 9] - (T[k, 6] + T[k, 7] * L + T[k, 8] * L * L) * V) / (T[k, 9] + V)
        else:
            fvv = (T[k, 10] - V) / (T[k, 10] + (T[k, 11] + T[k, 12] * L) * V)
        total += at[k] * (flv * fvv + fpe2)
    raw = G[0] * G[1] * _softplus((L / G[10] - G[2]) / G[1]) + G[9] * V + total
    h[4 * n] = V
    h[4 * n + 1] = -raw
    h[4 * n + 2] = G[5] - L
    h[4 * n + 3] = L - 1.0
    h[4 * n + 4] = u - ueff if continuous else 1.0
    if stopped:
        lt = (path - L * G[11]) / G[12]
        fse = G[6] * G[7] * _softplus((lt - G[8]) / G[7])
        h[4 * n + 5] = fse - max(raw, 0.0)
    else:
        h[4 * n + 5] = L - G[16]


@jit
def _event(t, y, stopped, sign, active, thresh, hbuf, U, ti, T, G, inp, at):
    """min over the active switches of sign * h + threshold (1 if none is active)."""
    _switches(t, y, stopped, hbuf, U, ti, T, G, inp, at)
    best = 1.0
    found = False
    for j in range(hbuf.shape[0]):
        if active[j]:
            v = sign[j] * hbuf[j] + thresh[j]
            if not found or v < best:
                best = v
                found = True
    return best


# ------------------------------------------------------------------------------------ linear algebra
@jit
def _lu_factor(a, piv):
    """In-place LU with partial pivoting (real or complex); returns False if singular."""
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > big:
                big = v
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            m = a[i, k]
            if m != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= m * a[k, j]
    return True


@jit
def _lu_solve(a, piv, b):
    """Solve in place (b overwritten) with the factors of :func:`_lu_factor`."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


@jit
def _global_index(a, n):
    """State index of the a-th global state: L, V, then the yield of each type."""
    return a if a < 2 else 2 + 4 * n + (a - 2)


@jit
def _arrow_factor(c, J, n, f):
    """Factor c I - J for the model's arrow structure: each unit's four states (F_int, F_eff, L_eff,
    sag at 2 + r n + i) depend on themselves and on the global states (L, V, the yields), never on
    another unit's, so c I - J = [[A, B], [C, E]] with A block diagonal (4 x 4 per unit); the factors
    are those of each block and of the Schur complement S = E - C A^-1 B (2 + n_types square), in
    O(n) instead of O(n^3). Entries of J between different units are ignored (they are exactly zero
    in a difference Jacobian of this vector field). Returns False if a block is singular."""
    lu4, piv4, X, S, pS, w = f
    g = S.shape[0]
    for a in range(g):
        ga = _global_index(a, n)
        for b in range(g):
            S[a, b] = -J[ga, _global_index(b, n)]
        S[a, a] += c
    for i in range(n):
        A = lu4[i]
        for r in range(4):
            for q in range(4):
                A[r, q] = -J[2 + r * n + i, 2 + q * n + i]
            A[r, r] += c
        if not _lu_factor(A, piv4[i]):
            return False
        for b in range(g):
            gb = _global_index(b, n)
            for r in range(4):
                w[r] = -J[2 + r * n + i, gb]
            _lu_solve(A, piv4[i], w)
            for r in range(4):
                X[i, r, b] = w[r]
        for a in range(g):
            ga = _global_index(a, n)
            for b in range(g):
                v = 0.0 * c
                for r in range(4):
                    v -= J[ga, 2 + r * n + i] * X[i, r, b]
                S[a, b] -= v
    return _lu_factor(S, pS)


@jit
def _arrow_solve(J, n, f, x):
    """Solve (c I - J) x_new = x in place with the factors of :func:`_arrow_factor`."""
    lu4, piv4, X, S, pS, w = f
    g = S.shape[0]
    for i in range(n):
        for r in range(4):
            w[r] = x[2 + r * n + i]
        _lu_solve(lu4[i], piv4[i], w)
        for r in range(4):
            x[2 + r * n + i] = w[r]
    for a in range(g):
        ga = _global_index(a, n)
        v = x[ga]
        for i in range(n):
            for r in range(4):
                v += J[ga, 2 + r * n + i] * x[2 + r * n + i]
        w[a] = v
    _lu_solve(S, pS, w)
    for a in range(g):
        x[_global_index(a, n)] = w[a]
    for i in range(n):
        for r in range(4):
            v = x[2 + r * n + i]
            for b in range(g):
                v -= X[i, r, b] * w[b]
            x[2 + r * n + i] = v


@jit
def _rms_scaled(v, y0, y1, rtol, atol):
    s = 0.0
    n = v.shape[0]
    for j in range(n):
        sc = atol + rtol * max(abs(y0[j]), abs(y1[j]))
        q = v[j] / sc
        s += q * q
    return math.sqrt(s / n)


# ------------------------------------------------------------------------------------ one segment
@jit
def _dense(Z, j, tau):
    """Component j of the collocation polynomial's increment Y(t0 + tau h) - y0 (stages Z)."""
    v = 0.0
    for m in range(3):
        v += Z[m, j] * (_P[m, 0] * tau + _P[m, 1] * tau * tau + _P[m, 2] * tau * tau * tau)
    return v


@jit
def _segment(t, t_end, y, h, rtol, atol, U, ti, T, G, BU, BG, inp, sign, active, thresh, J, fr, fc, st, Zp):
    """Integrate from t to t_end (or to the first event) with fixed branches; ``y`` is updated in place.

    ``st`` (persistent between calls): [h of the current LU factors (0: none), Jacobian valid (0/1),
    step of Zp (0: no extrapolation), steps, rhs evaluations, Jacobians, rejected steps (error or
    Newton), LU factorisations]. ``J``, the factors ``fr`` (real) and ``fc`` (complex) of
    :func:`_arrow_factor` and ``Zp`` (last step's stages) are kept for the next call; the caller
    invalidates them (st[0] = st[1] = st[2] = 0) when the branches change.
    Returns (status, t, proposed next step): status 0 = reached t_end, 1 = event, -1 = step size
    underflow, -2 = non-finite vector field.
    """
    n = y.shape[0]
    nt = T.shape[0]
    nu = U.shape[0]
    at = np.empty(nt)
    hbuf = np.empty(sign.shape[0])
    f0 = np.empty(n)
    fj = np.empty(n)
    yi = np.empty(n)
    ynew = np.empty(n)
    Z = np.zeros((3, n))
    W = np.zeros((3, n))
    F = np.empty((3, n))
    dW0 = np.empty(n)
    dWc = np.empty(n, dtype=np.complex128)
    err = np.empty(n)
    ze = np.empty(n)
    stopped = BG[4] != 0
    gamma = _LAM[0]
    alpha = _LAM[1]
    sigma = _LAM[2]
    newton_tol = max(10.0 * _EPS / rtol, min(0.03, math.sqrt(rtol)))
    _rhs(t, y, f0, U, ti, T, G, BU, BG, inp, at)
    st[4] += 1
    rejected = False
    fresh = False  # J was computed at the current (t, y)
    while t < t_end:
        if st[1] == 0.0:  # forward-difference Jacobian at (t, y)
            for j in range(n):
                yj = y[j]
                d = 1.49e-8 * max(abs(yj), 1e-3)
                y[j] = yj + d
                _rhs(t, y, fj, U, ti, T, G, BU, BG, inp, at)
                y[j] = yj
                for i in range(n):
                    J[i, j] = (fj[i] - f0[i]) / d
            st[4] += n
            st[5] += 1
            st[1] = 1.0
            st[0] = 0.0
            fresh = True
        if t_end - t <= 1e-15 * max(1.0, abs(t)):
            # a leftover below the time grid's resolution (an event within rounding of a knot): the state
            # moves by |V| 1e-15 over it, nothing to integrate
            return 0, t_end, h
        # equal steps to the segment's end (so that the LU factors stay valid from step to step)
        k = max(1, math.ceil((t_end - t) / h - 0.05))
        hs = (t_end - t) / k
        last = k == 1
        if hs < 1e-15 * max(1.0, abs(t)):
            return -1, t, hs
        if st[0] == 0.0 or abs(hs / st[0] - 1.0) > 1e-3:
            if not (
                _arrow_factor(gamma / hs, J, nu, fr)
                and _arrow_factor(complex(alpha / hs, sigma / hs), J, nu, fc)
            ):
                st[0] = 0.0
                h = 0.5 * hs
                continue
            st[0] = hs
            st[7] += 1
        # starting stages: the previous step's collocation polynomial extrapolated, else zero
        if st[2] > 0.0:
            hp = st[2]
            for i in range(3):
                tau = 1.0 + _C[i] * hs / hp
                for j in range(n):
                    Z[i, j] = _dense(Zp, j, tau) - Zp[2, j]
        else:
            for i in range(3):
                for j in range(n):
                    Z[i, j] = 0.0
        for i in range(3):
            for j in range(n):
                W[i, j] = _TI[i, 0] * Z[0, j] + _TI[i, 1] * Z[1, j] + _TI[i, 2] * Z[2, j]
        converged = False
        finite = True
        rate = -1.0
        norm_old = 0.0
        n_iter = 0
        for it in range(_MAXIT):
            n_iter = it + 1
            for i in range(3):
                for j in range(n):
                    yi[j] = y[j] + Z[i, j]
                _rhs(t + _C[i] * hs, yi, F[i], U, ti, T, G, BU, BG, inp, at)
            st[4] += 3
            for i in range(3):
                for j in range(n):
                    if not math.isfinite(F[i, j]):
                        finite = False
            if not finite:
                break
            s = 0.0
            for j in range(n):
                r0 = _TI[0, 0] * F[0, j] + _TI[0, 1] * F[1, j] + _TI[0, 2] * F[2, j] - gamma * W[0, j] / hs
                r1 = _TI[1, 0] * F[0, j] + _TI[1, 1] * F[1, j] + _TI[1, 2] * F[2, j]
                r1 -= (alpha * W[1, j] - sigma * W[2, j]) / hs
                r2 = _TI[2, 0] * F[0, j] + _TI[2, 1] * F[1, j] + _TI[2, 2] * F[2, j]
                r2 -= (sigma * W[1, j] + alpha * W[2, j]) / hs
                dW0[j] = r0
                dWc[j] = complex(r1, r2)
            _arrow_solve(J, nu, fr, dW0)
            _arrow_solve(J, nu, fc, dWc)
            for j in range(n):
                sc = atol + rtol * abs(y[j])
                a0 = dW0[j] / sc
                a1 = dWc[j].real / sc
                a2 = dWc[j].imag / sc
                s += a0 * a0 + a1 * a1 + a2 * a2
                W[0, j] += dW0[j]
                W[1, j] += dWc[j].real
                W[2, j] += dWc[j].imag
            norm = math.sqrt(s / (3 * n))
            for i in range(3):
                for j in range(n):
                    Z[i, j] = _T[i, 0] * W[0, j] + _T[i, 1] * W[1, j] + _T[i, 2] * W[2, j]
            if it > 0:
                rate = norm / norm_old
                if rate >= 1.0 or rate ** (_MAXIT - it) / (1.0 - rate) * norm > newton_tol:
                    break
            if norm == 0.0 or (rate > 0.0 and rate / (1.0 - rate) * norm < newton_tol):
                converged = True
                break
            norm_old = norm
        if not converged:
            st[2] = 0.0
            st[6] += 1
            if not fresh:  # a stale Jacobian first
                st[1] = 0.0
            else:
                h = 0.5 * hs
                st[0] = 0.0
            rejected = True
            continue
        for j in range(n):
            ynew[j] = y[j] + Z[2, j]
            ze[j] = (_E[0] * Z[0, j] + _E[1] * Z[1, j] + _E[2] * Z[2, j]) / hs
            err[j] = f0[j] + ze[j]
        _arrow_solve(J, nu, fr, err)
        en = _rms_scaled(err, y, ynew, rtol, atol)
        if en > 1.0 and rejected:  # a second, better filtered estimate after a rejection (as scipy's)
            for j in range(n):
                yi[j] = y[j] + err[j]
            _rhs(t, yi, fj, U, ti, T, G, BU, BG, inp, at)
            st[4] += 1
            for j in range(n):
                err[j] = fj[j] + ze[j]
            _arrow_solve(J, nu, fr, err)
            en = _rms_scaled(err, y, ynew, rtol, atol)
        if not math.isfinite(en):
            return -2, t, hs
        safety = 0.9 * (2 * _MAXIT + 1) / (2 * _MAXIT + n_iter)
        factor = 10.0 if en == 0.0 else min(10.0, safety * en**-0.25)
        if en > 1.0:
            h = hs * max(0.2, factor)
            rejected = True
            st[2] = 0.0
            st[6] += 1
            if not fresh:
                st[1] = 0.0
            continue
        # accepted: the first switch met at a collocation point or the step's end ends the segment
        st[3] += 1
        tau_lo = 0.0
        tau_hi = -1.0
        for i in range(3):
            if i < 2:
                for j in range(n):
                    yi[j] = y[j] + Z[i, j]
                g = _event(t + _C[i] * hs, yi, stopped, sign, active, thresh, hbuf, U, ti, T, G, inp, at)
            else:
                t_i = t_end if last else t + hs
                g = _event(t_i, ynew, stopped, sign, active, thresh, hbuf, U, ti, T, G, inp, at)
            if g <= 0.0:
                tau_hi = _C[i]
                break
            tau_lo = _C[i]
        if tau_hi > 0.0:
            for _ in range(80):
                if t + tau_hi * hs <= t + tau_lo * hs or tau_hi - tau_lo <= 1e-16:
                    break
                mid = 0.5 * (tau_lo + tau_hi)
                for j in range(n):
                    yi[j] = y[j] + _dense(Z, j, mid)
                g = _event(t + mid * hs, yi, stopped, sign, active, thresh, hbuf, U, ti, T, G, inp, at)
                if g <= 0.0:
                    tau_hi = mid
                else:
                    tau_lo = mid
            if tau_hi >= 1.0:
                for j in range(n):
                    y[j] = ynew[j]
                t_out = t_end if last else t + hs
            else:
                for j in range(n):
                    y[j] = y[j] + _dense(Z, j, tau_hi)
                t_out = t + tau_hi * hs
            st[2] = 0.0
            return 1, t_out, hs * max(0.2, factor)
        for i in range(3):
            for j in range(n):
                Zp[i, j] = Z[i, j]
        st[2] = hs
        for j in range(n):
            y[j] = ynew[j]
        t = t_end if last else t + hs
        _rhs(t, y, f0, U, ti, T, G, BU, BG, inp, at)
        st[4] += 1
        rejected = False
        fresh = False
        if rate > 0.1:
            st[1] = 0.0
        if not (1.0 <= factor <= 1.2 and st[1] != 0.0):
            h = hs * max(0.2, factor)
        if last:
            return 0, t, h
    return 0, t, h


# ------------------------------------------------------------------------------------ driver
def _tables(p: BlockParameters):
    if p.recruitment_mode not in ("natural", "natural_no_leff", "natural_continuous", "fes"):
        raise ValueError(f"the Radau reference does not cover recruitment mode {p.recruitment_mode!r}")
    tp = {k: np.asarray(v, dtype=float) for k, v in p.types.items()}
    ti = np.asarray(p.units["unit_type_index"], dtype=np.int64)
    n = ti.shape[0]
    fes = p.recruitment_mode == "fes"
    theta = np.asarray(p.units["unit_threshold"], dtype=float)
    U = np.empty((n, 18))
    for col, key in enumerate(_U_TYPE_KEYS):
        U[:, col] = tp[key][ti]
    U[:, _U_PCSA] = np.asarray(p.units["unit_pcsa_fraction"], dtype=float)
    U[:, _U_THETA] = theta
    U[:, _U_ON] = theta if fes else np.maximum(theta, RECRUITMENT_FLOOR)
    U[:, _U_SAG_ON] = (tp["as1"] != tp["as2"])[ti]
    T = np.empty((p.n_types, 14))
    for col, key in enumerate(_T_KEYS):
        T[:, col] = tp[key]
    T[:, _T_YIELD_ON] = tp["cy"] != 0.0
    g = p.globals
    use_leff = p.recruitment_mode in ("natural", "fes")
    G = np.array(
        [
            g["c1"],
            g["k1"],
            g["lr1"],
            g["c2"],
            g["k2"],
            g["lr2"],
            g["ct"],
            g["kt"],
            g["lrt"],
            g["viscosity_f0_s_per_l0"],
            p.fascicle_lmax_l0,
            p.l0_m,
            p.l0t_m,
            p.f0_n / (p.moving_mass_kg * p.l0_m),
            float(use_leff),
            float(fes),
            FASCICLE_LENGTH_MIN_L0,
            float(p.recruitment_mode == "natural_continuous"),
            TAU_UEFF_RISE_S,
            TAU_UEFF_FALL_S,
        ]
    )
    return U, ti, T, G, use_leff


def reference_simulate_sampled(
    params: BlockParameters,
    times_s,
    activation,
    path_length_m,
    stimulus_pps=None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    initial_length_l0_value: float | None = None,
    budget_s: float = math.inf,
    statistics: dict | None = None,
) -> ReferenceResult:
    """Integrate one block with the compiled Radau IIA and return the traces at ``times_s``.

    Parameters
    ----------
    params : BlockParameters
        Any recruitment mode ("natural", "natural_no_leff", "natural_continuous", "fes").
    times_s : array
        Strictly increasing sample times (s); the first is the start (initial state of decisions item 9).
    activation, path_length_m, stimulus_pps : array
        Input samples at ``times_s`` (activation 0..1, path in m, stimulus in pps; None = 0), linearly
        interpolated in between (``numpy.interp``); every sample time is a knot.
    rtol, atol : float
        Radau tolerances (scaled RMS norm of the local error estimate, the Newton test at
        max(10 eps / rtol, min(0.03, rtol^0.5)) of it).
    initial_length_l0_value : float, optional
        Initial fascicle length (L0) instead of the equilibrium of ``params.initial_length_method`` on
        the first path sample (a perturbed start for conditioning studies).
    budget_s : float
        Wall-time budget, checked between segments (one segment at most overruns it); over it,
        :class:`ReferenceBudgetError` is raised.
    statistics : dict, optional
        Filled with the solver's counts: steps, rejected steps, Jacobians, LU factorisations,
        right-hand-side evaluations, segments.
    """
    start = time.perf_counter()
    times = np.asarray(times_s, dtype=float)
    m = times.shape[0]
    act = np.asarray(activation, dtype=float)
    path = np.asarray(path_length_m, dtype=float)
    stim = np.zeros(m) if stimulus_pps is None else np.asarray(stimulus_pps, dtype=float)
    if m < 2 or np.any(np.diff(times) <= 0.0):
        raise ValueError("times_s must hold at least two strictly increasing sample times")
    for name, arr in (("activation", act), ("path_length_m", path), ("stimulus_pps", stim)):
        if arr.shape != times.shape or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite samples at times_s ({m} values)")
    if np.any(act < 0.0) or np.any(act > 1.0):
        raise ValueError("activation must lie in [0, 1] (the reference does not clip it as the kernel does)")
    if np.any(stim < 0.0):
        raise ValueError("stimulus_pps must be >= 0")
    if params.recruitment_mode == "fes" and stimulus_pps is None:
        raise ValueError("recruitment mode 'fes' needs stimulus_pps")
    if initial_length_l0_value is not None and not (
        math.isfinite(initial_length_l0_value) and initial_length_l0_value >= FASCICLE_LENGTH_MIN_L0
    ):
        raise ValueError(f"initial_length_l0_value must be finite and >= {FASCICLE_LENGTH_MIN_L0} L0")
    U, ti, T, G, use_leff = _tables(params)
    n = U.shape[0]
    nt = T.shape[0]
    continuous = params.recruitment_mode == "natural_continuous"
    n_state = 2 + 4 * n + nt + (1 if continuous else 0)  # U_eff(0) = 0 (spec 6)
    n_sw = 4 * n + 6
    y = np.zeros(n_state)
    if initial_length_l0_value is None:
        y[0] = initial_length_l0(
            params.initial_length_method,
            float(path[0]),
            params.l0_m,
            params.l0t_m,
            params.fascicle_lmax_l0,
            params.globals,
        )
    else:
        y[0] = float(initial_length_l0_value)
    y[2 + 2 * n : 2 + 3 * n] = 1.0 if use_leff else y[0]
    sag_on = U[:, _U_SAG_ON] != 0.0
    y[2 + 3 * n : 2 + 4 * n] = np.where(sag_on, U[:, 8], 1.0)
    y[2 + 4 * n : 2 + 4 * n + nt] = 1.0
    out_y = np.full((m, n_state), np.nan)
    out_y[0] = y
    tol_switch = 1e-11
    J = np.zeros((n_state, n_state))
    g = n_state - 4 * n  # the arrow's global states: L, V, the yields (and U_eff)
    fr = (
        np.zeros((n, 4, 4)),
        np.zeros((n, 4), dtype=np.int64),
        np.zeros((n, 4, g)),
        np.zeros((g, g)),
        np.zeros(g, dtype=np.int64),
        np.zeros(max(4, g)),
    )
    fc = (
        np.zeros((n, 4, 4), dtype=np.complex128),
        np.zeros((n, 4), dtype=np.int64),
        np.zeros((n, 4, g), dtype=np.complex128),
        np.zeros((g, g), dtype=np.complex128),
        np.zeros(g, dtype=np.int64),
        np.zeros(max(4, g), dtype=np.complex128),
    )
    Zp = np.zeros((3, n_state))
    st = np.zeros(8)
    hbuf = np.empty(n_sw)
    hahead = np.empty(n_sw)
    at = np.empty(nt)
    dy = np.empty(n_state)
    BU = np.zeros((4, n), dtype=np.int8)
    BG = np.zeros(6, dtype=np.int8)
    last_key = None
    h_step = min(1e-4, float(times[1] - times[0]))
    stopped = False
    segments = 0
    t = float(times[0])
    inp = np.zeros(7)
    for j in range(m - 1):
        ta, tb = float(times[j]), float(times[j + 1])
        inp[:] = (
            ta,
            act[j],
            (act[j + 1] - act[j]) / (tb - ta),
            path[j],
            (path[j + 1] - path[j]) / (tb - ta),
            stim[j],
            (stim[j + 1] - stim[j]) / (tb - ta),
        )
        stalls = 0
        while t < tb:
            if time.perf_counter() - start > budget_s:
                raise ReferenceBudgetError(
                    f"reference wall-time budget of {budget_s:g} s exceeded at t = {t:.6g} s"
                )
            _switches(t, y, stopped, hbuf, U, ti, T, G, inp, at)
            h = hbuf.copy()
            near = np.abs(h) < 100.0 * tol_switch
            if np.any(near):
                _set_branches(BU, BG, h, n, stopped)
                delta = 1e-9
                _rhs(t, y, dy, U, ti, T, G, BU, BG, inp, at)
                _switches(t + delta, y + delta * dy, stopped, hahead, U, ti, T, G, inp, at)
                h = np.where(near & (hahead != 0.0), hahead, h)
            _set_branches(BU, BG, h, n, stopped)
            active = np.ones(n_sw, dtype=np.bool_)
            fint, feff = y[2 : 2 + n], y[2 + n : 2 + 2 * n]
            u_now = inp[1] + inp[2] * (t - ta)
            at_rest = (fint == 0.0) & (feff == 0.0) & (u_now < U[:, _U_ON])
            active[n : 2 * n] = ~at_rest
            active[2 * n : 3 * n] = sag_on
            active[3 * n : 4 * n] = continuous
            active[4 * n + 4] = continuous
            if stopped:
                active[4 * n : 4 * n + 4] = False
            sign = np.where(
                np.concatenate([BU.ravel() != 0, BG[:4] != 0, [BG[5] != 0, not stopped]]), 1.0, -1.0
            )
            end = tb
            if stalls > 3:  # a zero-length segment repeated: the stuck switches leave the event briefly
                active &= ~near
                end = min(tb, t + 1e-9)
            threshold = tol_switch + np.maximum(0.0, -(sign * hbuf))
            key = (BU.tobytes(), BG.tobytes())
            if key != last_key:
                st[0] = st[1] = st[2] = 0.0
                last_key = key
            status, t_new, h_step = _segment(
                t,
                end,
                y,
                h_step,
                rtol,
                atol,
                U,
                ti,
                T,
                G,
                BU,
                BG,
                inp,
                sign,
                active,
                threshold,
                J,
                fr,
                fc,
                st,
                Zp,
            )
            if status < 0:
                what = "step size underflow" if status == -1 else "non-finite vector field"
                raise RuntimeError(f"Radau reference failed at t = {t_new}: {what}")
            segments += 1
            stalls = stalls + 1 if t_new - t < 1e-13 else 0
            t = float(t_new)
            if stopped:
                _switches(t, y, True, hbuf, U, ti, T, G, inp, at)
                if hbuf[-1] > 0.0:  # released: G > 0 moves it off the stop
                    stopped = False
                    last_key = None
            elif y[0] <= FASCICLE_LENGTH_MIN_L0 and y[1] < 0.0:  # reaches the stop: inelastic (V = 0)
                y[0] = FASCICLE_LENGTH_MIN_L0
                y[1] = 0.0
                _switches(t, y, True, hbuf, U, ti, T, G, inp, at)
                stopped = not hbuf[-1] > 0.0
                stalls = 0
                last_key = None
            if stalls > 10:
                raise RuntimeError(f"Radau reference stalls at a switch at t = {t}")
        out_y[j + 1] = y
    if statistics is not None:
        statistics.update(
            steps=int(st[3]),
            rejected=int(st[6]),
            jacobians=int(st[5]),
            factorisations=int(st[7]),
            rhs=int(st[4]),
            segments=segments,
        )
    g = params.globals
    lt = (path - out_y[:, 0] * params.l0_m) / params.l0t_m
    force_f0 = g["ct"] * g["kt"] * np.logaddexp(0.0, (lt - g["lrt"]) / g["kt"])
    return ReferenceResult(
        time_s=times,
        force_n=force_f0 * params.f0_n,
        force_f0=force_f0,
        fascicle_length_l0=out_y[:, 0],
        fascicle_velocity_l0_per_s=out_y[:, 1],
        n_segments=segments,
        n_rhs=int(st[4]),
    )


def _set_branches(BU, BG, h, n, stopped) -> None:
    BU[0] = h[:n] >= 0.0
    BU[1] = h[n : 2 * n] >= 0.0
    BU[2] = h[2 * n : 3 * n] >= 0.0
    BU[3] = h[3 * n : 4 * n] > 0.0
    BG[0] = h[4 * n] > 0.0
    BG[1] = h[4 * n + 1] > 0.0
    BG[2] = h[4 * n + 2] > 0.0
    BG[3] = h[4 * n + 3] > 0.0
    BG[4] = stopped
    BG[5] = h[4 * n + 4] >= 0.0
