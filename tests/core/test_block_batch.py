"""Block and batch behaviour: initial state, stepping API, batch = single runs, parameters round trip."""

import numpy as np
import pytest

from vm_studio.core import BlockParameters, MuscleBatch, MuscleBlock
from vm_studio.core.initial import equilibrium_length_l0
from vm_studio.reference.fixtures import mixed_muscle


def _inputs(t):
    return 0.5 + 0.45 * np.sin(2 * np.pi * t), 0.30 + 0.01 * np.sin(3 * np.pi * t)


def test_initial_state_and_row_zero():
    p = mixed_muscle()
    t = np.round(np.arange(0.0, 0.05 + 1e-12, 1e-3), 12)
    r = MuscleBlock(p).simulate(t, 0.7, 0.30, internals=True)
    assert r.fascicle_length_l0[0] == pytest.approx(
        equilibrium_length_l0(0.30, 0.1, 0.2, p.fascicle_lmax_l0, p.globals)
    )
    assert r.fascicle_velocity_l0_per_s[0] == 0.0
    assert np.all(r.f_int[0] == 0.0) and np.all(r.f_eff[0] == 0.0) and np.all(r.l_eff[0] == 1.0)
    np.testing.assert_array_equal(r.sag[0], [1, 1, 1, 1, 1, 1.76, 1.76])
    assert r.force_n[0] == pytest.approx(r.force_f0[0] * p.f0_n)
    assert r.force_f0[-1] > r.force_f0[0]  # units recruit from t = 0+
    assert r.f_env[1].tolist()[:5] == pytest.approx(
        [0.5 + 1.5 * (0.7 - th) / (1 - th) for th in p.units["unit_threshold"][:5]]
    )


def test_closed_form_option_matches_spec_8_6():
    p = mixed_muscle(initial_length_method="closed_form")
    b = MuscleBlock(p)
    b.reset(0.30)
    assert b.fascicle_length_l0 == pytest.approx(1.114383, abs=2e-6)


def test_step_by_step_equals_simulate_bit_for_bit(scheme):
    p = mixed_muscle()
    t = np.round(np.arange(0.0, 0.3 + 1e-12, 1e-3), 12)
    u, path = _inputs(t)
    r = MuscleBlock(p, scheme=scheme).simulate(t, u, path)
    block = MuscleBlock(p, scheme=scheme)
    block.reset(path[0], u[0])
    # simulate() steps by the differences of its times; the same dt values give the same bits
    forces = [block.force_n] + [block.step(t[k] - t[k - 1], u[k], path[k]) for k in range(1, len(t))]
    np.testing.assert_array_equal(np.array(forces), r.force_n)


def test_simulate_splits_long_intervals_into_dt_steps():
    p = mixed_muscle()
    coarse = np.round(np.arange(0.0, 0.2 + 1e-12, 1e-2), 12)
    fine = np.round(np.arange(0.0, 0.2 + 1e-12, 1e-3), 12)
    rc = MuscleBlock(p, dt=1e-3).simulate(coarse, np.interp(coarse, [0, 0.2], [0.2, 0.9]), 0.3)
    rf = MuscleBlock(p, dt=1e-3).simulate(fine, np.interp(fine, [0, 0.2], [0.2, 0.9]), 0.3)
    np.testing.assert_allclose(rc.force_n, rf.force_n[::10], rtol=0, atol=1e-9 * p.f0_n)


def test_batch_equals_single_muscles_bit_for_bit(scheme):
    params = [
        mixed_muscle(name="a"),
        mixed_muscle(
            name="b", mass_g=40.0, l0_cm=6.0, l0t_cm=12.0, path_lmax_cm=19.0, composition=(("S", 1.0, 3),)
        ),
        mixed_muscle(
            name="c", mass_g=250.0, l0_cm=12.0, l0t_cm=25.0, path_lmax_cm=40.0, mode="natural_no_leff"
        ),
        mixed_muscle(name="d", composition=(("S", 0.5, 1), ("F", 0.5, 1)), mode="natural_continuous"),
        mixed_muscle(name="e", mode="fes"),
    ]
    t = np.round(np.arange(0.0, 0.4 + 1e-12, 1e-3), 12)
    u, path = _inputs(t)
    paths = np.column_stack([path, path * 19 / 32, path * 40 / 32, path, path])
    stim = np.column_stack([np.zeros_like(t)] * 4 + [np.full_like(t, 24.0)])
    batch = MuscleBatch(params, scheme=scheme).simulate(t, u, paths, stim, internals=True)
    offset = 0
    for m, p in enumerate(params):
        single = MuscleBlock(p, scheme=scheme).simulate(t, u, paths[:, m], stim[:, m], internals=True)
        np.testing.assert_array_equal(batch.force_n[:, m], single.force_n)
        np.testing.assert_array_equal(batch.fascicle_length_l0[:, m], single.fascicle_length_l0)
        np.testing.assert_array_equal(batch.units["af"][:, offset : offset + p.n_units], single.af)
        assert np.all(np.isfinite(single.force_n)) and single.force_n.max() > 0.05 * p.f0_n
        offset += p.n_units


