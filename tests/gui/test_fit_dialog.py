"""The editors' "Fit to data…" dialog (docs/fitting.md "In the editors"): the action follows the current
fibre type / muscle; recordings made by the core at known values are fitted in the dialog and the 95 %
intervals cover the truth; Apply is one undo step that Undo reverts; a bad CSV and bad bounds are refused
with a message and change nothing; Cancel stops the fit and keeps the best point; Save report writes the
CLI's folder.

The fits run on an in-process Dask client (threads) given to the dialog, as the study tests do.
"""

from __future__ import annotations

import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QCoreApplication, QEvent, QSettings

from vm_studio.gui.fit_dialog import FitDialog
from vm_studio.gui.main_window import MainWindow
from vm_studio.model import derived
from vm_studio.study import fit_model, fit_setup
from vm_studio.study.fit_model import make_fit_payload, model_forces

DATABASES = Path(__file__).resolve().parents[2] / "databases"
TRUTH = {"fiber_type.F.tf1_ms": 20.6, "fiber_type.F.tf3_ms": 28.2}
FIBRE_HEADER = "time_s,frequency_f05,length_l0,force_f0"
MUSCLE_HEADER = "time_s,activation,path_length_m,force_n"


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("dask.distributed")
    c = distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0")
    yield c
    c.close()


