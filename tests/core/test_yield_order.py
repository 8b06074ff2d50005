"""The yield state converges at second order in dt under every fixed scheme.

Yield (spec 1.1 item 9): dY/dt = (1 - cY (1 - exp(-|V|/VY)) - Y) / TY. Its target follows the fascicle
velocity, which the mechanics compute after the motor units. A step that decays Y towards the target of
the start velocity V_n lags a changing velocity by half a step: a first-order error in Y, and so in Af and
in the force. The kernel decays Y towards the mean of the targets at V_n and V_new, which is second
order: halving dt divides the error by ~4 (the stored fast-length-changes case: a free shortening
at full activation to ~2.4 L0/s and a tendon impact).
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import BlockParameters, MuscleBlock

CASE = Path(__file__).resolve().parent / "data" / "m0001-fast_length_changes-1ms.npz"


def _case():
    with np.load(CASE, allow_pickle=False) as z:
        params = BlockParameters.from_literal(ast.literal_eval(str(z["params_literal"])))
        info = json.loads(str(z["info_json"]))
        return params, info, z["t"].copy(), z["activation"].copy(), z["path_m"].copy()


def _yield_along(t, v, y0, cy, vy, ty, n_sub=64):
    """Y over the samples t for the velocity v linear between them: RK4, n_sub steps per interval."""
    out = np.empty_like(t)
    out[0] = y0
    y = y0
    for k in range(1, len(t)):
        h = (t[k] - t[k - 1]) / n_sub
        for j in range(n_sub):

            def rate(s, yy, k=k):
                vv = v[k - 1] + (v[k] - v[k - 1]) * s / (t[k] - t[k - 1])
                return (1.0 - cy * (1.0 - np.exp(-abs(vv) / vy)) - yy) / ty

            s0 = j * h
            k1 = rate(s0, y)
            k2 = rate(s0 + 0.5 * h, y + 0.5 * h * k1)
            k3 = rate(s0 + 0.5 * h, y + 0.5 * h * k2)
            k4 = rate(s0 + h, y + h * k3)
            y += h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        out[k] = y
    return out


@pytest.mark.parametrize("scheme", ["ros2", "ros2_resolved", "sdirk2"])
def test_yield_follows_the_scheme_velocity_at_second_order(scheme):
    """Y of a run against Y integrated finely along that run's own velocity trace (linear between its
    steps): the error of the yield update alone, free of the mechanics' error in V."""
    params, info, t, act, path = _case()
    assert info["scenario"] == "fast_length_changes"
    ti = params.units["unit_type_index"][0]
    cy, vy, ty = (params.types[key][ti] for key in ("cy", "vy_l0_per_s", "ty_s"))
    assert cy > 0.0
    errors = []
    for dt in (1e-3, 5e-4):
        grid = np.round(np.arange(0.0, 0.2 + 0.5 * dt, dt), 12)  # the free shortening
        run = MuscleBlock(params, dt=dt, scheme=scheme).simulate(
            grid, np.interp(grid, t, act), np.interp(grid, t, path), internals=True
        )
        y = np.asarray(run.yield_)[:, 0]
        exact = _yield_along(grid, run.fascicle_velocity_l0_per_s, y[0], cy, vy, ty)
        errors.append(float(np.max(np.abs(y - exact))))
    assert errors[0] > 1e-9, errors
    assert errors[0] / errors[1] >= 3.0, errors
