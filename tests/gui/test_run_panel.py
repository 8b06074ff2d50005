"""The muscle editor's run panel: its numbers are MuscleBlock.simulate's, its exports carry units, and a
bad trace or an invalid muscle is refused with the previous state kept."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_all

from vm_studio.core import MuscleBlock
from vm_studio.core.signals import linear, read_spec, time_grid
from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MuscleEditor
from vm_studio.gui.plot_exports import export_svg
from vm_studio.model import run_traces as rt
from vm_studio.model.compile import compile_muscle


@pytest.fixture
def editor(qtbot, tmp_path):
    folder = copy_all(tmp_path)
    widget = MuscleEditor(MuscleDocument.open(folder / "human_arm.yaml"))
    qtbot.addWidget(widget)
    widget.resize(1400, 900)
    widget.show()
    widget.select_muscle(widget.document.db.muscle_index("brachialis"))
    widget.tabs.setCurrentWidget(widget.run_panel)
    yield widget
    widget.run_panel.runner.wait()
    widget.force_plots.runner.wait()


def run_and_wait(qtbot, panel) -> rt.RunOutcome:
    with qtbot.waitSignal(panel.run_finished, timeout=120000) as blocker:
        assert panel.run(), panel.last_message
    return blocker.args[0]


def test_run_tab_sits_beside_the_issues(editor):
    tabs = [editor.tabs.tabText(i) for i in range(editor.tabs.count())]
    assert "Run" in tabs and editor.tabs.indexOf(editor.run_panel) == tabs.index("Run")


def test_force_equals_muscle_block_simulate(qtbot, editor):
    panel = editor.run_panel
    assert panel.activation_editor.set_spec(
        rt.shape("ramp", start_value=0.0, end_value=0.8, start_s=0.05, end_s=0.3)
    )
    assert panel.path_editor.set_spec(
        rt.shape("sine", offset=0.14, amplitude=0.005, frequency_hz=3.0, phase_deg=0)
    )
    panel.duration_spin.setValue(0.6)
    panel.dt_spin.setValue(0.0005)
    panel.interpolation_combo.setCurrentIndex(panel.interpolation_combo.findData("hold"))
    outcome = run_and_wait(qtbot, panel)
    t = time_grid(0.6, 0.0005)
    activation = np.interp(t, [0.05, 0.3], [0.0, 0.8])
    path = 0.14 + 0.005 * np.sin(2 * np.pi * 3.0 * t)
    params = compile_muscle(editor.document.db, "brachialis")
    expected = MuscleBlock(params, dt=0.0005, scheme="auto").simulate(
        t, activation, path, internals=True, interpolation="hold"
    )
    np.testing.assert_array_equal(outcome.time_s, t)
    np.testing.assert_allclose(outcome.force_n, expected.force_n, rtol=0, atol=1e-12)
    np.testing.assert_allclose(outcome.force_f0, expected.force_f0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(outcome.fascicle_length_l0, expected.fascicle_length_l0, atol=1e-15)
    np.testing.assert_allclose(outcome.af, expected.af, atol=1e-15)
    np.testing.assert_allclose(outcome.f_env, expected.f_env, atol=1e-15)
    assert outcome.force_n.max() > 50.0  # a real contraction, not zeros
    # the plot shows those numbers, and its right axis reads F0 (no SI prefix)
    _x, y = panel.force_plot.plot_item.listDataItems()[0].getData()
    np.testing.assert_allclose(y, expected.force_n, atol=1e-12)
    right = panel.force_plot.plot_item.getAxis("right")
    assert right.labelUnits == "F0" and right.scale == pytest.approx(1.0 / params.f0_n)
    assert right.autoSIPrefixScale == 1.0


def test_long_run_in_pieces_is_one_call(qtbot, editor, monkeypatch):
    monkeypatch.setattr(rt, "PIECE_ROWS", 137)
    panel = editor.run_panel
    panel.activation_editor.set_spec(rt.shape("step", before=0.0, after=1.0, at_s=0.02))
    panel.duration_spin.setValue(0.5)
    outcome = run_and_wait(qtbot, panel)
    t = time_grid(0.5, 0.001)
    params = compile_muscle(editor.document.db, "brachialis")
    path = panel.path_editor.spec.param("value")
    expected = MuscleBlock(params, dt=0.001).simulate(t, np.where(t >= 0.02, 1.0, 0.0), path)
    np.testing.assert_array_equal(outcome.force_n, expected.force_n)


def test_csv_trace_is_read_like_the_command_line(qtbot, editor, tmp_path):
    trace = tmp_path / "activation.csv"
    trace.write_text("time_s,value\n0,0\n0.1,0.2\n0.25,0.9\n0.4,0.1\n")
    panel = editor.run_panel
    assert panel.activation_editor.load_csv(str(trace))
    panel.duration_spin.setValue(0.5)
    outcome = run_and_wait(qtbot, panel)
    t = time_grid(0.5, 0.001)
    params = compile_muscle(editor.document.db, "brachialis")
    expected = MuscleBlock(params, dt=0.001).simulate(
        t, linear(read_spec(str(trace), "a"), t), panel.path_editor.spec.param("value")
    )
    np.testing.assert_allclose(outcome.force_n, expected.force_n, atol=1e-12)


def test_fes_run_uses_the_stimulus(qtbot, editor):
    editor.set_recruitment_mode("fes")
    panel = editor.run_panel
    assert panel.stimulus_editor.isVisibleTo(panel)
    panel.activation_editor.set_spec(rt.constant(0.6))
    panel.stimulus_editor.set_spec(rt.shape("step", before=10.0, after=30.0, at_s=0.2))
    panel.duration_spin.setValue(0.4)
    outcome = run_and_wait(qtbot, panel)
    t = time_grid(0.4, 0.001)
    params = compile_muscle(editor.document.db, "brachialis")
    expected = MuscleBlock(params, dt=0.001).simulate(
        t, 0.6, panel.path_editor.spec.param("value"), np.where(t >= 0.2, 30.0, 10.0)
    )
    np.testing.assert_allclose(outcome.force_n, expected.force_n, atol=1e-12)
    np.testing.assert_array_equal(outcome.stimulus_pps, np.where(t >= 0.2, 30.0, 10.0))


def test_traces_csv_has_units_in_its_header(qtbot, editor, tmp_path):
    panel = editor.run_panel
    panel.duration_spin.setValue(0.2)
    outcome = run_and_wait(qtbot, panel)
    target = tmp_path / "run.csv"
    assert panel.export_traces(target)
    with target.open() as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert header[:7] == [
        "time_s",
        "activation",
        "path_length_m",
        "force_N",
        "force_F0",
        "fascicle_length_L0",
        "fascicle_velocity_L0_per_s",
    ]
    assert "Af_S1" in header and "f_env_F5_f05" in header
    assert len(rows) == len(outcome.time_s) + 1
    force = np.array([float(r[header.index("force_N")]) for r in rows[1:]])
    np.testing.assert_array_equal(force, outcome.force_n)
    # every plot exports CSV (units in the header), PNG and SVG
    plot_csv = tmp_path / "force.csv"
    panel.force_plot.export_csv(plot_csv)
    assert plot_csv.read_text().splitlines()[0] == "force: time (s),force: force (N)"
    panel.force_plot.export_png(tmp_path / "force.png", 2)
    export_svg(panel.af_plot, tmp_path / "af.svg")
    assert (tmp_path / "force.png").stat().st_size > 5000
    svg = (tmp_path / "af.svg").read_text()
    assert "<svg" in svg[:2000] and svg.count("<polyline") + svg.count("<path") > 5


def test_invalid_trace_is_refused_and_the_old_one_kept(qtbot, editor, tmp_path):
    panel = editor.run_panel
    editor_a = panel.activation_editor
    before = editor_a.spec
    assert not editor_a.enter("after", "1.5")  # a step to 150 %: a percentage is not a fraction
    assert editor_a.spec == before
    assert "activation must lie in [0, 1]" in panel.last_message and "kept" in panel.last_message
    assert editor_a.fields["step"]["after"].text() == "1"
    assert not editor_a.enter("at_s", "soon")
    assert "must be a number" in panel.last_message and editor_a.spec == before
    bad = tmp_path / "bad.csv"
    bad.write_text("t,a\n0,1\n")
    assert not editor_a.load_csv(str(bad))
    assert "time_s,value" in panel.last_message and editor_a.spec == before
    ramp_back = rt.shape("ramp", start_value=0, end_value=1, start_s=0.5, end_s=0.2)
    assert not editor_a.set_spec(ramp_back) and editor_a.spec == before


def test_run_refuses_out_of_range_path_and_keeps_the_plots(qtbot, editor):
    panel = editor.run_panel
    panel.duration_spin.setValue(0.1)
    first = run_and_wait(qtbot, panel)
    assert panel.path_editor.set_spec(rt.constant(0.01))  # positive, but shorter than the muscle allows
    assert not panel.run()
    assert "outside this muscle's range" in panel.last_message
    assert panel.last_outcome is first
    _x, y = panel.force_plot.plot_item.listDataItems()[0].getData()
    np.testing.assert_array_equal(y, first.force_n)


def test_invalid_muscle_is_refused_with_the_validation_message(qtbot, editor):
    from vm_studio.model import validation

    row = editor.current_row()
    editor.document.db.muscles[row].ur = 1.5  # an error the sheet refuses (a file can carry it)
    expected = validation.muscle_errors_for(editor.document.db, row)
    assert expected
    assert not editor.run_panel.run()
    message = editor.run_panel.last_message
    assert message.startswith("brachialis cannot be run until its errors are fixed")
    assert expected[0].message.split(" (")[0][:40] in message
    assert not editor.run_panel.runner.is_busy()


def test_cancel_keeps_the_previous_run(qtbot, editor, monkeypatch):
    monkeypatch.setattr(rt, "PIECE_ROWS", 50)
    panel = editor.run_panel
    panel.duration_spin.setValue(0.1)
    first = run_and_wait(qtbot, panel)
    panel.duration_spin.setValue(5.0)
    with qtbot.waitSignal(panel.run_finished, timeout=120000) as blocker:
        assert panel.run()
        assert panel.cancel_button.isEnabled()
        panel.cancel()
    cancelled = blocker.args[0]
    assert cancelled.cancelled_at_s is not None and cancelled.cancelled_at_s < 5.0
    assert panel.last_outcome is first
    assert "cancelled" in panel.last_message
    assert panel.run_button.isEnabled() and not panel.cancel_button.isEnabled()


def test_run_panel_and_unit_counts_fit_1024_by_700(qtbot, tmp_path):
    from fiber_fixtures import temp_settings
    from test_small_window import SIZE, check_layout, settle

    from vm_studio.gui.main_window import MainWindow

    folder = copy_all(tmp_path)
    window = MainWindow(settings=temp_settings(tmp_path))
    window.ask_unsaved = lambda docs: "discard"
    qtbot.addWidget(window)
    window.open_initial(folder / "human.yaml", folder / "human_arm.yaml")
    window.resize(SIZE)
    window.show()
    qtbot.waitExposed(window)
    editor = window.muscle_editor
    window.tabs.setCurrentWidget(editor)
    editor.select_muscle(2)
    editor.tabs.setCurrentWidget(editor.run_panel)
    panel = editor.run_panel
    panel.duration_spin.setValue(0.3)
    run_and_wait(qtbot, panel)
    settle(qtbot, window)
    check_layout(window, "muscles / run")
    for button in (panel.run_button, panel.cancel_button, panel.export_button):
        assert button.width() >= button.sizeHint().width() - 1, button.text()
    editor.tabs.setCurrentWidget(editor.unit_count_figure)
    settle(qtbot, window)
    check_layout(window, "muscles / units 2/5/10")
    window.fiber_editor.curves.runner.wait()
    editor.force_plots.runner.wait()


def test_unit_count_figure_numbers(qtbot, editor):
    from vm_studio.gui.unit_count_figure import with_unit_count
    from vm_studio.model import recruitment

    figure = editor.unit_count_figure
    editor.tabs.setCurrentWidget(figure)
    db = editor.document.db
    muscle = db.muscles[editor.current_row()]
    for n in (2, 5, 10):
        data = figure.curves(n, False)
        # every unit fires at fmax at U = 1; the last unit is recruited at Ur
        assert data["effective"][-1] == pytest.approx(sum(c.fraction for c in muscle.composition.values()))
        copy = with_unit_count(muscle, db.fiber_db, n)
        assert all(c.n_units == n for c in copy.composition.values())
        thresholds = [u.threshold for u in recruitment.recruitment_order(copy, db.fiber_db)]
        assert thresholds[-1] == pytest.approx(
            muscle.ur * sum(c.fraction for c in muscle.composition.values())
        )
        root = figure.curves(n, True)
        k = np.searchsorted(data["u"], 0.25)
        np.testing.assert_allclose(
            root["effective"][k],
            figure.curves(n, False)["effective"][np.searchsorted(data["u"], 0.5)],
            atol=1e-12,
        )  # √0.25 = 0.5
    # with more units the √U input is closer to linear than U itself
    ten, ten_root = figure.curves(10, False), figure.curves(10, True)
    assert np.max(np.abs(ten_root["effective"] - ten["u"])) < np.max(np.abs(ten["effective"] - ten["u"]))
    assert [i.name() for i in figure.plots[5].plot_item.listDataItems()] == [
        "input U",
        "input √U",
        "identity",
    ]
    assert db.muscles[editor.current_row()].composition["S"].n_units == 5  # the muscle is unchanged


def test_choosing_shapes_and_files_in_the_editor(qtbot, editor, tmp_path, monkeypatch):
    from vm_studio.gui import trace_editor

    path_editor = editor.run_panel.path_editor
    base = path_editor.spec.param("value")
    combo = path_editor.shape_combo
    combo.setCurrentIndex(combo.findData("sine"))
    combo.activated.emit(combo.currentIndex())
    spec = path_editor.spec
    assert spec.shape == "sine" and spec.param("offset") == base  # about the current length
    assert 0 < spec.param("amplitude") < 0.1 * base
    assert path_editor.fields["sine"]["offset"].text() == f"{base:.10g}"
    trace = tmp_path / "path.csv"
    trace.write_text(f"time_s,value\n0,{base}\n1,{base * 1.02}\n")
    monkeypatch.setattr(trace_editor, "ask_csv_path", lambda parent, what: str(trace))
    combo.setCurrentIndex(combo.findData("csv"))
    combo.activated.emit(combo.currentIndex())
    assert path_editor.spec.shape == "csv" and path_editor.spec.csv_times_s == (0.0, 1.0)
    assert "path.csv (2 rows)" in path_editor.csv_label.text()
    monkeypatch.setattr(trace_editor, "ask_csv_path", lambda parent, what: None)  # cancelled
    combo.setCurrentIndex(combo.findData("step"))
    combo.activated.emit(combo.currentIndex())
    assert path_editor.spec.shape == "step"
    combo.setCurrentIndex(combo.findData("csv"))
    combo.activated.emit(combo.currentIndex())
    assert path_editor.spec.shape == "step" and combo.currentData() == "step"