@pytest.fixture
def window(qtbot, tmp_path: Path) -> MainWindow:
    for name in ("human.yaml", "human_arm.yaml"):
        shutil.copy(DATABASES / name, tmp_path / name)
    w = MainWindow(QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(w)
    w.ask_unsaved = lambda docs: "discard"
    assert w.open_muscle_db(tmp_path / "human_arm.yaml")
    w.show()
    return w


def write_csv(path: Path, header: str, columns) -> Path:
    np.savetxt(path, np.column_stack(columns), delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def tetanus_csv(folder: Path, db, seed: int = 1) -> Path:
    """A 1.5 f0.5 tetanus of type F at L0 (0.02 to 0.15 s, every 2 ms): the core at TRUTH + 0.01 F0 noise
    (seed 1: its 95 % intervals cover the truth, as those of about 19 seeds in 20 do)."""
    t = np.round(np.arange(0.0, 0.3 + 1e-12, 0.002), 9)
    f = np.where((t >= 0.02) & (t < 0.15), 1.5, 0.0)
    path = write_csv(folder / "tetanus.csv", FIBRE_HEADER, [t, f, np.ones_like(t), 0 * t])
    candidates = {c.name: c for c in fit_setup.fiber_candidates(db, "F")}
    choices = [fit_setup.Choice(candidates[n], v, 5.0, 80.0) for n, v in TRUTH.items()]
    fit = fit_setup.build_fit("fiber", "F", db, None, [fit_setup.load_recording(path, "fiber")], choices)
    clean = model_forces(make_fit_payload(fit), list(TRUTH.values()))[0]
    noise = np.random.default_rng(seed).normal(0.0, 0.01, t.size)
    return write_csv(path, FIBRE_HEADER, [t, f, np.ones_like(t), clean + noise])


def fibre_dialog(window: MainWindow, client) -> FitDialog:
    window.tabs.setCurrentWidget(window.fiber_editor)
    window.fiber_editor.select_types([window.fiber_document.db.type_index("F")])
    assert window.fit_action.isEnabled()
    window.fit_action.trigger()
    dialog = window.fit_dialog
    assert isinstance(dialog, FitDialog) and dialog.isVisible() and dialog.target == "F"
    dialog.client = client
    return dialog


def edit(dialog: FitDialog, name: str, column: int, text: str) -> str:
    """Type ``text`` into a value cell of parameter ``name``; returns the cell's text afterwards."""
    item = dialog.parameter_table.item(dialog.row_of(name), column)
    item.setText(text)
    return dialog.parameter_table.item(dialog.row_of(name), column).text()


def run(dialog: FitDialog, qtbot) -> None:
    with qtbot.waitSignal(dialog.fit_done, timeout=120000):
        assert dialog.start_fit(), dialog.last_message


def test_the_fit_action_follows_the_current_fibre_type_and_muscle(window: MainWindow) -> None:
    window.tabs.setCurrentWidget(window.fiber_editor)
    window.fiber_editor.select_types([])
    window.fiber_editor.current_view().setCurrentIndex(
        window.fiber_editor.current_view().model().index(-1, -1)
    )
    window._update_fit_action()
    assert not window.fit_action.isEnabled()
    assert window.fit_action.toolTip() == "Select a fibre type (a column of the sheet) to fit"
    assert window.open_fit_dialog() is None
    window.fiber_editor.select_types([1])
    assert window.fit_action.isEnabled()
    assert window.fit_action.toolTip().endswith(
        f"fibre type {window.fiber_document.db.types[1].name} from recordings"
    )
    window.tabs.setCurrentWidget(window.muscle_editor)
    window.muscle_editor.select_muscle(2)
    name = window.muscle_document.db.muscles[2].name
    assert window.fit_action.isEnabled() and name in window.fit_action.toolTip()
    assert "Fit to data…" in [a.text().replace("&", "") for a in window.fit_menu.actions()]


def test_a_fibre_fit_recovers_the_truth_and_apply_is_one_undo_step(window, qtbot, client, tmp_path) -> None:
    db = window.fiber_document.db
    dialog = fibre_dialog(window, client)
    before = dict(db.type_by_name("F").values)
    assert dialog.add_recordings([tetanus_csv(tmp_path, db)])
    table = dialog.recording_table
    assert [table.item(0, k).text() for k in range(4)] == [
        "tetanus.csv",
        "151",
        "0 to 0.3",
        "time_s, frequency_f05, length_l0, force_f0",
    ]
    # the start is the editor's value; move it 30 % off the truth
    assert dialog.parameter_table.item(dialog.row_of("fiber_type.F.tf1_ms"), 3).text() == "20.6"
    dialog.set_ticked(list(TRUTH))
    for name, value in TRUTH.items():
        assert edit(dialog, name, 3, f"{value * 1.3:.4g}") == f"{value * 1.3:.4g}"
        edit(dialog, name, 4, "5")
        edit(dialog, name, 5, "80")
    run(dialog, qtbot)
    result = dialog.result
    assert result is not None and result.status == "converged", dialog.last_message
    for j, truth in enumerate(TRUTH.values()):
        assert result.ci95[j, 0] <= truth <= result.ci95[j, 1]
    view = dialog.results
    assert view.estimates.rowCount() == 2 and view.estimates.item(0, 1).text() == "ms"
    assert view.estimates.item(1, 0).text() == "Tf3"
    # the estimate and the interval to the standard error's second significant digit
    se = result.standard_error[0]
    decimals = 1 - int(np.floor(np.log10(se)))
    assert view.estimates.item(0, 3).text() == f"{result.estimate[0]:.{decimals}f}"
    low, high = view.estimates.item(0, 5).text().split(" to ")
    assert float(low) == pytest.approx(result.ci95[0, 0], abs=10.0**-decimals) and float(high) > float(low)
    assert view.estimates.item(0, 4).text() == f"{se:.2g}"
    assert float(view.experiments.item(0, 4).text()) > 0.99  # R²
    assert "Converged" in view.status_label.text() and not view.warning_label.isVisible()
    assert len(view.plot.curve_items()) == 2 and view.plot.plot_item.getAxis("left").labelUnits == "F0"
    table = dialog.parameter_table
    tips = [table.item(r, 1).toolTip() for r in range(table.rowCount()) if table.item(r, 1) is not None]
    assert "moves Tf1..Tf4 with it" in "\n".join(tips) and not re.search(r"\bspec \d", "\n".join(tips))
    steps = window.fiber_document.undo_stack.count()
    assert dialog.apply_button.isEnabled() and dialog.apply_estimates()
    assert window.fiber_document.undo_stack.count() == steps + 1
    assert not dialog.apply_button.isEnabled() and dialog.apply_button.text() == "Applied"
    values = db.type_by_name("F").values
    assert (values["tf1_ms"], values["tf3_ms"]) == tuple(result.estimate)
    window.fiber_document.undo_stack.undo()
    assert dict(db.type_by_name("F").values) == before
    window.fiber_document.undo_stack.redo()
    assert db.type_by_name("F").values["tf3_ms"] == result.estimate[1]
    # the report is the CLI's folder; a folder holding a fit is refused
    out = tmp_path / "report"
    assert dialog.save_report(out) and dialog.wait()
    assert (out / "report.md").is_file() and (out / "fitted_fiber_types.yaml").is_file()
    assert dialog.save_report(out) and dialog.wait()
    assert "already holds a fit" in dialog.last_message


def test_a_bad_csv_and_bad_bounds_are_refused_and_nothing_changes(window, qtbot, client, tmp_path) -> None:
    dialog = fibre_dialog(window, client)
    good = tetanus_csv(tmp_path, window.fiber_document.db)
    assert dialog.add_recordings([good])
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,frequency_f05,length_l0,force\n0,0,1,0\n0.1,1,1,0.5\n")
    assert not dialog.add_recordings([good, bad])  # all or nothing
    assert "bad.csv: column 'force' has no unit" in dialog.last_message
    assert len(dialog.recordings) == 1 and dialog.recording_table.rowCount() == 1
    name = "fiber_type.F.tf1_ms"
    assert edit(dialog, name, 4, "abc") == "10.3" and "'abc' is not a number" in dialog.last_message
    assert (
        edit(dialog, name, 4, "50") == "10.3"
        and "lower (50) must be below upper (41.2)" in dialog.last_message
    )
    assert edit(dialog, name, 4, "-3") == "10.3" and "Tf1 must be in [0.01, 10000] ms" in dialog.last_message
    assert edit(dialog, name, 3, "45") == "20.6" and "outside the bounds" in dialog.last_message
    assert edit(dialog, name, 4, "12") == "12" and dialog.last_message == ""
    assert not dialog.start_fit() and "tick at least one parameter" in dialog.last_message


def _slow_evaluate(payload, values):
    time.sleep(0.05)
    return fit_model.evaluate(payload, values)


class _SlowClient:
    """A Dask client whose evaluations take 50 ms more (time to press Cancel mid-fit)."""

    def __init__(self, real) -> None:
        self.real = real

    def scatter(self, *args, **kwargs):
        return self.real.scatter(*args, **kwargs)

    def submit(self, function, *args, **kwargs):
        return self.real.submit(_slow_evaluate, *args, **kwargs)

    def cancel(self, futures):
        return self.real.cancel(futures)


def test_cancel_stops_the_fit_and_keeps_the_best_point(window, qtbot, client, tmp_path) -> None:
    db = window.fiber_document.db
    dialog = fibre_dialog(window, _SlowClient(client))
    assert dialog.add_recordings([tetanus_csv(tmp_path, db)])
    dialog.set_ticked(list(TRUTH))
    for name, value in TRUTH.items():
        edit(dialog, name, 3, f"{value * 0.7:.4g}")
        edit(dialog, name, 4, "5")
    with qtbot.waitSignal(dialog.fit_done, timeout=120000):
        assert dialog.start_fit()
        assert dialog.cancel_button.isEnabled() and not dialog.fit_button.isEnabled()
        qtbot.waitUntil(lambda: "evaluations" in dialog.progress_label.text(), timeout=60000)
        evaluations = dialog.control.progress.evaluations
        dialog.cancel_button.click()
    result = dialog.result
    assert result.status == "cancelled" and result.evaluations <= evaluations + 3
    payload = make_fit_payload(dialog.fit)
    r0, _ = fit_model.evaluate(payload, [p.start for p in dialog.fit.parameters])
    assert result.cost <= 0.5 * float(r0 @ r0)
    assert dialog.results.status_label.text().startswith("Cancelled: the best point so far")
    assert dialog.apply_button.isEnabled() and dialog.fit_button.isEnabled()
    assert dialog.apply_estimates()
    assert db.type_by_name("F").values["tf1_ms"] == result.estimate[0]


def test_deleting_the_dialog_under_a_running_fit_stops_it(window, qtbot, client, tmp_path) -> None:
    dialog = fibre_dialog(window, _SlowClient(client))
    assert dialog.add_recordings([tetanus_csv(tmp_path, window.fiber_document.db)])
    dialog.set_ticked(list(TRUTH))
    assert dialog.start_fit()
    qtbot.waitUntil(lambda: "evaluations" in dialog.progress_label.text(), timeout=60000)
    control, job = dialog.control, dialog.runner._running
    dialog.deleteLater()  # as when the application quits: the dialog goes, unanswered
    QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)
    assert control.stop
    job.result(timeout=30)  # the fit's thread ends: the best point so far is its (dropped) result


def test_a_muscle_fit_recovers_pcsa_and_path_lmax_and_undo_restores_them(
    window, qtbot, client, tmp_path
) -> None:
    document = window.muscle_document
    db = document.db
    row = next(i for i, m in enumerate(db.muscles) if m.name == "brachialis")
    muscle = db.muscles[row]
    before = muscle.copy()
    truth = [derived.pcsa_cm2(muscle), float(muscle.path_lmax_cm)]
    t = np.round(np.arange(0.0, 0.3 + 1e-12, 0.002), 9)
    a = np.where(t >= 0.05, 1.0, 0.0)
    paths = [0.11, 0.13, 0.15, 0.16]
    files = [
        write_csv(
            tmp_path / f"path_{round(p * 1000)}mm.csv", MUSCLE_HEADER, [t, a, np.full_like(t, p), 0 * t]
        )
        for p in paths
    ]
    names = ["muscle.pcsa_cm2", "muscle.path_lmax_cm"]
    candidates = {c.name: c for c in fit_setup.muscle_candidates(db, "brachialis")}
    choices = [
        fit_setup.Choice(candidates[n], v, 2.0 if k == 0 else 13.0, 20.0)
        for k, (n, v) in enumerate(zip(names, truth, strict=True))
    ]
    recordings = [fit_setup.load_recording(f, "muscle") for f in files]
    fit = fit_setup.build_fit("muscle", "brachialis", db.fiber_db, db, recordings, choices)
    rng = np.random.default_rng(2)
    for f, p, force in zip(files, paths, model_forces(make_fit_payload(fit), truth), strict=True):
        write_csv(f, MUSCLE_HEADER, [t, a, np.full_like(t, p), force + rng.normal(0.0, 1.0, t.size)])

    window.tabs.setCurrentWidget(window.muscle_editor)
    window.muscle_editor.select_muscle(row)
    dialog = window.open_fit_dialog()
    assert dialog.kind == "muscle" and dialog.target == "brachialis"
    dialog.client = client
    assert dialog.add_recordings(files) and dialog.recording_table.rowCount() == 4
    assert dialog.parameter_table.item(dialog.row_of("muscle.pcsa_cm2"), 1).text() == "PCSA (tied)"
    dialog.set_ticked(names)
    edit(dialog, names[0], 3, f"{truth[0] * 0.8:.4g}")
    edit(dialog, names[1], 3, f"{truth[1] * 1.1:.4g}")
    edit(dialog, names[1], 5, "25")
    run(dialog, qtbot)
    result = dialog.result
    assert result.status == "converged", dialog.last_message
    for j, value in enumerate(truth):
        assert result.ci95[j, 0] <= value <= result.ci95[j, 1]
    assert dialog.results.plot.plot_item.getAxis("left").labelUnits == "N"
    experiments = dialog.results.experiments
    assert experiments.rowCount() == 4 and experiments.horizontalHeaderItem(3).text() == "RMSE (N)"
    assert float(experiments.item(0, 3).text()) == pytest.approx(1.0, rel=0.2)  # the noise, 1 N
    assert dialog.apply_estimates()
    assert derived.pcsa_cm2(db.muscles[row]) == pytest.approx(result.estimate[0])
    assert db.muscles[row].path_lmax_cm == result.estimate[1]
    window.undo_action.trigger()  # the muscle tab's stack: one step restores every value
    restored = db.muscles[row]
    assert (restored.mass_g, restored.path_lmax_cm) == (before.mass_g, before.path_lmax_cm)


def take_screenshots(out_dir: Path) -> list[Path]:
    """docs/screenshots/fit_dialog_*.png: the fast type fitted to the twitch and tetani of
    examples/fit_fast_type_twitch_tetani.py and brachialis to the force-length series of
    examples/fit_muscle_force_length.py, in dialogs of the main window at 1600 × 1000 and 1024 × 700, and
    the fibre fit with a dark palette. Run ``xvfb-run -a python tests/gui/test_fit_dialog.py OUT_DIR``."""
    import importlib.util
    import tempfile

    from dask.distributed import Client
    from PySide6.QtGui import QColor, QPalette

    from vm_studio.gui.app import application
    from vm_studio.gui.screenshot import _save, _settle

    def example(name: str):
        spec = importlib.util.spec_from_file_location(name, DATABASES.parent / "examples" / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    app = application()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix="vm-fit-shots-"))
    dask = Client(processes=False, n_workers=1, threads_per_worker=4, dashboard_address=":0")
    window = MainWindow(QSettings(str(scratch / "settings.ini"), QSettings.Format.IniFormat))
    window.ask_unsaved = lambda docs: "discard"
    window.open_initial()
    window.show()
    fast = example("fit_fast_type_twitch_tetani")
    (scratch / "fibre").mkdir()
    fast.write_recordings(scratch / "fibre")
    muscle = example("fit_muscle_force_length")
    (scratch / "muscle").mkdir()
    muscle.write_recordings(scratch / "muscle")
    saved = []

    def fitted(kind: str) -> FitDialog:
        if kind == "fiber":
            window.tabs.setCurrentWidget(window.fiber_editor)
            window.fiber_editor.select_types([window.fiber_document.db.type_index("F")])
        else:
            window.tabs.setCurrentWidget(window.muscle_editor)
            window.muscle_editor.select_muscle(window.muscle_document.db.muscle_index("brachialis"))
        _settle(app, 0.3)
        dialog = window.open_fit_dialog()
        dialog.client = dask
        if kind == "fiber":
            dialog.add_recordings(sorted((scratch / "fibre").glob("*.csv")))
            names = [f"fiber_type.F.{key}" for key in fast.TRUTH]
            dialog.set_ticked(names)
            for name, value in zip(names, fast.TRUTH.values(), strict=True):
                edit(dialog, name, 3, f"{value * 1.25:.4g}")
                edit(dialog, name, 4, "1" if "tf" in name else "0.5")
                edit(dialog, name, 5, "80" if "tf" in name else "8")
        else:
            dialog.add_recordings(sorted((scratch / "muscle").glob("*.csv")))
            dialog.set_ticked(["muscle.pcsa_cm2", "muscle.path_lmax_cm"])
            edit(dialog, "muscle.path_lmax_cm", 5, "20")
        dialog.start_fit()
        while dialog._running:
            _settle(app, 0.05)
        dialog.parameter_table.scrollToItem(
            dialog.parameter_table.item(dialog.row_of(names[0] if kind == "fiber" else "muscle.pcsa_cm2"), 0)
        )
        _settle(app, 0.6)
        return dialog

    for width, height in ((1600, 1000), (1024, 700)):
        window.resize(width, height)
        _settle(app, 0.4)
        for kind, label in (("fiber", "fibre"), ("muscle", "muscle")):
            dialog = fitted(kind)
            saved.append(_save(dialog, out / f"fit_dialog_{label}_{width}x{height}.png"))
            if width == 1024:  # the dialog over its main window, as on the screen
                geometry = window.frameGeometry()
                shot = app.primaryScreen().grabWindow(0, geometry.x(), geometry.y(), width, height)
                path = out / f"fit_dialog_{label}_window_{width}x{height}.png"
                shot.save(str(path), "PNG")
                saved.append(path)
            dialog.close()
            _settle(app, 0.3)
    window.resize(1600, 1000)
    palette = QPalette(QColor("#353535"))
    for role, colour in (
        (QPalette.ColorRole.Window, "#353535"),
        (QPalette.ColorRole.Base, "#252525"),
        (QPalette.ColorRole.AlternateBase, "#2d2d2d"),
        (QPalette.ColorRole.Text, "#e8e8e8"),
        (QPalette.ColorRole.WindowText, "#e8e8e8"),
        (QPalette.ColorRole.Button, "#353535"),
        (QPalette.ColorRole.ButtonText, "#e8e8e8"),
    ):
        palette.setColor(role, QColor(colour))
    app.setPalette(palette)
    dialog = fitted("fiber")
    saved.append(_save(dialog, out / "fit_dialog_fibre_dark.png"))
    dialog.close()
    window.close()
    _settle(app, 0.2)
    dask.close()
    return saved


if __name__ == "__main__":
    import sys

    take_screenshots(Path(sys.argv[1]))
