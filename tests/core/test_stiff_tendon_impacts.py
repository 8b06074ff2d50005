"""A passive stretch of the stiffest shipped tendon (pectoralis_major_clavicular, ~1336 F0 per L0) vs Radau.

Activation 0, path = 0.98 L0T + L0 + 0.2 L0 sin(4 pi t) sampled at 1 ms, 0.52 s. The fascicle half-mass
bounces on the tendon in the first ~20 ms, is released when the path shortens, flies freely (tendon
slack, F_CE clipped to 0) for ~0.37 s and hits the tendon again at ~0.51 s. The force at that impact is
ill-conditioned: a velocity error of 1e-4 L0/s at the release shifts the impact by ~10 us, and the force
there rises by ~1.4 F0 per ms. A scheme that resolves only the tendon-mass oscillation leaves such an
error on the slack-tendon steps (damping rate K eta = 289/s, 0.29 per 1 ms step): 2.9 % F0 at the impact;
"ros2_resolved" (the base of the default for this muscle) resolves the spectral radius of the
mechanics Jacobian, both modes (kernel._mech_substeps_resolved); the error-controlled default is within
the 0.5 % F0 of an ill-conditioned case at 1 and 0.5 ms (1 ms sdirk2 2.8 %). Which error the impact
gets (0.1-0.4 % F0) depends on velocity errors of ~1e-5 L0/s at the release, below any tolerance of
the error control. The reference is stored test data (``stored_reference``).
"""

import sys
from pathlib import Path

import numpy as np

from vm_studio.core import MuscleBlock
from vm_studio.model.compile import compile_muscle
from vm_studio.model.storage import load_muscle_db

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stored_reference import stored_reference

DATABASES = Path(__file__).resolve().parents[2] / "databases"


def test_passive_stretch_with_free_flight_and_tendon_impact_within_0_5_percent_f0():
    params = compile_muscle(load_muscle_db(DATABASES / "human_arm.yaml"), "pectoralis_major_clavicular")
    t = np.round(np.arange(0.0, 0.52 + 0.5e-3, 1e-3), 12)
    samples = 0.98 * params.l0t_m + params.l0_m + 0.2 * params.l0_m * np.sin(4 * np.pi * t)
    ref = stored_reference(
        "pectoralis_major_clavicular-passive_stretch",
        params,
        t,
        lambda tt: 0.0,
        lambda tt: float(np.interp(tt, t, samples)),
        knots_s=t[1:-1],
        rtol=1e-8,
        atol=1e-10,
    )
    impact = int(np.argmax(ref.force_f0[400:])) + 400
    assert ref.force_f0[impact] > 0.2 and ref.force_f0[300] == 0.0  # a free flight, then an impact
    block = MuscleBlock(params, dt=1e-3)  # "auto": error-controlled on ros2_resolved for this muscle
    assert block.muscle_scheme == "auto(ros2_resolved)"
    got = block.simulate(t, 0.0 * t, samples)
    err = np.abs(got.force_f0 - ref.force_f0)
    assert err.max() <= 5e-3, (err.max(), t[np.argmax(err)])
    # the impact after the free flight: ill-conditioned (see above), so only the 0.5 % F0 of such a case
    assert err[impact] <= 5e-3
    half = MuscleBlock(params, dt=5e-4).simulate(t, 0.0 * t, samples)
    assert np.max(np.abs(half.force_f0 - ref.force_f0)) <= 5e-3
