"""The "ros2" scheme (exponential motor-unit update + Rosenbrock mechanics, kernel docstring) and the
default "auto", which uses it for every muscle but those with a very stiff tendon.

Same muscle, inputs and Radau reference as test_accuracy.py: accuracy on this case, L-stability of the
stability function, exactness of the cascade update, selectability; the per-muscle choice of "auto".
Accuracy on every shipped muscle: test_accuracy_all_muscles.py.
"""

import math

import numpy as np
import pytest

from vm_studio.core import MuscleBatch, MuscleBlock, kernel
from vm_studio.reference.fixtures import mixed_muscle

from .test_accuracy import _grid, activation, mixed_muscle_reference, path_m


@pytest.fixture(scope="module")
def reference():
    return mixed_muscle_reference()


def _error_f0(params, ref, dt):
    t = _grid(dt)
    r = MuscleBlock(params, dt=dt, scheme="ros2").simulate(t, activation(t), path_m(t))
    return np.max(np.abs(r.force_f0[:: round(1e-3 / dt)] - ref.force_f0))


def test_ros2_error_below_0_1_percent_at_1_ms_and_converging(reference):
    params, ref = reference
    errors = [_error_f0(params, ref, dt) for dt in (1e-3, 5e-4, 2.5e-5)]
    assert errors[0] <= 1e-3  # measured 0.029 % F0
    assert errors[1] < 0.6 * errors[0]  # measured 0.012 % F0
    assert errors[2] < 1e-5  # converges to the reference


def test_ros2_stability_function_is_l_stable():
    g = kernel.GAMMA_ROS2

    def r(z):
        return (1 + (1 - 2 * g) * z + (g * g - 2 * g + 0.5) * z * z) / (1 - g * z) ** 2

    y = np.logspace(-3, 8, 500)
    assert np.max(np.abs(r(1j * y))) <= 1.0 + 1e-12  # A-stable on the imaginary axis
    assert abs(r(-1e12)) < 1e-9  # R(-inf) = 0
    assert abs(r(-100.0)) < 0.5  # eigenvalue -1e5 1/s at dt = 1 ms is damped


def test_exact_cascade_update():
    # f linear in t, Tf constant: compare with a fine RK4 solution of the two stages
    x1, x2 = 0.3, 0.1
    fa, fb, h, tf = 0.5, 0.9, 1e-3, 0.03
    got = kernel._cascade(x1, x2, fa, fb, h, 1.0 / h, tf)
    n = 2000
    dt = h / n
    y = np.array([x1, x2])

    def rhs(t, y):
        f = fa + (fb - fa) * t / h
        return np.array([(f - y[0]) / tf, (y[0] - y[1]) / tf])

    for k in range(n):
        t = k * dt
        k1 = rhs(t, y)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(got, y, rtol=0, atol=1e-14)
    assert kernel._exp_neg(0.05) == pytest.approx(math.exp(-0.05), rel=1e-15)


def test_ros2_is_selectable_and_batch_equals_single():
    params = [mixed_muscle(name="a"), mixed_muscle(name="b", mass_g=40.0, composition=(("S", 1.0, 3),))]
    t = np.round(np.arange(0.0, 0.2 + 1e-12, 1e-3), 12)
    u, p = activation(t), path_m(t)
    batch = MuscleBatch(params, scheme="ros2").simulate(t, u, np.column_stack([p, p * 0.95]))
    single = MuscleBlock(params[1], scheme="ros2").simulate(t, u, p * 0.95)
    np.testing.assert_array_equal(batch.force_n[:, 1], single.force_n)
    assert MuscleBlock(params[0], scheme="sdirk2").simulate(t, u, p).force_n[-1] == pytest.approx(
        batch.force_n[-1, 0], rel=2e-3
    )


def test_auto_builds_on_ros2_resolved_only_for_a_very_stiff_tendon_and_batch_equals_single():
    from pathlib import Path

    from vm_studio.model.compile import compile_muscle
    from vm_studio.model.storage import load_muscle_db

    databases = Path(__file__).resolve().parents[2] / "databases"
    stiff = []
    for name in ("human_arm.yaml", "feline_hindlimb.yaml"):
        db = load_muscle_db(databases / name)
        for muscle in db.muscles:
            params = compile_muscle(db, muscle.name)
            stiffness = params.globals["ct"] * params.l0_m / params.l0t_m  # F0 per L0 of fascicle
            scheme = MuscleBlock(params).muscle_scheme
            limit = kernel.AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0
            assert scheme == ("auto(ros2_resolved)" if stiffness > limit else "auto(ros2)")
            if scheme == "auto(ros2_resolved)":
                stiff.append(muscle.name)
            if muscle.name == "pectoralis_major_clavicular":
                pectoralis = params
            if muscle.name == "biceps_long":
                biceps = params
    assert stiff == ["pectoralis_major_clavicular"]  # 1336 F0/L0; next stiffest deltoid_posterior, 100

    # a mixed batch: each muscle bit for bit as alone (error control per muscle), step() and simulate()
    t = np.round(np.arange(0.0, 0.1 + 1e-12, 1e-3), 12)
    u = activation(t)
    paths = [
        bp.l0_m + 0.98 * bp.l0t_m + 0.05 * bp.l0_m * np.sin(3 * np.pi * t) for bp in (pectoralis, biceps)
    ]
    batch = MuscleBatch([pectoralis, biceps])
    assert batch.muscle_schemes == ("auto(ros2_resolved)", "auto(ros2)")
    mixed = batch.simulate(t, u, np.column_stack(paths))
    for m, bp in enumerate((pectoralis, biceps)):
        alone = MuscleBlock(bp).simulate(t, u, paths[m])
        np.testing.assert_array_equal(mixed.force_n[:, m], alone.force_n)
    batch.reset([p[0] for p in paths], u[0])
    for k in range(1, t.shape[0]):
        forces = batch.step(t[k] - t[k - 1], u[k], [p[k] for p in paths])
    np.testing.assert_array_equal(forces, mixed.force_n[-1])
