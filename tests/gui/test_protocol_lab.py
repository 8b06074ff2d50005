"""The fibre-type editor's protocol lab: its numbers are simulate_fiber's for the documented protocols,
settings are checked, and every plot exports."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_all

from vm_studio.core import simulate_fiber
from vm_studio.gui.document import FiberDocument
from vm_studio.gui.fiber_editor import FiberEditor
from vm_studio.gui.plot_exports import export_svg
from vm_studio.model import protocols as pr
from vm_studio.model.compile import compile_fiber

DT_S = 0.5e-3


@pytest.fixture
def editor(qtbot, tmp_path):
    folder = copy_all(tmp_path)
    widget = FiberEditor(FiberDocument.open(folder / "human.yaml"))
    widget.show_message_boxes = False
    qtbot.addWidget(widget)
    widget.resize(1400, 900)
    widget.show()
    widget.lower_tabs.setCurrentWidget(widget.lab)
    yield widget
    widget.lab.runner.wait()
    widget.curves.runner.wait()


def run(qtbot, lab, experiment: str, **settings) -> pr.LabResult:
    lab.set_experiment(experiment)
    for key, value in settings.items():
        assert lab.set_setting(experiment, key, value)
    with qtbot.waitSignal(lab.computed, timeout=120000) as blocker:
        lab.compute_now()
    lab.runner.wait()
    result = lab.last_result
    assert result is not None and result.experiment == experiment
    assert blocker.args[0] is result or blocker.args[0].experiment == experiment
    return result


def params_of(editor, name: str):
    return compile_fiber(editor.db, [t["name"] for t in editor.db.types].index(name), 1.3)


def test_tetanus_plateau_is_simulate_fibers(qtbot, editor):
    result = run(qtbot, editor.lab, "tetanus", frequency_f05=1.5, length_l0=1.1, on_s=0.8, total_s=1.0)
    t = np.round(np.arange(0.0, 1.0 + DT_S / 2, DT_S), 12)
    for name in ("SS", "S", "F"):
        force = simulate_fiber(params_of(editor, name), t, np.where(t < 0.8, 1.5, 0.0), 1.1)["force_F0"]
        plateau = force[np.flatnonzero(t < 0.8)[-1]]
        assert result.summary[name]["plateau F0"] == pytest.approx(plateau, abs=1e-12)
        curve = next(c for c in result.curves if c.name == name)
        np.testing.assert_allclose(curve.y, force, atol=1e-12)
    # the plot shows them
    items = editor.lab.plots["tetanus"].plot_item.listDataItems()
    assert [i.name() for i in items] == ["SS", "S", "F"]
    assert 0.5 < result.summary["F"]["plateau F0"] < 1.0


def test_twitch_peak_is_simulate_fibers(qtbot, editor):
    result = run(qtbot, editor.lab, "twitch", frequency_f05=2.0, length_l0=0.9, total_s=0.4)
    for name in ("S", "F"):
        params = params_of(editor, name)
        pulse = 1.0 / (2.0 * params.coefficients["f_half_pps"])  # one interpulse interval
        t = np.union1d(np.round(np.arange(0.0, 0.4 + DT_S / 2, DT_S), 12), [pulse])
        force = simulate_fiber(params, t, np.where(t < pulse, 2.0, 0.0), 0.9)["force_F0"]
        assert result.summary[name]["peak F0"] == pytest.approx(force.max(), abs=1e-12)
        assert result.summary[name]["at ms"] == pytest.approx(1000 * t[np.argmax(force)])
    # the fast type peaks earlier than the slow one
    assert result.summary["F"]["at ms"] < result.summary["S"]["at ms"]


def test_sag_shows_at_low_rates_only_for_the_fast_type(qtbot, editor):
    low = run(qtbot, editor.lab, "sag", frequency_f05=0.4, total_s=1.5)
    assert low.summary["F"]["sag %"] > 3.0
    assert low.summary["S"]["sag %"] == pytest.approx(0.0, abs=1e-9)  # aS1 = aS2: no sag element
    high = run(qtbot, editor.lab, "sag", frequency_f05=1.0)
    assert high.summary["F"]["sag %"] < 0.1


def test_yield_lowers_the_slow_types_force_during_lengthening(qtbot, editor):
    result = run(qtbot, editor.lab, "yield")
    s = result.summary["S"]
    assert s["end of stretch F0"] < 0.9 * s["without yield F0"]
    assert "without yield F0" not in result.summary["F"]  # cY = 0: nothing to compare


def test_force_length_and_velocity(qtbot, editor):
    editor.select_types([2])
    qtbot.waitUntil(lambda: editor.lab.selected == [2], timeout=2000)
    fl = run(qtbot, editor.lab, "force_length", frequencies_f05="0.5, 2", points=11)
    assert fl.summary["F"]["L at peak (0.5 f0.5)"] > fl.summary["F"]["L at peak (2 f0.5)"]
    assert [c.name for c in fl.curves] == ["passive", "F 0.5 f0.5", "F 2 f0.5"]
    fv = run(qtbot, editor.lab, "force_velocity", activations=[0.3, 0.8], points=9)
    for level in (0.3, 0.8):  # the frequency gives the asked Af in the isometric steady state
        assert fv.summary["F"][f"isometric F0 (Af {level:g})"] == pytest.approx(level, abs=0.01)
    curve = fv.curves[1]
    assert curve.y[0] < curve.y[len(curve.y) // 2] < curve.y[-1]  # shortening < isometric < lengthening


def test_bad_settings_are_refused_and_kept(qtbot, editor):
    lab = editor.lab
    assert not lab.set_setting("force_length", "frequencies_f05", "0.5, lots")
    assert lab.settings["force_length"]["frequencies_f05"] == (0.5, 1.0, 2.0)
    assert "Refused" in lab.message_label.text()
    assert not lab.set_setting("tetanus", "length_l0", 7.0)
    assert lab.settings["tetanus"]["length_l0"] == 1.0
    # a stretch past the fascicle's range is refused by the run, with the reason in the title
    lab.set_experiment("yield")
    assert lab.set_setting("yield", "velocity_l0_per_s", 10.0) and lab.set_setting("yield", "stretch_s", 1.0)
    with qtbot.waitSignal(lab.runner.failed, timeout=120000):
        lab.compute_now()
    lab.runner.wait()
    assert "over 2.5 L0" in lab.last_error
    assert "Not run" in lab.plots["yield"].title_label.full_text()


def test_invalid_fibre_type_is_not_run(qtbot, editor):
    lab = editor.lab
    lab.set_experiment("tetanus")
    col = [t["name"] for t in editor.db.types].index("F")
    editor.db.types[col]["af"] = -1.0  # an error the sheet refuses (a file can carry it)
    assert not lab.compute_now()
    assert lab.last_error.startswith("fix the errors first")
    assert "Not run" in lab.plots["tetanus"].title_label.full_text()


def test_lab_plots_export_csv_png_svg(qtbot, editor, tmp_path):
    run(qtbot, editor.lab, "tetanus")
    panel = editor.lab.plots["tetanus"]
    panel.export_csv(tmp_path / "tetanus.csv")
    panel.export_png(tmp_path / "tetanus.png", 2)
    export_svg(panel, tmp_path / "tetanus.svg")
    header = (tmp_path / "tetanus.csv").read_text().splitlines()[0]
    assert header.startswith("SS: time (s),SS: force (F0)")
    assert (tmp_path / "tetanus.png").stat().st_size > 5000
    assert "<svg" in (tmp_path / "tetanus.svg").read_text()[:2000]
    assert panel.svg_button.text() == "SVG…"


def test_lab_reruns_after_an_edit(qtbot, editor):
    lab = editor.lab
    before = run(qtbot, lab, "tetanus", frequency_f05=1.0)
    col = [t["name"] for t in editor.db.types].index("F")
    with qtbot.waitSignal(lab.computed, timeout=30000):
        assert editor.request_edit(col, "af", "0.7")  # an undoable edit of the coefficient sheet
    lab.runner.wait()
    assert editor.db.types[col]["af"] == 0.7
    assert lab.last_result.summary["F"]["plateau F0"] != before.summary["F"]["plateau F0"]


def test_protocol_lab_fits_1024_by_700(qtbot, tmp_path):
    from fiber_fixtures import temp_settings
    from test_small_window import SIZE, check_layout, settle

    from vm_studio.gui.main_window import MainWindow

    folder = copy_all(tmp_path)
    window = MainWindow(settings=temp_settings(tmp_path))
    window.fiber_editor.show_message_boxes = False
    window.ask_unsaved = lambda docs: "discard"
    qtbot.addWidget(window)
    window.open_initial(folder / "human.yaml", folder / "human_arm.yaml")
    window.resize(SIZE)
    window.show()
    qtbot.waitExposed(window)
    fiber = window.fiber_editor
    window.tabs.setCurrentWidget(fiber)
    fiber.lower_tabs.setCurrentWidget(fiber.lab)
    for experiment in ("yield", "force_velocity"):
        run(qtbot, fiber.lab, experiment)
        settle(qtbot, window)
        check_layout(window, f"fibre types / protocol lab / {experiment}")
    fiber.curves.runner.wait()
    window.muscle_editor.force_plots.runner.wait()
