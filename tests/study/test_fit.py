"""Fitting: recovery of known coefficients from synthetic recordings (interval coverage, √N shrinkage),
an unidentifiable pair reported, a diverging run and Ctrl-C keeping the best point.

Synthetic data are made by the fit's own model path (vm_studio.study.fit_model, the core) at the true
values, plus Gaussian noise of a stated standard deviation, and fitted from starts perturbed by ±30 %.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from vm_studio.study import fit_model
from vm_studio.study.fit import FitError, fit_to_data
from vm_studio.study.fit_model import make_fit_payload, model_forces
from vm_studio.study.fitfile import load_fit

REPO = Path(__file__).resolve().parents[2]
HUMAN = REPO / "databases" / "human.yaml"
HUMAN_ARM = REPO / "databases" / "human_arm.yaml"
#: The fast type's true rise and fall time constants (human.yaml), ms.
TRUTH = {"fiber_type.F.tf1_ms": 20.6, "fiber_type.F.tf3_ms": 28.2}
NOISE_F0 = 0.01


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("dask.distributed")
    c = distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0")
    yield c
    c.close()


def fibre_protocol(step_s: float, duration_s: float = 0.3, frequency_f05: float = 1.5, end_s: float = 0.15):
    """A tetanus of the isolated fibre at L0: ``frequency_f05`` from 0.02 s to ``end_s``, sampled every
    ``step_s``."""
    t = np.round(np.arange(0.0, duration_s + 1e-12, step_s), 9)
    f = np.where((t >= 0.02) & (t < end_s), frequency_f05, 0.0)
    return t, f, np.ones_like(t)


def write_fibre_csv(path: Path, t, f, length, force) -> Path:
    rows = np.column_stack([t, f, length, force])
    np.savetxt(
        path, rows, delimiter=",", header="time_s,frequency_f05,length_l0,force_f0", comments="", fmt="%.10g"
    )
    return path


def write_fit(
    folder: Path, experiments: str, parameters: str, extra: str = "", name: str = "fit.yaml"
) -> Path:
    text = (
        f"format: vm-studio-fit\nversion: 1\nfiber_database: {HUMAN.as_posix()}\n"
        f"muscle_database: {HUMAN_ARM.as_posix()}\n"
        f"experiments:\n{experiments}parameters:\n{parameters}{extra}"
    )
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def synthetic_fibre_fit(folder: Path, seed: int, step_s: float, starts: dict, noise: float = NOISE_F0):
    """A fit file of one tetanus of type F whose recording is the model at TRUTH plus noise."""
    folder.mkdir(parents=True, exist_ok=True)
    t, f, length = fibre_protocol(step_s)
    csv = write_fibre_csv(folder / "tetanus.csv", t, f, length, np.zeros_like(t))
    parameters = "".join(
        f"  - {{name: {name}, lower: 5, upper: 80, start: {float(starts[name])!r}}}\n" for name in TRUTH
    )
    path = write_fit(folder, "  - {name: tetanus, fiber_type: F, data: tetanus.csv}\n", parameters)
    truth = np.array(list(TRUTH.values()))
    clean = model_forces(make_fit_payload(load_fit(path)), truth)[0]
    rng = np.random.default_rng(seed)
    write_fibre_csv(csv, t, f, length, clean + rng.normal(0.0, noise, t.size))
    return load_fit(path)


def test_intervals_cover_the_truth_in_at_least_90_percent_of_20_repetitions(tmp_path, client):
    rng = np.random.default_rng(1234)
    covered = 0
    runs = 20
    for seed in range(runs):
        starts = {k: v * (1.0 + rng.choice([-0.3, 0.3])) for k, v in TRUTH.items()}
        fit = synthetic_fibre_fit(tmp_path / f"r{seed}", seed, 0.002, starts)
        result = fit_to_data(fit, None, client=client)
        assert result.status == "converged"
        ci = result.ci95
        inside = all(ci[j, 0] <= v <= ci[j, 1] for j, v in enumerate(TRUTH.values()))
        covered += inside
        # the residual scale estimates the stated noise
        assert result.statistics["residual_variance"] == pytest.approx(NOISE_F0**2, rel=0.3)
    assert covered / runs >= 0.9, f"95 % intervals covered the truth in {covered} of {runs} fits"


def test_intervals_shrink_as_one_over_sqrt_n(tmp_path, client):
    half = {}
    for step, label in ((0.002, "coarse"), (0.0005, "fine")):  # 4 times the samples
        fit = synthetic_fibre_fit(tmp_path / label, 7, step, dict(TRUTH))
        result = fit_to_data(fit, None, client=client)
        half[label] = result.ci95[:, 1] - result.ci95[:, 0]
    ratio = half["coarse"] / half["fine"]
    np.testing.assert_allclose(ratio, 2.0, rtol=0.2)


def test_a_sum_only_pair_is_reported_unidentifiable(tmp_path, client):
    """At L = 1 and one frequency held to the end, the force only rises, and Tf1 and Tf2 enter only as
    Tf1 + Tf2 f_env (spec 1.1 item 10)."""
    t, f, length = fibre_protocol(0.002, end_s=1.0)
    write_fibre_csv(tmp_path / "tetanus.csv", t, f, length, np.zeros_like(t))
    path = write_fit(
        tmp_path,
        "  - {name: tetanus, fiber_type: F, data: tetanus.csv}\n",
        "  - {name: fiber_type.F.tf1_ms, lower: 5, upper: 60, start: 18}\n"
        "  - {name: fiber_type.F.tf2_ms, lower: 2, upper: 40, start: 16}\n",
    )
    clean = model_forces(make_fit_payload(load_fit(path)), [20.6, 13.6])[0]
    write_fibre_csv(
        tmp_path / "tetanus.csv", t, f, length, clean + np.random.default_rng(3).normal(0, 0.01, t.size)
    )
    result = fit_to_data(load_fit(path), tmp_path / "out", client=client)
    assert set(result.unidentifiable) == {"fiber_type.F.tf1_ms", "fiber_type.F.tf2_ms"}
    report = (tmp_path / "out" / "report.md").read_text()
    assert "cannot identify" in report and "undetermined combination" in report
    assert json.loads((tmp_path / "out" / "results.json").read_text())["statistics"]["unidentifiable"]


def test_a_product_only_pair_of_a_muscle_is_reported(tmp_path, client):
    """Isometric at constant activation the force is F0 × (a shape): specific tension and PCSA enter only
    through F0 = PCSA × specific tension (spec 3.2)."""
    t = np.round(np.arange(0.0, 0.2 + 1e-12, 0.002), 9)
    activation = np.where(t >= 0.02, 1.0, 0.0)
    path_m = np.full_like(t, 0.13)

    def write(force):
        rows = np.column_stack([t, activation, path_m, force])
        np.savetxt(
            tmp_path / "iso.csv",
            rows,
            delimiter=",",
            header="time_s,activation,path_length_m,force_n",
            comments="",
        )

    write(np.zeros_like(t))
    path = write_fit(
        tmp_path,
        "  - {name: iso, muscle: brachialis, data: iso.csv}\n",
        "  - {name: globals.specific_tension_n_per_cm2, lower: 15, upper: 50, start: 25}\n"
        "  - {name: muscle.pcsa_cm2, lower: 3, upper: 12, start: 6}\n",
    )
    fit = load_fit(path)
    pcsa = 228.67132867132867 / 31.8
    clean = model_forces(make_fit_payload(fit), [31.8, pcsa])[0]
    write(clean + np.random.default_rng(5).normal(0, 1.0, t.size))
    result = fit_to_data(load_fit(path), None, client=client)
    assert set(result.unidentifiable) == {"globals.specific_tension_n_per_cm2", "muscle.pcsa_cm2"}
    # the product is still determined
    assert result.estimate[0] * result.estimate[1] == pytest.approx(31.8 * pcsa, rel=0.01)


def _cannot_run(payload, values):
    return None, "SimulationError: the state is not finite at t = 0.05 s"


class _FailingClient:
    """A Dask client whose evaluations fail after the first ``after`` (the model stops running)."""

    def __init__(self, real, after: int) -> None:
        self.real, self.after, self.submitted = real, after, 0

    def scatter(self, *args, **kwargs):
        return self.real.scatter(*args, **kwargs)

    def submit(self, function, *args, **kwargs):
        self.submitted += 1
        return self.real.submit(_cannot_run if self.submitted > self.after else function, *args, **kwargs)

    def cancel(self, futures):
        return self.real.cancel(futures)


def test_a_diverging_run_keeps_the_best_point_and_says_so(tmp_path, client):
    fit = synthetic_fibre_fit(tmp_path / "d", 0, 0.002, {k: v * 1.3 for k, v in TRUTH.items()})
    out = tmp_path / "out"
    with pytest.raises(FitError, match=r"diverged.*not finite.*best point so far") as info:
        fit_to_data(fit, out, client=_FailingClient(client, 6))
    assert "\n" not in str(info.value)
    results = json.loads((out / "results.json").read_text())
    assert results["status"] == "failed"
    best = json.loads((out / "best.json").read_text())
    assert best["cost"] == pytest.approx(results["cost"])
    assert (out / "report.md").is_file() and (out / "fitted_fiber_types.yaml").is_file()
    # the folder is not overwritten by another fit
    before = (out / "results.json").read_bytes()
    with pytest.raises(FitError, match="already holds a fit"):
        fit_to_data(fit, out, client=client)
    assert (out / "results.json").read_bytes() == before


def test_ctrl_c_writes_the_best_point_so_far(tmp_path, client):
    fit = synthetic_fibre_fit(tmp_path / "c", 0, 0.002, {k: v * 0.7 for k, v in TRUTH.items()})

    def progress(p):
        if p.evaluations >= 8:
            raise KeyboardInterrupt

    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        fit_to_data(fit, out, client=client, progress=progress)
    results = json.loads((out / "results.json").read_text())
    assert results["status"] == "interrupted"
    start_cost = 0.5 * float(
        np.sum(fit_model.evaluate(make_fit_payload(fit), [p.start for p in fit.parameters])[0] ** 2)
    )
    assert results["cost"] <= start_cost
    assert "interrupted" in (out / "report.md").read_text()


def test_multi_start_and_outputs(tmp_path, client):
    fit = synthetic_fibre_fit(tmp_path / "m", 2, 0.002, {k: v * 1.3 for k, v in TRUTH.items()})
    out = tmp_path / "out"
    result = fit_to_data(fit, out, client=client, starts=3)
    assert len(result.starts) == 3 and result.status == "converged"
    for name in (
        "results.json",
        "report.md",
        "estimates.csv",
        "correlation.csv",
        "fit_tetanus.png",
        "fit_tetanus.svg",
    ):
        assert (out / name).stat().st_size > 0, name
    # the fitted database loads and holds the estimates, its comments record the fit
    from vm_studio.model.storage import load_fiber_db

    db = load_fiber_db(out / "fitted_fiber_types.yaml")
    values = db.type_by_name("F").values
    assert values["tf1_ms"] == pytest.approx(result.estimate[0], rel=1e-12)
    assert (
        "Fitted by vm-studio fit" in values["comments"]
        and fit.experiments[0].data_sha256[:16] in values["comments"]
    )
    scores = result.experiments[0]
    assert scores["rmse_f0"] == pytest.approx(NOISE_F0, rel=0.2) and scores["r2"] > 0.99
    assert not list(out.glob(".*.tmp"))


def test_a_parameter_the_data_do_not_depend_on_is_reported(tmp_path, client):
    """At L0 the effective length stays 1, so nf1 (nf = nf0 + nf1 (1/L_eff - 1), spec 1.1 item 6) has no
    effect, and the isolated-fibre frequency is in units of f0.5, so f0.5 has none either."""
    fit = synthetic_fibre_fit(tmp_path, 4, 0.004, dict(TRUTH))
    text = fit.path.read_text().replace(
        "parameters:\n",
        "parameters:\n  - {name: fiber_type.F.nf1, lower: 1, upper: 6, start: 3}\n"
        "  - {name: fiber_type.F.f_half_pps, lower: 10, upper: 40, start: 25}\n",
    )
    fit.path.write_text(text)
    result = fit_to_data(load_fit(fit.path), None, client=client)
    reasons = result.statistics["unidentifiable_reason"]
    assert reasons == {
        "fiber_type.F.nf1": "the data do not depend on it",
        "fiber_type.F.f_half_pps": "the data do not depend on it",
    }
    assert np.all(np.isfinite(result.ci95[2:]))  # the others keep their intervals


def test_fibre_evaluations_are_the_bits_of_the_core_run(tmp_path):
    """Recorded on the integration grid, the model's force is simulate_fiber's on that grid (fiber-test)."""
    from vm_studio.core import simulate_fiber
    from vm_studio.model.compile import compile_fiber
    from vm_studio.model.storage import load_fiber_db

    fit = synthetic_fibre_fit(tmp_path, 0, 0.0001, dict(TRUTH))
    force = model_forces(make_fit_payload(fit), [25.0, 30.0])[0]
    db = load_fiber_db(HUMAN)
    index = db.type_index("F")
    db.set_type_value(index, "tf1_ms", 25.0)
    db.set_type_value(index, "tf3_ms", 30.0)
    t, f, length = fibre_protocol(0.0001)
    expected = simulate_fiber(compile_fiber(db, "F", 1.3), t, f, length)["force_F0"]
    np.testing.assert_array_equal(force, expected)


def test_a_scaled_f_half_moves_the_time_constants_with_it(tmp_path, client):
    """scaled.F.f_half_pps sets f0.5 with the scaling of spec 2.3 (Tf1..Tf4 divided by the ratio), the one
    way f0.5 acts on the isolated-fibre protocol."""
    t, f, length = fibre_protocol(0.002)
    write_fibre_csv(tmp_path / "tetanus.csv", t, f, length, np.zeros_like(t))
    path = write_fit(
        tmp_path,
        "  - {name: tetanus, fiber_type: F, data: tetanus.csv}\n",
        "  - {name: scaled.F.f_half_pps, lower: 10, upper: 40, start: 16}\n",
    )
    clean = model_forces(make_fit_payload(load_fit(path)), [25.0])[0]
    write_fibre_csv(
        tmp_path / "tetanus.csv", t, f, length, clean + np.random.default_rng(8).normal(0, 0.01, t.size)
    )
    result = fit_to_data(load_fit(path), tmp_path / "out", client=client)
    lo, hi = result.ci95[0]
    assert lo <= 25.0 <= hi and hi - lo < 1.0
    from vm_studio.model.storage import load_fiber_db

    fitted = load_fiber_db(tmp_path / "out" / "fitted_fiber_types.yaml").type_by_name("F").values
    ratio = result.estimate[0] / 20.0
    assert fitted["f_half_pps"] == pytest.approx(result.estimate[0])
    assert fitted["tf1_ms"] == pytest.approx(20.6 / ratio) and fitted["tf4_ms"] == pytest.approx(15.1 / ratio)


def _example(name: str):
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, REPO / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_examples_recover_their_values(tmp_path, client):
    fast = _example("fit_fast_type_twitch_tetani")
    (tmp_path / "f").mkdir()
    result = fit_to_data(fast.write_recordings(tmp_path / "f"), tmp_path / "fast", client=client)
    ci = result.ci95
    assert result.status == "converged" and not result.unidentifiable
    assert sum(ci[j, 0] <= v <= ci[j, 1] for j, v in enumerate(fast.TRUTH.values())) >= 5
    np.testing.assert_allclose(result.estimate, list(fast.TRUTH.values()), rtol=0.03)
    muscle = _example("fit_muscle_force_length")
    (tmp_path / "m").mkdir()
    path, truth = muscle.write_recordings(tmp_path / "m")
    result = fit_to_data(path, tmp_path / "muscle", client=client)
    np.testing.assert_allclose(result.estimate, list(truth.values()), rtol=1e-3)
    from vm_studio.model import derived
    from vm_studio.model.storage import load_muscle_db

    fitted = load_muscle_db(tmp_path / "muscle" / "fitted_muscles.yaml").muscle("brachialis")
    assert derived.pcsa_cm2(fitted) == pytest.approx(result.estimate[0])
    assert (
        fitted.path_lmax_cm == pytest.approx(result.estimate[1])
        and "Fitted by vm-studio fit" in fitted.comments
    )


def test_evaluations_and_outputs_leave_the_loaded_databases_unchanged(tmp_path, client):
    t = np.round(np.arange(0.0, 0.1 + 1e-12, 0.002), 9)
    rows = np.column_stack([t, np.where(t >= 0.02, 1.0, 0.0), np.full_like(t, 0.13), np.zeros_like(t)])
    np.savetxt(
        tmp_path / "iso.csv",
        rows,
        delimiter=",",
        header="time_s,activation,path_length_m,force_n",
        comments="",
    )
    path = write_fit(
        tmp_path,
        "  - {name: iso, muscle: brachialis, data: iso.csv}\n",
        "  - {name: globals.specific_tension_n_per_cm2, lower: 15, upper: 50, start: 25}\n"
        "  - {name: fiber_type.F.tf1_ms, lower: 5, upper: 50, start: 30}\n",
    )
    fit = load_fit(path)
    payload = make_fit_payload(fit)
    first = model_forces(payload, [31.8, 20.6])[0]
    model_forces(payload, [20.0, 40.0])
    np.testing.assert_array_equal(model_forces(payload, [31.8, 20.6])[0], first)  # no memory of other points
    fit_to_data(fit, tmp_path / "out", client=client)
    assert fit.fiber_db.globals["specific_tension_n_per_cm2"] == 31.8
    assert fit.muscle_db.fiber_db.type_by_name("F").values["tf1_ms"] == 20.6
