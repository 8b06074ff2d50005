"""Steady isometric force of the 60/40 muscle in every recruitment mode, against the closed-form
steady state of the equations (spec 1.1-1.2, 4.4, 4.5, 6).

Held at a constant path with constant inputs for 3 s, the states settle (sag to aS2, yield to 1,
f_eff to f_env, U_eff to U), the fascicle stops (V -> 0) and the tendon force equals the CE force. L_eff
approaches L only algebraically (its rate is cubic in the gap, spec 1.1 item 7), so the expected force
uses each unit's final L_eff from the block's internals; everything else (f_env from the recruitment rules,
sag, yield, Af, FL, FPE1/FPE2, the type weights) is computed here from the equations.
"""

import numpy as np
import pytest

from vm_studio.core import MuscleBlock
from vm_studio.core import curves as c
from vm_studio.reference.fixtures import mixed_muscle

PATH_M = 0.305  # fascicle near L0 for the spec 8.1 first-row muscle


def _unit_af(p, k, f_env, l_eff, yield_=1.0):
    """Steady Af of unit k (sag at aS2 when f_eff >= 0.1)."""
    t = p.types
    i = p.units["unit_type_index"][k]
    sag = t["as2"][i] if f_env >= 0.1 else t["as1"][i]
    return c.af(f_env, l_eff, t["af"][i], t["nf0"][i], t["nf1"][i], yield_, sag)


def _active_term(p, i, length_l0, velocity_l0_per_s):
    """FL FV + FPE2 of type i (spec 1.2)."""
    g, t = p.globals, p.types
    fpe2 = c.fpe2(length_l0, g["c2"], g["k2"], g["lr2"])
    fl = c.fl(length_l0, t["omega"][i], t["beta"][i], t["rho"][i])
    fv = c.fv(
        velocity_l0_per_s,
        length_l0,
        *(t[key][i] for key in ("vmax_l0_per_s", "cv0", "cv1", "av0", "av1", "av2", "bv_l0_per_s")),
    )
    return fl * fv + fpe2


def _settle(p, activation, scheme, stimulus_pps=None):
    t = np.arange(3001) * 1e-3
    r = MuscleBlock(p, scheme=scheme).simulate(t, activation, PATH_M, stimulus_pps, internals=True)
    length, velocity = r.fascicle_length_l0[-1], r.fascicle_velocity_l0_per_s[-1]
    assert abs(velocity) < 1e-4
    g = p.globals
    passive = c.fpe1(
        length, velocity, p.fascicle_lmax_l0, g["c1"], g["k1"], g["lr1"], g["viscosity_f0_s_per_l0"]
    )
    # L_eff and yield settle only slowly (cubic L_eff rate; the fascicle still creeps at ~1e-5 L0/s, which
    # the yield follows): take those two states from the block, everything else from the equations.
    state = {"length": length, "velocity": velocity, "yield": r.yield_[-1], "l_eff": r.l_eff[-1]}
    if p.recruitment_mode in ("natural_no_leff", "natural_continuous"):
        state["l_eff"] = np.full(len(p.units["unit_type_index"]), length)  # nf uses L in these modes (spec 6)
    return r.force_f0[-1], state, passive


def _unit_sum(p, state, f_env_of_unit):
    total = 0.0
    for k, f_env in enumerate(f_env_of_unit):
        if f_env > 0.0:
            i = p.units["unit_type_index"][k]
            af = _unit_af(p, k, f_env, state["l_eff"][k], state["yield"][k])
            active = _active_term(p, i, state["length"], state["velocity"])
            total += p.units["unit_pcsa_fraction"][k] * af * active
    return total


@pytest.mark.parametrize("mode", ["natural", "natural_no_leff"])
def test_natural_modes_at_full_activation(mode, scheme):
    p = mixed_muscle(mode=mode)
    force, state, passive = _settle(p, 1.0, scheme)
    n_units = len(p.units["unit_type_index"])
    expected = passive + _unit_sum(p, state, [2.0] * n_units)  # every unit at fmax (spec 4.4)
    assert force == pytest.approx(expected, rel=1e-6)
    assert 0.9 < force < 1.0


def test_natural_partial_activation_uses_the_frequency_envelope(scheme):
    p = mixed_muscle()
    u = 0.5
    force, state, passive = _settle(p, u, scheme)
    t = p.types
    f_env = []
    for k, theta in enumerate(p.units["unit_threshold"]):
        i = p.units["unit_type_index"][k]
        on = u >= max(theta, 0.001)
        f_env.append(
            t["fmin_f05"][i] + (t["fmax_f05"][i] - t["fmin_f05"][i]) * (u - theta) / (1 - theta) if on else 0
        )
    assert sum(1 for f in f_env if f > 0) == 5  # S1..S5 recruited at U = 0.5 (thresholds of spec 8.2)
    expected = passive + _unit_sum(p, state, f_env)
    assert force == pytest.approx(expected, rel=1e-6)


def test_natural_continuous_weights_of_spec_6(scheme):
    p = mixed_muscle(mode="natural_continuous")
    force, state, passive = _settle(p, 1.0, scheme)
    length, velocity = state["length"], state["velocity"]
    theta = np.array([0.001, 0.48])  # type thresholds of spec 6 for 60/40, Ur 0.8
    weights = (1.0 - theta) / np.sum(1.0 - theta)
    assert weights == pytest.approx([0.6577, 0.3423], abs=5e-5)  # spec 8.2
    active = sum(
        weights[i] * _unit_af(p, i, 2.0, length, state["yield"][i]) * _active_term(p, i, length, velocity)
        for i in range(2)
    )
    assert force == pytest.approx(passive + active, rel=1e-6)


def test_fes_force_at_a_fixed_stimulus(scheme):
    p = mixed_muscle(mode="fes")
    stimulus_pps = 30.0
    force, state, passive = _settle(p, 1.0, scheme, stimulus_pps)
    f_half = np.asarray(p.types["f_half_pps"])
    f_env = [stimulus_pps / f_half[i] for i in p.units["unit_type_index"]]  # 2.5 (S), 1.5 (F) f0.5
    expected = passive + _unit_sum(p, state, f_env)
    assert force == pytest.approx(expected, rel=1e-6)
