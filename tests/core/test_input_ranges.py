"""Defined input ranges of the block (vm_studio.core.ranges): every output finite or a clear error.

- path lengths: the range of each muscle (from max(0.5 L0, 0.3 x path Lmax) to the path the passive
  muscle stretches to at 10 F0); a path below the slack tendon gives ~0 force with the fascicle at or
  above its hard stop FASCICLE_LENGTH_MIN_L0; outside the range, SimulationError names the time and value;
- activation outside [0, 1] and stimulus outside 0..STIMULUS_MAX_PPS: saturated, counted, warned once;
- dt: the block's step in DT_RANGE_S, a single step from MIN_STEP_S;
- a seeded random campaign of legal inputs (benchmarks/finite_campaign.py) never gives a non-finite
  number nor an error, and its illegal variants always give SimulationError;
- the guards (fascicle stop, implausible-step rescue, L_eff rate limit) give the same bits with and
  without numba.
"""

from __future__ import annotations

import importlib.util
import math
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import (
    DT_RANGE_S,
    FASCICLE_LENGTH_MIN_L0,
    MIN_STEP_S,
    STIMULUS_MAX_PPS,
    InputClippedWarning,
    MuscleBatch,
    MuscleBlock,
    SimulationError,
)
from vm_studio.core import kernel as kern
from vm_studio.core.elements import fse
from vm_studio.core.initial import equilibrium_length_l0, initial_length_l0
from vm_studio.core.parameters import SCALAR_RANGES
from vm_studio.core.ranges import PATH_MAX_PASSIVE_FORCE_F0, PATH_MIN_FRACTION_OF_LPATH
from vm_studio.model.storage import load_muscle_db

REPO = Path(__file__).resolve().parents[2]
SCHEMES = ("auto", "ros2", "ros2_resolved", "sdirk2")


