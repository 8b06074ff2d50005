"""Fixed-step integrator against a tight-tolerance Radau reference (decisions item 8).

Mixed 60/40 human muscle (spec 8.1 row 1, S 5 units + F 2 units, Ur 0.8) under a sinusoidal
activation (0.1..0.9, 1 Hz: recruitment, de-recruitment, rise/fall switches, sag) and a sinusoidal
path (30 +- 1 cm, 1.5 Hz: lengthening and shortening). The reference is checked against a second
method first: the fixed-step scheme at 0.025 ms must converge to it. The reference is stored test data
(``stored_reference``, shared with test_ros2.py).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import MuscleBlock
from vm_studio.reference.fixtures import mixed_muscle

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stored_reference import stored_reference

DURATION_S = 1.0


def activation(t):
    return 0.5 + 0.4 * np.sin(2 * np.pi * 1.0 * t)


def path_m(t):
    return 0.30 + 0.01 * np.sin(2 * np.pi * 1.5 * t)


def _grid(dt):
    return np.round(np.arange(0.0, DURATION_S + 0.5 * dt, dt), 12)


def mixed_muscle_reference():
    """(params, stored Radau reference at rtol 1e-10) of the mixed muscle on the sinusoids above."""
    params = mixed_muscle()
    ref = stored_reference(
        "mixed_muscle-sines-1s", params, _grid(1e-3), activation, path_m, rtol=1e-10, atol=1e-12
    )
    return params, ref


@pytest.fixture(scope="module")
def reference():
    return mixed_muscle_reference()


def _error_f0(params, ref, dt, scheme="auto"):
    t = _grid(dt)
    r = MuscleBlock(params, dt=dt, scheme=scheme).simulate(t, activation(t), path_m(t))
    stride = round(1e-3 / dt)
    return np.max(np.abs(r.force_f0[::stride] - ref.force_f0))


def test_reference_is_confirmed_by_a_second_method(reference, scheme):
    params, ref = reference
    assert ref.n_segments > 10  # switches were handled as events
    assert np.ptp(ref.force_f0) > 0.3  # a non-trivial trace
    assert _error_f0(params, ref, 2.5e-5, scheme) < 1e-5  # fine fixed step converges to the reference


def test_fixed_step_error_at_1_ms_is_below_0_1_percent_f0(reference, scheme):
    """Measured: auto (= ros2 here) 0.029 % / 0.012 % F0 at 1 / 0.5 ms, sdirk2 0.031 % / 0.0105 %."""
    params, ref = reference
    err_1ms = _error_f0(params, ref, 1e-3, scheme)
    err_half = _error_f0(params, ref, 5e-4, scheme)
    assert err_1ms <= 1e-3
    assert err_half < err_1ms
