"""Live plots update in place (the same curve items and legend entries after an edit), recompute off the
GUI thread with newer requests superseding older ones, and recompute nothing while hidden."""

from __future__ import annotations

import shutil
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import Qt

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_db, make_editor

from vm_studio.gui import fiber_curves, muscle_force_plots, pcsa_editor
from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MuscleEditor
from vm_studio.gui.worker import JobCancelledError, LatestJobRunner

DATABASES = Path(__file__).resolve().parents[2] / "databases"


def snapshot(panel):
    """The curve items and the legend's sample and label items of a PlotPanel (objects, in order)."""
    items = list(panel.plot_item.listDataItems())
    legend = [(sample, label) for sample, label in panel.legend.items]
    return items, legend


def assert_same_objects(before, after, what: str) -> None:
    items_before, legend_before = before
    items_after, legend_after = after
    assert len(items_after) == len(items_before), f"{what}: curve count changed"
    assert all(a is b for a, b in zip(items_after, items_before, strict=True)), f"{what}: new curve items"
    assert len(legend_after) == len(legend_before), f"{what}: legend entry count changed"
    for (sample_a, label_a), (sample_b, label_b) in zip(legend_after, legend_before, strict=True):
        assert sample_a is sample_b and label_a is label_b, f"{what}: legend rebuilt"


@pytest.fixture
def fibre_editor(qtbot, tmp_path):
    editor = make_editor(qtbot, copy_db(tmp_path, "human.yaml"))
    editor.curves.protocol_combo.setCurrentIndex(0)  # tetanus
    assert editor.curves.wait(60000)
    yield editor
    editor.curves.wait()


@pytest.fixture
def muscle_editor(qtbot, tmp_path: Path) -> MuscleEditor:
    for name in ("human.yaml", "human_arm.yaml"):
        shutil.copy(DATABASES / name, tmp_path / name)
    widget = MuscleEditor(MuscleDocument.open(tmp_path / "human_arm.yaml"))
    qtbot.addWidget(widget)
    widget.resize(1400, 900)
    widget.show()
    widget.select_muscle(0)
    yield widget
    widget.force_plots.runner.wait()
    widget.pcsa_editor.plot_runner.wait()


def set_coefficient(editor, key: str, type_index: int, text: str) -> None:
    model = editor.coefficient_model
    assert model.setData(model.index(model.row_of(key), type_index), text, Qt.ItemDataRole.EditRole)


def test_a_fibre_edit_updates_the_curves_in_place(qtbot, fibre_editor) -> None:
    curves = fibre_editor.curves
    before = {panel.title: snapshot(panel) for panel in curves.plots}
    assert len(before[curves.fl_plot.title][0]) == 3 and len(before[curves.protocol_plot.title][0]) == 12
    fl_before = curves.fl_plot.plot_item.listDataItems()[1].getData()[1].copy()
    with qtbot.waitSignal(curves.protocol_drawn, timeout=20000):
        set_coefficient(fibre_editor, "omega", 1, "0.5")  # type S: a narrower FL curve
    assert curves.wait()
    fl_after = curves.fl_plot.plot_item.listDataItems()[1].getData()[1]
    assert not np.allclose(fl_after, fl_before)  # the new data is shown ...
    for panel in curves.plots:  # ... by the same items, with the same legend entries
        assert_same_objects(before[panel.title], snapshot(panel), panel.title)
    assert [label.text for _, label in curves.fl_plot.legend.items] == ["SS", "S", "F"]
    assert [label.text for _, label in curves.fv_plot.legend.items] == ["SS", "S", "F"]


def test_a_muscle_edit_updates_the_motor_unit_and_force_plots_in_place(qtbot, muscle_editor) -> None:
    editor = muscle_editor
    pcsa, force = editor.pcsa_editor, editor.force_plots
    editor.tabs.setCurrentWidget(pcsa)
    qtbot.waitUntil(lambda: len(pcsa.envelope_plot.plot_item.listDataItems()) > 0, timeout=5000)
    assert pcsa.plot_runner.wait()
    before = [snapshot(pcsa.envelope_plot), snapshot(pcsa.activation_plot)]
    envelope_before = pcsa.envelope_plot.plot_item.listDataItems()[-1].getData()[1].copy()
    editor.set_cell(0, "ur", "0.6")
    qtbot.waitUntil(
        lambda: (
            not pcsa.plots_updating()
            and not np.array_equal(
                pcsa.envelope_plot.plot_item.listDataItems()[-1].getData()[1], envelope_before
            )
        ),
        timeout=5000,
    )
    assert_same_objects(before[0], snapshot(pcsa.envelope_plot), "Fig. 2")
    assert_same_objects(before[1], snapshot(pcsa.activation_plot), "Fig. 6")

    editor.tabs.setCurrentWidget(force)
    qtbot.waitUntil(lambda: force.last_result is not None and not force.is_updating(), timeout=30000)
    assert force.last_error is None
    panels = (force.ramp_plot, force.time_plot, force.length_plot)
    before = [snapshot(p) for p in panels]
    first = force.last_result
    editor.set_cell(0, "mass_g", repr(2 * editor.document.db.muscles[0].mass_g))
    qtbot.waitUntil(lambda: force.last_result is not first and not force.is_updating(), timeout=30000)
    assert force.last_result.tetanus_force_n.max() == pytest.approx(2 * first.tetanus_force_n.max(), rel=1e-3)
    for panel, old in zip(panels, before, strict=True):
        assert_same_objects(old, snapshot(panel), panel.title)