def test_fes_force_follows_the_stimulus(scheme):
    p = mixed_muscle(mode="fes")
    t = np.round(np.arange(0.0, 0.5 + 1e-12, 1e-3), 12)
    off = MuscleBlock(p, scheme=scheme).simulate(t, 0.5, 0.30, stimulus_pps=0.0)
    on = MuscleBlock(p, scheme=scheme).simulate(t, 0.5, 0.30, stimulus_pps=20.0, internals=True)
    assert off.force_f0[-1] == pytest.approx(off.force_f0[0], rel=1e-6)  # no stimulus, no force
    assert on.force_f0[-1] > 0.1
    # order S1 F1 S2 S3 F2 S4 S5 (spec 4.5); at U = 0.5 the first four are on
    np.testing.assert_allclose(on.f_env[-1], [20 / 12, 20 / 20, 20 / 12, 20 / 12, 0.0, 0.0, 0.0], atol=0)


def test_parameters_literal_round_trip_is_exact():
    p = mixed_muscle()
    literal = p.to_literal()
    q = BlockParameters.from_literal(eval(repr(literal)))
    assert q == p
    assert q.to_literal() == literal
    assert isinstance(literal["types"]["omega"], list) and isinstance(
        literal["units"]["unit_type_index"][0], int
    )


def test_bad_parameters_and_inputs_give_clear_errors():
    literal = mixed_muscle().to_literal()
    with pytest.raises(ValueError, match="recruitment_mode"):
        BlockParameters.from_literal({**literal, "recruitment_mode": "magic"})
    with pytest.raises(ValueError, match="l0_m"):
        BlockParameters.from_literal({**literal, "l0_m": 0.0})
    bad_types = {**literal["types"], "ts_s": [0.01, 0.0]}
    with pytest.raises(ValueError, match="ts_s"):
        BlockParameters.from_literal({**literal, "types": bad_types})
    block = MuscleBlock(mixed_muscle())
    with pytest.raises(RuntimeError, match="reset"):
        block.step(1e-3, 0.5, 0.3)
    block.reset(0.3)
    with pytest.raises(ValueError, match="dt"):
        block.step(-1e-3, 0.5, 0.3)
    with pytest.raises(ValueError, match="path_length_m"):
        block.step(1e-3, 0.5, float("nan"))
    with pytest.raises(ValueError, match="increasing"):
        block.simulate([0.0, 0.0], 0.5, 0.3)


def test_step_inputs_in_any_form_give_the_same_bits_and_bad_ones_change_nothing():
    """step()'s fast path for plain numbers (the per-tick case) and the general path for sequences and
    arrays give identical states; a refused input leaves the state as it was."""
    params = [mixed_muscle(name="a"), mixed_muscle(name="b", mass_g=40.0)]
    forms = {
        "float": lambda x: float(x),
        "numpy scalar": lambda x: np.float64(x),
        "list": lambda x: [float(x)] * 2,
        "array": lambda x: np.full(2, x),
        "tuple of numpy scalars": lambda x: (np.float64(x), np.float64(x)),
    }
    t = np.round(np.arange(0.0, 0.05 + 1e-12, 1e-3), 12)
    u, path = _inputs(t)
    results = {}
    for name, form in forms.items():
        batch = MuscleBatch(params)
        batch.reset(path[0], u[0])
        for k in range(1, len(t)):
            batch.step(t[k] - t[k - 1], form(u[k]), form(path[k]))
        results[name] = (batch.mstate.copy(), batch.ustate.copy(), batch.force_n)
    for name, (mstate, ustate, force) in results.items():
        np.testing.assert_array_equal(mstate, results["float"][0], err_msg=name)
        np.testing.assert_array_equal(ustate, results["float"][1], err_msg=name)
        np.testing.assert_array_equal(force, results["float"][2], err_msg=name)
    block = MuscleBlock(params[0])
    block.reset(0.3, 0.5)
    block.step(1e-3, 0.5, 0.3)
    before = block._batch.mstate.copy(), block._batch.ustate.copy(), block.time_s
    for bad in (float("inf"), float("nan"), np.float64("nan")):
        with pytest.raises(ValueError, match=r"activation = .* at t = 0.002 s is not a finite number"):
            block.step(1e-3, bad, 0.3)
        with pytest.raises(ValueError, match=r"path_length_m = .* at t = 0.002 s is not a finite number"):
            block.step(1e-3, 0.5, bad)
    with pytest.raises(ValueError, match="outside the path length range"):
        block.step(1e-3, 2.0, 1e-300)  # refused: the activation is not counted either
    assert block.activation_clipped_count == 0
    with pytest.raises(ValueError, match="one value per muscle"):
        block.step(1e-3, [0.5, 0.5], 0.3)
    np.testing.assert_array_equal(block._batch.mstate, before[0])
    np.testing.assert_array_equal(block._batch.ustate, before[1])
    assert block.time_s == before[2]
    assert block.step(1e-3, 0.5, 0.3) == float(block._batch.force_n[0])
