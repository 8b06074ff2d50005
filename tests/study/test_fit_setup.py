"""A fit built in memory from an editor's databases (vm_studio.study.fit_setup): recordings read and
refused with the reader's message, the parameters offered with their starts and bounds, the fit of a
synthetic tetanus and of a synthetic isometric series recovering the truth, the estimates turned into one
editor step, and Cancel (``should_stop``) keeping the best point.

Synthetic data are made by the fit's own model path (the core) at known values plus Gaussian noise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vm_studio.model import commands, derived, schema
from vm_studio.model.storage import load_fiber_db, load_muscle_db
from vm_studio.study import fit_setup
from vm_studio.study.fit import FitError, fit_to_data
from vm_studio.study.fit_model import evaluate, make_fit_payload, model_forces

REPO = Path(__file__).resolve().parents[2]
HUMAN = REPO / "databases" / "human.yaml"
HUMAN_ARM = REPO / "databases" / "human_arm.yaml"
TRUTH = {"fiber_type.F.tf1_ms": 20.6, "fiber_type.F.tf3_ms": 28.2}
NOISE_F0 = 0.01


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("dask.distributed")
    c = distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0")
    yield c
    c.close()


def write_csv(path: Path, header: str, columns) -> Path:
    np.savetxt(path, np.column_stack(columns), delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def tetanus_recording(folder: Path, seed: int = 1, truth=TRUTH) -> Path:
    """A 1.5 f0.5 tetanus of type F at L0 from 0.02 to 0.15 s, sampled every 2 ms: the model at
    ``truth`` (human.yaml otherwise) plus noise of NOISE_F0 (seed 1: its 95 % intervals cover the truth,
    as those of about 19 seeds in 20 do)."""
    t = np.round(np.arange(0.0, 0.3 + 1e-12, 0.002), 9)
    f = np.where((t >= 0.02) & (t < 0.15), 1.5, 0.0)
    header = "time_s,frequency_f05,length_l0,force_f0"
    path = write_csv(folder / "tetanus.csv", header, [t, f, np.ones_like(t), np.zeros_like(t)])
    db = load_fiber_db(HUMAN)
    candidates = {c.name: c for c in fit_setup.fiber_candidates(db, "F")}
    choices = [fit_setup.Choice(candidates[n], v, 5.0, 80.0) for n, v in truth.items()]
    fit = fit_setup.build_fit("fiber", "F", db, None, [fit_setup.load_recording(path, "fiber")], choices)
    clean = model_forces(make_fit_payload(fit), list(truth.values()))[0]
    noise = np.random.default_rng(seed).normal(0.0, NOISE_F0, t.size)
    return write_csv(path, header, [t, f, np.ones_like(t), clean + noise])


def fibre_choices(db, starts: dict[str, float]) -> list[fit_setup.Choice]:
    candidates = {c.name: c for c in fit_setup.fiber_candidates(db, "F")}
    return [fit_setup.Choice(candidates[n], s, 5.0, 80.0) for n, s in starts.items()]


def test_a_recording_says_what_was_read_and_a_bad_one_gives_the_readers_line(tmp_path):
    path = tetanus_recording(tmp_path)
    rec = fit_setup.load_recording(path, "fiber")
    assert rec.rows == 151 and rec.time_span_s == (0.0, 0.3)
    assert rec.summary() == "151 rows; time_s, frequency_f05, length_l0, force_f0; 0 to 0.3 s"
    bad = tmp_path / "bad.csv"
    bad.write_text("time,force\n0,1\n1,2\n")
    with pytest.raises(ValueError, match=r"bad\.csv.*column 'time' has no unit") as info:
        fit_setup.load_recording(bad, "fiber")
    assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="does not belong to a fiber experiment"):
        write_csv(bad, "time_s,activation,path_length_m,force_n", [[0, 1], [0, 1], [0.1, 0.1], [0, 1]])
        fit_setup.load_recording(bad, "fiber")
    assert fit_setup.load_recording(bad, "muscle").rows == 2


def test_the_parameters_offered_are_fit_file_names_with_starts_and_bounds_inside_the_valid_range():
    db = load_fiber_db(HUMAN)
    offered = fit_setup.fiber_candidates(db, "F")
    names = [c.name for c in offered]
    assert names[:2] == ["scaled.F.v_half_l0_per_s", "scaled.F.f_half_pps"]
    assert "fiber_type.F.tf1_ms" in names and "globals.c1" in names
    assert "fiber_type.F.f_half_pps" not in names  # no effect on the isolated-fibre protocol
    for c in offered:
        assert c.lower <= c.start <= c.upper and c.lower < c.upper, c
        p = schema.param(c.name.rsplit(".", 1)[-1])
        assert p.in_bounds(c.lower) and p.in_bounds(c.upper), c
        fit_setup.check_choice(c, c.start, c.lower, c.upper)
    tf1 = offered[names.index("fiber_type.F.tf1_ms")]
    assert (tf1.start, tf1.lower, tf1.upper, tf1.unit, tf1.label) == (20.6, 10.3, 41.2, "ms", "Tf1")
    vmax = offered[names.index("fiber_type.F.vmax_l0_per_s")]
    assert vmax.lower == 2 * vmax.start and vmax.upper == vmax.start / 2  # negative: mirrored
    arm = load_muscle_db(HUMAN_ARM)
    muscle = fit_setup.muscle_candidates(arm, "brachialis")
    by_name = {c.name: c for c in muscle}
    assert by_name["muscle.pcsa_cm2"].tied == ("pcsa",)
    assert by_name["muscle.pcsa_cm2"].start == pytest.approx(derived.pcsa_cm2(arm.muscle("brachialis")))
    assert by_name["muscle.ur"].upper <= 1.0
    fractions = [c for c in muscle if c.name.startswith("composition.")]
    assert fractions and all(c.balance and (c.lower, c.upper) == (0.0, 1.0) for c in fractions)


@pytest.mark.parametrize(
    ("start", "lower", "upper", "message"),
    [
        (20.0, 30.0, 10.0, r"lower \(30\) must be below upper \(10\)"),
        (20.0, -1.0, 40.0, r"lower: Tf1 must be in \[0\.01, 10000\] ms, got -1"),
        (50.0, 10.0, 40.0, r"start 50 lies outside the bounds \[10, 40\]"),
        (float("nan"), 10.0, 40.0, "start must be a finite number"),
    ],
)
def test_bad_bounds_are_refused_with_one_line(start, lower, upper, message):
    tf1 = next(c for c in fit_setup.fiber_candidates(load_fiber_db(HUMAN), "F") if c.name.endswith("tf1_ms"))
    with pytest.raises(ValueError, match=message):
        fit_setup.check_choice(tf1, start, lower, upper)


def test_a_fibre_fit_recovers_the_truth_and_applies_as_one_step(tmp_path, client):
    db = load_fiber_db(HUMAN)
    before = db.copy()
    rec = fit_setup.load_recording(tetanus_recording(tmp_path), "fiber")
    starts = {n: v * 1.3 for n, v in TRUTH.items()}
    fit = fit_setup.build_fit("fiber", "F", db, None, [rec], fibre_choices(db, starts))
    assert fit.experiments[0].name == "tetanus" and fit.fiber_db is not db
    result = fit_to_data(fit, None, client=client)
    assert result.status == "converged" and not result.unidentifiable
    for j, truth in enumerate(TRUTH.values()):
        assert result.ci95[j, 0] <= truth <= result.ci95[j, 1]
    assert result.experiments[0]["r2"] > 0.99
    changes = fit_setup.fiber_changes(db, fit, result.estimate)
    assert {(c.type_index, c.key) for c in changes} == {(db.type_index("F"), "tf1_ms"), (2, "tf3_ms")}
    step = commands.ApplyChanges(db, changes, "Fit to data")
    step.apply()
    assert db.type_by_name("F").values["tf1_ms"] == result.estimate[0]
    step.revert()
    assert db.type_by_name("F").values == before.type_by_name("F").values


def test_a_scaled_f_half_moves_the_time_constants_in_the_change_list(tmp_path):
    db = load_fiber_db(HUMAN)
    rec = fit_setup.load_recording(tetanus_recording(tmp_path), "fiber")
    candidate = next(c for c in fit_setup.fiber_candidates(db, "F") if c.name == "scaled.F.f_half_pps")
    fit = fit_setup.build_fit("fiber", "F", db, None, [rec], [fit_setup.Choice(candidate, 20.0, 10, 40)])
    keys = {c.key: c.new for c in fit_setup.fiber_changes(db, fit, [25.0])}
    assert keys["f_half_pps"] == 25.0 and keys["tf1_ms"] == pytest.approx(20.6 / 1.25)
    assert {"tf2_ms", "tf3_ms", "tf4_ms"} <= set(keys)


def test_a_muscle_fit_recovers_pcsa_and_path_lmax(tmp_path, client):
    arm = load_muscle_db(HUMAN_ARM)
    muscle = arm.muscle("brachialis")
    truth = [derived.pcsa_cm2(muscle), float(muscle.path_lmax_cm)]
    t = np.round(np.arange(0.0, 0.3 + 1e-12, 0.002), 9)
    a = np.where(t >= 0.05, 1.0, 0.0)
    paths = [0.11, 0.13, 0.15, 0.16]
    header = "time_s,activation,path_length_m,force_n"
    files = [
        write_csv(tmp_path / f"p{k}.csv", header, [t, a, np.full_like(t, p), 0 * t])
        for k, p in enumerate(paths)
    ]
    candidates = {c.name: c for c in fit_setup.muscle_candidates(arm, "brachialis")}
    choices = [
        fit_setup.Choice(candidates["muscle.pcsa_cm2"], truth[0] * 0.8, 2.0, 15.0),
        fit_setup.Choice(candidates["muscle.path_lmax_cm"], truth[1] * 1.1, 13.0, 20.0),
    ]

    def fit_of():
        recordings = [fit_setup.load_recording(f, "muscle") for f in files]
        return fit_setup.build_fit("muscle", "brachialis", arm.fiber_db, arm, recordings, choices)

    clean = model_forces(make_fit_payload(fit_of()), truth)
    rng = np.random.default_rng(1)
    for f, p, force in zip(files, paths, clean, strict=True):
        write_csv(f, header, [t, a, np.full_like(t, p), force + rng.normal(0, 1.0, t.size)])
    fit = fit_of()
    assert fit.force_scale["p0"] == pytest.approx(derived.f0_n(muscle, arm.fiber_db))
    result = fit_to_data(fit, None, client=client)
    np.testing.assert_allclose(result.estimate, truth, rtol=2e-3)
    row, fitted = fit_setup.fitted_muscle(arm, fit, result.estimate)
    assert arm.muscles[row] is muscle and derived.pcsa_cm2(fitted) == pytest.approx(result.estimate[0])
    assert fitted.path_lmax_cm == result.estimate[1] and muscle.path_lmax_cm == truth[1]


def test_build_fit_refuses_what_a_fit_file_refuses(tmp_path):
    db = load_fiber_db(HUMAN)
    rec = fit_setup.load_recording(tetanus_recording(tmp_path), "fiber")
    choices = fibre_choices(db, TRUTH)
    with pytest.raises(ValueError, match="load at least one recording"):
        fit_setup.build_fit("fiber", "F", db, None, [], choices)
    with pytest.raises(ValueError, match="tick at least one parameter"):
        fit_setup.build_fit("fiber", "F", db, None, [rec], [])
    short = fit_setup.Recording(rec.path, "fiber", {k: v[:2] for k, v in rec.columns.items()}, rec.sha256)
    with pytest.raises(ValueError, match="2 samples for 2 parameters"):
        fit_setup.build_fit("fiber", "F", db, None, [short], choices)
    arm = load_muscle_db(HUMAN_ARM)
    by_name = {c.name: c for c in fit_setup.muscle_candidates(arm, "brachialis")}
    both = [
        fit_setup.Choice(by_name[n], by_name[n].start, by_name[n].lower, by_name[n].upper) for n in by_name
    ]
    with pytest.raises(ValueError, match=r"tetanus\.csv was read as a fiber recording, not a muscle"):
        fit_setup.build_fit("muscle", "brachialis", arm.fiber_db, arm, [rec], both)
    whole = fit_setup.Recording(rec.path, "muscle", rec.columns, rec.sha256)
    with pytest.raises(ValueError, match=r"tick either it or muscle\.mass_g"):
        fit_setup.build_fit("muscle", "brachialis", arm.fiber_db, arm, [whole], both)


def test_should_stop_keeps_the_best_point_and_returns_cancelled(tmp_path, client):
    db = load_fiber_db(HUMAN)
    rec = fit_setup.load_recording(tetanus_recording(tmp_path), "fiber")
    fit = fit_setup.build_fit(
        "fiber", "F", db, None, [rec], fibre_choices(db, {n: v * 0.7 for n, v in TRUTH.items()})
    )
    seen = []
    result = fit_to_data(
        fit, tmp_path / "out", client=client, progress=seen.append, should_stop=lambda: len(seen) >= 5
    )
    assert result.status == "cancelled" and "best point" in result.message
    assert len(seen) == 5
    start_r, _ = evaluate(make_fit_payload(fit), [p.start for p in fit.parameters])
    assert result.cost <= 0.5 * float(start_r @ start_r)
    assert "cancelled" in (tmp_path / "out" / "report.md").read_text()
    with pytest.raises(FitError, match="cancelled before any point"):  # e.g. while the cluster starts
        fit_to_data(fit, None, client=client, should_stop=lambda: True)