def test_a_hidden_fibre_plot_recomputes_only_when_shown(qtbot, fibre_editor, monkeypatch) -> None:
    curves = fibre_editor.curves
    calls = {"static": 0, "protocol": 0}
    static, protocol = fiber_curves.static_curves, fiber_curves.run_protocol

    def counting_static(*args, **kwargs):
        calls["static"] += 1
        return static(*args, **kwargs)

    def counting_protocol(*args, **kwargs):
        calls["protocol"] += 1
        return protocol(*args, **kwargs)

    monkeypatch.setattr(fiber_curves, "static_curves", counting_static)
    monkeypatch.setattr(fiber_curves, "run_protocol", counting_protocol)
    curves.hide()
    set_coefficient(fibre_editor, "omega", 1, "0.6")
    set_coefficient(fibre_editor, "omega", 1, "0.5")
    qtbot.wait(200)
    assert calls == {"static": 0, "protocol": 0}
    assert curves.is_stale()
    with qtbot.waitSignal(curves.protocol_drawn, timeout=20000):
        curves.show()
    assert curves.wait()
    assert calls == {"static": 1, "protocol": 1}  # one catch-up for both edits
    assert not curves.is_stale()
    x, y = curves.fl_plot.plot_item.listDataItems()[1].getData()
    assert y[np.argmin(abs(x - 0.8))] < 0.5  # type S's last omega is shown


def test_a_hidden_muscle_tab_recomputes_only_when_shown(qtbot, muscle_editor, monkeypatch) -> None:
    editor = muscle_editor
    pcsa, force = editor.pcsa_editor, editor.force_plots
    calls = {"force": 0, "recruitment": 0}
    compute, plot_data = muscle_force_plots.compute_force_curves, pcsa_editor.recruitment_plot_data

    def counting_force(*args, **kwargs):
        calls["force"] += 1
        return compute(*args, **kwargs)

    def counting_recruitment(*args, **kwargs):
        calls["recruitment"] += 1
        return plot_data(*args, **kwargs)

    monkeypatch.setattr(muscle_force_plots, "compute_force_curves", counting_force)
    monkeypatch.setattr(pcsa_editor, "recruitment_plot_data", counting_recruitment)
    editor.tabs.setCurrentWidget(editor.notes)  # neither plot tab shown
    qtbot.wait(100)
    calls.update(force=0, recruitment=0)
    fiber_db = editor.document.db.fiber_db
    s = fiber_db.type_index("S")
    for value in (2.1, 2.2):  # fibre-type edits reach the muscle editor's plots too
        fiber_db.set_type_value(s, "fmax_f05", value)
    editor.set_cell(0, "ur", "0.7")
    qtbot.wait(200)
    assert calls == {"force": 0, "recruitment": 0}
    assert force.is_stale() and pcsa.plots_stale()
    editor.tabs.setCurrentWidget(pcsa)
    qtbot.waitUntil(lambda: calls["recruitment"] == 1 and not pcsa.plots_updating(), timeout=5000)
    assert calls["force"] == 0
    editor.tabs.setCurrentWidget(force)
    qtbot.waitUntil(lambda: calls["force"] == 1 and not force.is_updating(), timeout=30000)
    assert force.last_result.settings.f0_n > 0 and not force.is_stale()


def test_a_newer_request_supersedes_a_running_one(qtbot) -> None:
    runner = LatestJobRunner()
    started, release = threading.Event(), threading.Event()
    seen_superseded: list[bool] = []

    def slow(tag: str, superseded=None):
        started.set()
        release.wait(5)
        if superseded():
            seen_superseded.append(True)
            raise JobCancelledError
        return tag

    results: list[str] = []
    runner.finished.connect(results.append)
    runner.submit_cancellable(slow, "first")
    assert started.wait(5)
    for tag in ("second", "third", "last"):
        runner.submit_cancellable(lambda t=tag, superseded=None: t)
    release.set()
    assert runner.wait(5000)
    assert seen_superseded == [True]  # the running job saw it was superseded and stopped
    assert results == ["last"]  # pending requests collapsed into the newest one
    runner.deleteLater()
