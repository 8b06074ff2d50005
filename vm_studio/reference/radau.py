"""Tight-tolerance reference integration of one musculotendon block with scipy's Radau IIA (order 5).

Decisions item 8: the right-hand side switches (recruitment, rise/fall branch, sag threshold, FV
branch, F_CE clipping, FPE2 onset, the |L^beta - 1| kink of FL), so a naive stiff solve is inaccurate.
Here the integration is cut at every input knot, every branch is held fixed inside a segment, and a
terminal event (the smallest signed distance to any switch) ends the segment where one would flip;
the branches are then re-selected - for a switch sitting at zero, by a look-ahead along the vector
field - and integration restarts. Each switch's event threshold is offset so that the event function is
positive at a segment's start (a switch that the look-ahead put on the branch it is about to enter
would otherwise hold the minimum below zero, and scipy, which sees only sign changes, would miss every
other switch of the segment). The Jacobian is exact to rounding: complex-step differentiation of the
same right-hand side written with analytic functions (the branches being fixed).

The fascicle's hard stop of the kernel (ranges.FASCICLE_LENGTH_MIN_L0) is a switch too: a fascicle
that reaches it while shortening stops there (V = 0, an inelastic stop, as the kernel's
_stop_fascicle), stays there (L and V frozen, the units still evolving at the stop's length) while the
net force G = FSE - FCE presses it against the stop, and is released when G turns positive.

Supported recruitment modes: "natural", "natural_no_leff" and "fes" (the unit-based modes; the
natural-continuous mode is not covered). Equations: spec 1.1-1.2, 4.4-4.5, 5.3-5.4, 6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from vm_studio.core import BlockParameters
from vm_studio.core.elements import RECRUITMENT_FLOOR
from vm_studio.core.initial import initial_length_l0
from vm_studio.core.ranges import FASCICLE_LENGTH_MIN_L0

__all__ = ["ReferenceResult", "reference_simulate"]

_COMPLEX_STEP = 1e-30


def _softplus(z):
    with np.errstate(over="ignore", invalid="ignore"):
        return np.where(np.real(z) > 0.0, z + np.log1p(np.exp(-z)), np.log1p(np.exp(z)))


@dataclass
class ReferenceResult:
    """Reference traces at the requested times, plus solver statistics."""

    time_s: np.ndarray
    force_n: np.ndarray
    force_f0: np.ndarray
    fascicle_length_l0: np.ndarray
    fascicle_velocity_l0_per_s: np.ndarray
    n_segments: int
    n_rhs: int


class _Model:
    def __init__(self, p: BlockParameters, activation, path_length_m, stimulus_pps):
        if p.recruitment_mode not in ("natural", "natural_no_leff", "fes"):
            raise ValueError(f"the Radau reference does not cover recruitment mode {p.recruitment_mode!r}")
        self.p = p
        self.u = activation
        self.path = path_length_m
        self.stim = stimulus_pps
        self.mode = p.recruitment_mode
        self.use_leff = self.mode in ("natural", "fes")
        n = p.n_units
        self.n = n
        self.nt = p.n_types
        ti = p.units["unit_type_index"]
        self.ti = ti
        tp = p.types
        self.tu = {k: np.asarray(v)[ti][:, None] for k, v in tp.items()}  # per-unit copies of type arrays
        self.tt = {k: np.asarray(v)[:, None] for k, v in tp.items()}
        self.pcsa = p.units["unit_pcsa_fraction"][:, None]
        self.theta = p.units["unit_threshold"]
        self.on = self.theta if self.mode == "fes" else np.maximum(self.theta, RECRUITMENT_FLOOR)
        self.sag_on = (tp["as1"] != tp["as2"])[ti]
        self.yield_on = tp["cy"] != 0.0
        g = p.globals
        self.g = g
        self.k = p.f0_n / (p.moving_mass_kg * p.l0_m)
        self.n_state = 2 + 4 * n + self.nt
        self.n_rhs = 0
        # sum over units of a type: matrix (nt, n)
        self.type_sum = np.zeros((self.nt, n))
        self.type_sum[ti, np.arange(n)] = 1.0

    # slices
    def split(self, y):
        n = self.n
        return (
            y[0],
            y[1],
            y[2 : 2 + n],
            y[2 + n : 2 + 2 * n],
            y[2 + 2 * n : 2 + 3 * n],
            y[2 + 3 * n : 2 + 4 * n],
            y[2 + 4 * n :],
        )

    def fenv(self, t, recruited):
        u = self.u(t)
        if self.mode == "fes":
            value = self.stim(t) / self.tu["f_half_pps"][:, 0]
        else:
            th = self.theta
            value = self.tu["fmin_f05"][:, 0] + (self.tu["fmax_f05"][:, 0] - self.tu["fmin_f05"][:, 0]) * (
                u - th
            ) / (1.0 - th)
        del u
        return np.where(recruited, value, 0.0)

    def rhs(self, t, y, br):
        """Vector field with fixed branches; y may be (n_state,) or (n_state, k), real or complex."""
        self.n_rhs += 1
        y2 = y if y.ndim == 2 else y[:, None]
        L, V, fint, feff, leff, sag, yy = self.split(y2)
        tu = self.tu
        fenv = self.fenv(t, br["recruited"])[:, None]
        lf = leff if self.use_leff else L[None, :]
        nf = tu["nf0"] + tu["nf1"] * (1.0 / lf - 1.0)
        yu = yy[self.ti]
        base = yu * sag * feff / (tu["af"] * nf)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(
                np.real(base) > 0.0, np.exp(nf * np.log(np.where(np.real(base) > 0.0, base, 1.0))), 0.0
            )
        e = np.exp(-z)
        af = 1.0 - e
        rise = br["rise"][:, None]
        tf = np.where(rise, tu["tf1_s"] * L * L + tu["tf2_s"] * fenv, (tu["tf3_s"] + tu["tf4_s"] * af) / L)
        dfint = (fenv - fint) / tf
        dfeff = (fint - feff) / tf
        dleff = (L - leff) ** 3 / (tu["tl_s"] * e) if self.use_leff else 0.0 * leff
        target_s = np.where(br["sag_hi"][:, None], tu["as2"], tu["as1"])
        dsag = np.where(self.sag_on[:, None], (target_s - sag) / tu["ts_s"], 0.0 * sag)
        tt = self.tt
        sv = 1.0 if br["v_pos"] else -1.0
        ytarget = 1.0 - tt["cy"] * (1.0 - np.exp(-(sv * V) / tt["vy_l0_per_s"]))
        dy = np.where(self.yield_on[:, None], (ytarget - yy) / tt["ty_s"], 0.0 * yy)
        # muscle force (spec 1.2)
        g = self.g
        p = self.p
        x = (L ** tt["beta"] - 1.0) / tt["omega"]
        sx = 1.0 if br["l_long"] else -1.0
        with np.errstate(invalid="ignore", divide="ignore"):
            ax = sx * x
            flv = np.where(
                np.real(ax) > 0.0,
                np.exp(-(np.where(np.real(ax) > 0.0, ax, 1.0) ** tt["rho"])),
                1.0 + 0.0 * ax,
            )
        if br["v_pos"]:
            a = tt["av0"] + tt["av1"] * L + tt["av2"] * L * L
            fvv = (tt["bv_l0_per_s"] - a * V) / (tt["bv_l0_per_s"] + V)
        else:
            fvv = (tt["vmax_l0_per_s"] - V) / (tt["vmax_l0_per_s"] + (tt["cv0"] + tt["cv1"] * L) * V)
        fpe2 = g["c2"] * (np.exp(g["k2"] * (L - g["lr2"])) - 1.0) if br["fpe2_on"] else 0.0 * L
        fpe1 = (
            g["c1"] * g["k1"] * _softplus((L / p.fascicle_lmax_l0 - g["lr1"]) / g["k1"])
            + g["viscosity_f0_s_per_l0"] * V
        )
        a_t = self.type_sum @ (self.pcsa * af)
        raw = fpe1 + np.sum(a_t * (flv * fvv + fpe2), axis=0)
        fce = 0.0 * raw if br["clip"] else raw
        lt = (self.path(t) - L * p.l0_m) / p.l0t_m
        fse = g["ct"] * g["kt"] * _softplus((lt - g["lrt"]) / g["kt"])
        dv = self.k * (fse - fce)
        if br["stopped"]:  # pressed against the fascicle's stop: L and V frozen (V = 0 there)
            out = np.concatenate([0.0 * V[None, :], 0.0 * dv[None, :], dfint, dfeff, dleff, dsag, dy], axis=0)
            return out if y.ndim == 2 else out[:, 0]
        out = np.concatenate([V[None, :], dv[None, :], dfint, dfeff, dleff, dsag, dy], axis=0)
        return out if y.ndim == 2 else out[:, 0]

    def jac(self, t, y, br):
        n = y.shape[0]
        yc = y[:, None] + 1j * _COMPLEX_STEP * np.eye(n)
        return np.imag(self.rhs(t, yc, br)) / _COMPLEX_STEP

    def raw_switches(self, t, y, stopped=False):
        """Signed distances to every switch (positive = the 'upper' branch). The last one is the
        fascicle's stop: the distance L - FASCICLE_LENGTH_MIN_L0 while free; while ``stopped``, the net
        force G = FSE - FCE (F0) that would move the fascicle off the stop (positive: released)."""
        L, V, fint, feff, leff, sag, yy = self.split(y)
        p = self.p
        fenv = self.fenv(t, self.u(t) >= self.on)
        lf = leff if self.use_leff else L
        nf = self.tu["nf0"][:, 0] + self.tu["nf1"][:, 0] * (1.0 / lf - 1.0)
        base = yy[self.ti] * sag * feff / (self.tu["af"][:, 0] * nf)
        af = -np.expm1(-(np.where(base > 0, base, 0.0) ** nf))
        a_t = self.type_sum @ (self.pcsa[:, 0] * af)
        g = self.g
        x = (L ** self.tt["beta"][:, 0] - 1.0) / self.tt["omega"][:, 0]
        flv = np.exp(-(np.abs(x) ** self.tt["rho"][:, 0]))
        tt = {k: v[:, 0] for k, v in self.tt.items()}
        if V > 0:
            fvv = (tt["bv_l0_per_s"] - (tt["av0"] + tt["av1"] * L + tt["av2"] * L * L) * V) / (
                tt["bv_l0_per_s"] + V
            )
        else:
            fvv = (tt["vmax_l0_per_s"] - V) / (tt["vmax_l0_per_s"] + (tt["cv0"] + tt["cv1"] * L) * V)
        fpe2 = min(0.0, g["c2"] * (np.exp(g["k2"] * (L - g["lr2"])) - 1.0))
        fpe1 = (
            g["c1"] * g["k1"] * np.logaddexp(0.0, (L / p.fascicle_lmax_l0 - g["lr1"]) / g["k1"])
            + g["viscosity_f0_s_per_l0"] * V
        )
        raw = fpe1 + np.sum(a_t * (flv * fvv + fpe2))
        del fenv
        if stopped:
            lt = (self.path(t) - L * p.l0_m) / p.l0t_m
            fse = g["ct"] * g["kt"] * np.logaddexp(0.0, (lt - g["lrt"]) / g["kt"])
            free = fse - max(raw, 0.0)
        else:
            free = L - FASCICLE_LENGTH_MIN_L0
        return np.concatenate(
            [
                self.u(t) - self.on,  # recruited
                fint - feff,  # rising
                feff - 0.1,  # sag high
                [V, -raw, g["lr2"] - L, L - 1.0, free],  # v_pos, clip, fpe2_on, l_long, free
            ]
        )

    def branches_from(self, h):
        n = self.n
        return {
            "recruited": h[:n] >= 0.0,
            "rise": h[n : 2 * n] >= 0.0,
            "sag_hi": h[2 * n : 3 * n] >= 0.0,
            "v_pos": bool(h[3 * n] > 0.0),
            "clip": bool(h[3 * n + 1] > 0.0),
            "fpe2_on": bool(h[3 * n + 2] > 0.0),
            "l_long": bool(h[3 * n + 3] > 0.0),
            "stopped": not bool(h[3 * n + 4] > 0.0),
        }

    def mask(self, y, t, stopped=False):
        n = self.n
        _L, _V, fint, feff, _leff, _sag, _yy = self.split(y)
        m = np.ones(3 * n + 5, dtype=bool)
        at_rest = (fint == 0.0) & (feff == 0.0) & (self.u(t) < self.on)
        m[n : 2 * n] = ~at_rest
        m[2 * n : 3 * n] = self.sag_on
        if stopped:  # V = 0 and L frozen: only the release switch stands for the mechanics
            m[3 * n : 3 * n + 4] = False
        return m


def reference_simulate(
    params: BlockParameters,
    times_s,
    activation,
    path_length_m,
    stimulus_pps=None,
    knots_s=(),
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> ReferenceResult:
    """Integrate one block with Radau (rtol 1e-10 by default) and return the traces at ``times_s``.

    Parameters
    ----------
    params : BlockParameters
    times_s : array
        Output times (s), increasing; the first is the start time (initial state of decisions item 9).
    activation, path_length_m, stimulus_pps : callable
        Inputs as functions of time (activation 0..1, path in m, stimulus in pps).
    knots_s : sequence of float
        Times where an input has a kink or jump; the integration is cut there.
    """
    times = np.asarray(times_s, dtype=float)
    stim = stimulus_pps if stimulus_pps is not None else (lambda t: 0.0)
    model = _Model(params, activation, path_length_m, stim)
    n = model.n
    y = np.zeros(model.n_state)
    t0 = float(times[0])
    y[0] = initial_length_l0(
        params.initial_length_method,
        path_length_m(t0),
        params.l0_m,
        params.l0t_m,
        params.fascicle_lmax_l0,
        params.globals,
    )
    y[2 + 2 * n : 2 + 3 * n] = 1.0 if model.use_leff else y[0]
    tp = params.types
    y[2 + 3 * n : 2 + 4 * n] = np.where(model.sag_on, tp["as1"][model.ti], 1.0)
    y[2 + 4 * n :] = 1.0
    t_end = float(times[-1])
    cuts = sorted({float(k) for k in knots_s if t0 < k < t_end} | {t_end})
    out_y = np.full((times.shape[0], model.n_state), np.nan)
    out_y[0] = y
    t = t0
    segments = 0
    # An event fires when a signed distance reaches -tol_switch (not 0): a switch that was just
    # crossed starts a segment at +-rounding, and must not mask the other switches (scipy detects
    # only sign changes of the single min-function). The branch is wrong for |h| < 1e-11 at most.
    tol_switch = 1e-11
    atol_vec = np.full(model.n_state, atol)
    stopped = False  # pressed against the fascicle's stop (FASCICLE_LENGTH_MIN_L0)
    for cut in cuts:
        stalls = 0
        while t < cut:
            h = model.raw_switches(t, y, stopped)
            br = model.branches_from(h)
            near = np.abs(h) < 100.0 * tol_switch
            if np.any(near):
                delta = 1e-9
                br["stopped"] = stopped
                h_ahead = model.raw_switches(t + delta, y + delta * model.rhs(t, y, br), stopped)
                choose = np.where(near & (h_ahead != 0.0), h_ahead, h)
                br = model.branches_from(choose)
            br["stopped"] = stopped  # the stop's branch changes only at its events, below
            active = model.mask(y, t, stopped)
            sign = np.where(
                np.concatenate(
                    [
                        br["recruited"],
                        br["rise"],
                        br["sag_hi"],
                        [br["v_pos"], br["clip"], br["fpe2_on"], br["l_long"], not stopped],
                    ]
                ),
                1.0,
                -1.0,
            )
            end = cut
            if stalls > 3:  # a zero-length segment repeated: the stuck switches leave the event briefly
                active &= ~near
                end = min(cut, t + 1e-9)
            # Each switch fires when sign h falls tol_switch below its value at the segment's start or
            # below 0, whichever is lower, so that the event function starts positive.
            threshold = tol_switch + np.maximum(0.0, -(sign * h))

            def event(tt, yy, sign=sign, active=active, threshold=threshold, stopped=stopped):
                hv = model.raw_switches(tt, yy, stopped)
                return float(np.min((sign * hv + threshold)[active])) if np.any(active) else 1.0

            event.terminal = True
            event.direction = -1.0
            sel = (times > t) & (times <= end)
            sol = solve_ivp(
                lambda tt, yy, br=br: model.rhs(tt, yy, br),
                (t, end),
                y,
                method="Radau",
                rtol=rtol,
                atol=atol_vec,
                jac=lambda tt, yy, br=br: model.jac(tt, yy, br),
                events=[event],
                dense_output=True,
            )
            if sol.status < 0:
                raise RuntimeError(f"Radau reference failed at t = {t}: {sol.message}")
            segments += 1
            t_new = float(sol.t[-1])
            idx = np.nonzero(sel & (times <= t_new))[0]
            if idx.size:
                out_y[idx] = sol.sol(times[idx]).T
            stalls = stalls + 1 if t_new - t < 1e-13 else 0
            t, y = t_new, sol.y[:, -1].copy()
            if stopped:
                if model.raw_switches(t, y, True)[-1] > 0.0:  # released: G > 0 moves it off the stop
                    stopped = False
            elif y[0] <= FASCICLE_LENGTH_MIN_L0 and y[1] < 0.0:  # reaches the stop: inelastic (V = 0)
                y[0] = FASCICLE_LENGTH_MIN_L0
                y[1] = 0.0
                stopped = not model.raw_switches(t, y, True)[-1] > 0.0
                stalls = 0
            if stalls > 10:
                raise RuntimeError(f"Radau reference stalls at a switch at t = {t}")
    length = out_y[:, 0]
    path = np.array([path_length_m(tt) for tt in times])
    g = params.globals
    lt = (path - length * params.l0_m) / params.l0t_m
    force_f0 = g["ct"] * g["kt"] * np.logaddexp(0.0, (lt - g["lrt"]) / g["kt"])
    return ReferenceResult(
        time_s=times,
        force_n=force_f0 * params.f0_n,
        force_f0=force_f0,
        fascicle_length_l0=length,
        fascicle_velocity_l0_per_s=out_y[:, 1],
        n_segments=segments,
        n_rhs=model.n_rhs,
    )