def _campaign():
    path = REPO / "benchmarks" / "finite_campaign.py"
    spec = importlib.util.spec_from_file_location("finite_campaign", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("finite_campaign", module)
    spec.loader.exec_module(module)
    return module


fc = _campaign()


@pytest.fixture(scope="module")
def muscles():
    """Every muscle of human_arm.yaml and feline_hindlimb.yaml in every recruitment mode."""
    return fc.campaign_muscles()


@pytest.fixture(scope="module")
def arm_db():
    return load_muscle_db(REPO / "databases" / "human_arm.yaml")


def _muscle(muscles, name, mode="natural"):
    return next(m for m in muscles if m.name == name and m.mode == mode)


# ---------------------------------------------------------------------------------------------- ranges
def test_path_range_is_defined_from_the_parameters(muscles):
    for m in muscles:
        p = m.params
        assert p.path_lmax_m == pytest.approx(m.path_lmax_m, rel=1e-12), m.name  # spec 3.2, the database's
        low, high = p.path_length_range_m
        assert low == max(FASCICLE_LENGTH_MIN_L0 * p.l0_m, PATH_MIN_FRACTION_OF_LPATH * p.path_lmax_m)
        # the top: the passive equilibrium there carries PATH_MAX_PASSIVE_FORCE_F0
        g = p.globals
        length = equilibrium_length_l0(high, p.l0_m, p.l0t_m, p.fascicle_lmax_l0, g)
        force = fse((high - length * p.l0_m) / p.l0t_m, g["ct"], g["kt"], g["lrt"])
        assert force == pytest.approx(PATH_MAX_PASSIVE_FORCE_F0, rel=1e-9), m.name
        lpath = m.path_lmax_m
        assert low <= 0.5 * lpath and 1.2 * lpath <= high, m.name  # the legal campaign range is inside
        assert 0.1 * lpath < low, m.name  # a jump to 0.1 x path Lmax is not


def test_path_below_the_slack_tendon_gives_zero_force_and_a_floored_fascicle(muscles):
    """The report's case: biceps_long (L0T 27.23 cm) at 0.22 m used to start at 6e-61 L0 and give NaN."""
    p = _muscle(muscles, "biceps_long").params
    t = np.round(np.arange(0.0, 0.5 + 1e-9, 1e-3), 12)
    for scheme in SCHEMES:
        r = MuscleBlock(p, scheme=scheme).simulate(t, np.where(t > 0.05, 1.0, 0.5), 0.22)
        assert r.fascicle_length_l0[0] == FASCICLE_LENGTH_MIN_L0  # the floored initial state
        assert np.all(np.isfinite(r.force_n)) and np.all(np.isfinite(r.fascicle_velocity_l0_per_s))
        assert np.min(r.fascicle_length_l0) >= FASCICLE_LENGTH_MIN_L0, scheme
        assert np.max(r.force_f0) < 1e-6, scheme  # slack tendon: ~zero force, full activation or not
    # the closed-form initial length (spec 5.6) is floored too instead of refused
    shape = (p.l0_m, p.l0t_m, p.fascicle_lmax_l0, p.globals)
    assert initial_length_l0("closed_form", 0.22, *shape) == FASCICLE_LENGTH_MIN_L0
    assert initial_length_l0("equilibrium", 0.40, *shape) > 1.0  # a taut tendon: not floored


def test_fascicle_stops_at_its_floor_when_it_shortens_onto_a_slack_tendon(muscles):
    """Full activation, then the path drops from 0.9 to 0.5 x path Lmax (the tendon of plantaris goes
    slack): the shortening fascicle used to coast through zero length (NaN); it stops at the floor."""
    m = _muscle(muscles, "plantaris")
    t = np.round(np.arange(0.0, 0.4 + 1e-9, 5e-4), 12)
    path = np.where(t < 0.1, 0.9, 0.5) * m.path_lmax_m
    for scheme in SCHEMES:
        r = MuscleBlock(m.params, dt=5e-4, scheme=scheme).simulate(t, 1.0, path)
        length, velocity = r.fascicle_length_l0, r.fascicle_velocity_l0_per_s
        assert np.all(np.isfinite(r.force_n)), scheme
        assert np.min(length) == FASCICLE_LENGTH_MIN_L0, scheme  # reached, never passed
        at_stop = length == FASCICLE_LENGTH_MIN_L0
        assert np.all(velocity[at_stop] >= 0.0), scheme  # an inelastic stop
        assert np.max(r.force_f0[t > 0.2]) < 1e-6, scheme  # the tendon stays slack


def test_paths_outside_the_range_raise_naming_time_and_value(muscles):
    m = _muscle(muscles, "biceps_long")
    low, high = m.params.path_length_range_m
    t = np.round(np.arange(0.0, 0.1 + 1e-9, 1e-3), 12)
    block = MuscleBlock(m.params)
    jump = np.where(t < 0.05, 0.9, 0.1) * m.path_lmax_m  # 0.9 -> 0.1 x path Lmax at t = 0.05 s
    expected = re.escape(f"path_length_m = {float(jump[-1])!r} m at t = 0.05 s is outside")
    with pytest.raises(SimulationError, match=expected):
        block.simulate(t, 0.5, jump)
    for bad in (0.0, -1.0, 1e308, 1e-300, math.inf, math.nan, 0.999 * low, 1.001 * high):
        with pytest.raises(SimulationError, match=re.escape(f"path_length_m = {bad!r} m at t = 0 s")) as info:
            block.simulate(t, 0.5, bad)
        assert isinstance(info.value, ValueError) and "biceps_long" in str(info.value)
        block.reset(0.3, 0.5)
        block.step(1e-3, 0.5, 0.3)
        state = block._batch.mstate.copy()
        with pytest.raises(SimulationError, match=r"at t = 0\.002 s"):
            block.step(1e-3, 0.5, bad)
        np.testing.assert_array_equal(block._batch.mstate, state)  # a refused step changes nothing
    for edge in (low, high):  # the ends belong to the range
        r = block.simulate(t, 1.0, edge)
        assert np.all(np.isfinite(r.force_n)) and np.all(np.isfinite(r.fascicle_length_l0))


def test_activation_and_stimulus_are_saturated_counted_and_warned_once(muscles):
    m = _muscle(muscles, "triceps_long")
    t = np.round(np.arange(0.0, 0.2 + 1e-9, 1e-3), 12)
    raw = 0.5 + 1.2 * np.sin(2 * np.pi * 5.0 * t)  # -0.7..1.7
    block = MuscleBlock(m.params)
    with pytest.warns(InputClippedWarning, match=r"activation = .* saturated to \[0, 1\]"):
        r = block.simulate(t, raw, 0.3)
    n_out = int(np.count_nonzero((raw < 0.0) | (raw > 1.0)))
    assert n_out > 50 and block.activation_clipped_count == n_out
    assert np.min(raw) < -0.6 and np.max(raw) > 1.6  # the caller's array is left as it was
    np.testing.assert_array_equal(r.activation, np.clip(raw, 0.0, 1.0))
    ref = MuscleBlock(m.params).simulate(t, np.clip(raw, 0.0, 1.0), 0.3)
    np.testing.assert_array_equal(r.force_n, ref.force_n)  # saturated = given the saturated input
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once per block: no second warning
        block.simulate(t, raw, 0.3)
        assert block.activation_clipped_count == n_out  # counted per run (simulate resets)
        block.reset(0.3, 2.0)
        for k in range(5):
            block.step(1e-3, -0.5 if k % 2 else 1.5, 0.3)
        assert block.activation_clipped_count == 6 and block.activation == 1.0
    # FES stimulus outside 0..STIMULUS_MAX_PPS, per muscle in a batch
    fes = _muscle(muscles, "brachialis", "fes").params
    batch = MuscleBatch([fes, fes.copy()])
    stimulus = np.array([-5.0, 20.0])
    with pytest.warns(InputClippedWarning, match=r"stimulus_pps = -5\.0 at t = 0\.001 s"):
        batch.reset(0.15, 0.5, 10.0)
        batch.step(1e-3, 0.5, 0.15, stimulus)
        batch.step(1e-3, 0.5, 0.15, [-5.0, 1e300])
    np.testing.assert_array_equal(batch.stimulus_clipped_count, [2, 1])
    reference = MuscleBatch([fes, fes.copy()])
    reference.reset(0.15, 0.5, 10.0)
    reference.step(1e-3, 0.5, 0.15, [0.0, 20.0])
    reference.step(1e-3, 0.5, 0.15, [0.0, STIMULUS_MAX_PPS])
    np.testing.assert_array_equal(batch.force_n, reference.force_n)  # 1e300 pps acts as the maximum
    np.testing.assert_array_equal(batch.activation_clipped_count, [0, 0])
    np.testing.assert_array_equal(stimulus, [-5.0, 20.0])
    activation = np.array([1.5, 0.2])
    batch.reset([0.15, 0.16], activation)
    np.testing.assert_array_equal(batch.activation, [1.0, 0.2])
    np.testing.assert_array_equal(activation, [1.5, 0.2])
    np.testing.assert_array_equal(batch.activation_clipped_count, [1, 0])  # the reset counted, and zeroed


def test_dt_range(muscles):
    p = _muscle(muscles, "anconeus").params
    for dt in (5e-324, 1e-9, 0.999 * DT_RANGE_S[0], 1.001 * DT_RANGE_S[1], 0.0, -1e-3):
        with pytest.raises(ValueError, match=r"dt must be in 1e-06\.\.0\.01 s"):
            MuscleBlock(p, dt=dt)
    block = MuscleBlock(p, dt=DT_RANGE_S[1])
    block.reset(0.05)
    for dt in (5e-324, 0.0, 0.5 * MIN_STEP_S, 0.02):
        with pytest.raises(ValueError, match=r"dt of a step must be in 1e-12\.\.0\.01 s"):
            block.step(dt, 0.5, 0.05)
    forces = [block.step(dt, 0.5, 0.05) for dt in (MIN_STEP_S, 1e-9, DT_RANGE_S[1], None)]
    assert all(math.isfinite(f) for f in forces)
    assert block.time_s == pytest.approx(MIN_STEP_S + 1e-9 + 2 * DT_RANGE_S[1], rel=1e-12)
    with pytest.raises(SimulationError, match=r"interval .* from t = 0\.001 s is shorter than the shortest"):
        block.simulate([0.0, 1e-3, 1e-3 + 1e-13], 0.5, 0.05)


def test_scalar_parameter_ranges(muscles):
    p = _muscle(muscles, "soleus").params
    for key, (low, high, unit) in SCALAR_RANGES.items():
        for bad in (0.5 * low, 2.0 * high, 1e308):
            with pytest.raises(ValueError, match=rf"{key} must be in .* {unit}"):
                p.replace(**{key: bad})
        assert low <= getattr(p, key) <= high
    largest = SCALAR_RANGES["f0_n"][1]
    r = MuscleBlock(p.replace(f0_n=largest)).simulate(np.arange(0.0, 0.05, 1e-3), 1.0, 0.9 * p.path_lmax_m)
    assert np.all(np.isfinite(r.force_n)) and np.max(r.force_f0) > 1e-3  # the largest F0 stays finite
    np.testing.assert_allclose(r.force_n, r.force_f0 * largest, rtol=1e-15)


# ---------------------------------------------------------------------------------------------- campaign
def test_random_legal_scenarios_stay_finite_and_illegal_ones_raise(muscles):
    """200 seeded scenarios (all muscles of both databases, every recruitment mode and scheme, dt 0.5 / 1
    / 2 ms, piecewise-linear paths in 0.5-1.2 x path Lmax with jumps within one sample, activation
    bursts in 0..1): every output finite, no error. 40 illegal variants (a jump to 0.1 x path Lmax or
    beyond the range's top): SimulationError at the jump's time."""
    seen = {"mode": set(), "scheme": set(), "dt": set()}
    for index in range(200):
        rng = np.random.default_rng([20240, index])
        m = muscles[int(rng.integers(len(muscles)))]
        scenario = fc.random_scenario(rng, m)
        result = fc.run_scenario(scenario)
        assert fc.all_finite(result), fc.describe(index, scenario)
        assert np.all(result.fascicle_length_l0 >= FASCICLE_LENGTH_MIN_L0), fc.describe(index, scenario)
        seen["mode"].add(m.mode)
        seen["scheme"].add(scenario.scheme)
        seen["dt"].add(scenario.dt)
    assert {k: len(v) for k, v in seen.items()} == {"mode": 4, "scheme": 4, "dt": 3}  # all were drawn
    for index in range(40):
        rng = np.random.default_rng([20241, index])
        scenario = fc.random_scenario(rng, muscles[int(rng.integers(len(muscles)))], legal=False)
        low, high = scenario.muscle.params.path_length_range_m
        first = int(np.flatnonzero((scenario.path_m < low) | (scenario.path_m > high))[0])
        with pytest.raises(SimulationError, match=rf"at t = {scenario.t[first]:.9g} s is outside"):
            fc.run_scenario(scenario)


_GUARDS = r"""
import sys, numpy as np
sys.path.insert(0, "benchmarks")
import finite_campaign as fc
from vm_studio.core import MuscleBlock, _jit, kernel
muscles = fc.campaign_muscles()
out = {"numba": _jit.HAVE_NUMBA}
for seed, index, n in ((1, 131, 391), (1, 52, 131), (1, 54, 700), (2, 6729, 445)):
    rng = np.random.default_rng([seed, index])
    s = fc.random_scenario(rng, muscles[int(rng.integers(len(muscles)))])
    stim = None if s.stimulus_pps is None else s.stimulus_pps[:n]
    b = MuscleBlock(s.muscle.params, dt=s.dt, scheme=s.scheme)
    r = b.simulate(s.t[:n], s.activation[:n], s.path_m[:n], stim, internals=True)
    key = f"{seed}_{index}"
    out[key] = np.column_stack([r.force_n, r.fascicle_length_l0, r.fascicle_velocity_l0_per_s, r.l_eff, r.af])
    out[key + "_nsub"] = b._batch.mstate[0, kernel.S_NSUB]
np.savez(sys.argv[1], **out)
"""


def test_guards_give_the_same_bits_with_and_without_numba(tmp_path, run_python):
    """Scenarios that reach the guards: an implausible "ros2" step rescued by sub-steps (1, 131), slack
    starts and stops at the fascicle floor (1, 52; 1, 54), the L_eff rate limit of "sdirk2" (2, 6729)."""
    results = {}
    for label in ("numba", "python"):
        out = tmp_path / f"{label}.npz"
        run_python(_GUARDS, out, numba=label == "numba", timeout=550)
        results[label] = np.load(out)
    assert bool(results["numba"]["numba"]) and not bool(results["python"]["numba"])
    assert float(results["numba"]["1_131_nsub"]) >= 2.0  # the rescue really ran
    for key in ("1_131", "1_52", "1_54", "2_6729"):
        a, b = results["numba"][key], results["python"][key]
        assert np.all(np.isfinite(a)), key
        assert np.min(a[:, 1]) == FASCICLE_LENGTH_MIN_L0, key  # every one reaches the floor
        assert np.array_equal(a.view(np.int64), b.view(np.int64)), key


def test_the_kernel_stop_is_where_the_state_would_pass_it():
    """_stop_fascicle: below the floor the step ends at it, moving outward or at rest."""
    assert kern._stop_fascicle(0.3, -5.0) == (FASCICLE_LENGTH_MIN_L0, 0.0)
    assert kern._stop_fascicle(-2.0, 3.0) == (FASCICLE_LENGTH_MIN_L0, 3.0)
    assert kern._stopped(0.7) == 0.7 and kern._stopped(-1.0) == FASCICLE_LENGTH_MIN_L0
