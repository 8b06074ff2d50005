"""Live force of the selected muscle: core simulations off the GUI thread, plots with units, CSV/PNG
export."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import pytest

from vm_studio.gui.document import MuscleDocument
from vm_studio.gui.muscle_editor import MuscleEditor
from vm_studio.model import derived

DATABASES = Path(__file__).resolve().parents[2] / "databases"


@pytest.fixture
def editor(qtbot, tmp_path: Path) -> MuscleEditor:
    for name in ("human.yaml", "human_arm.yaml"):
        shutil.copy(DATABASES / name, tmp_path / name)
    widget = MuscleEditor(MuscleDocument.open(tmp_path / "human_arm.yaml"))
    qtbot.addWidget(widget)
    widget.resize(1400, 900)
    widget.show()
    widget.tabs.setCurrentWidget(widget.force_plots)
    return widget


def wait_result(qtbot, plots, previous=None):
    plots.runner.wait()
    qtbot.waitUntil(
        lambda: (
            plots.last_result is not None and plots.last_result is not previous and not plots.runner.is_busy()
        ),
        timeout=20000,
    )
    return plots.last_result


def test_force_of_selected_muscle(editor: MuscleEditor, qtbot, tmp_path: Path) -> None:
    db = editor.document.db
    row = db.muscle_index("biceps_long")
    editor.select_muscle(row)
    plots = editor.force_plots
    assert plots.compute_now()
    result = wait_result(qtbot, plots)
    m = db.muscles[row]
    f0 = derived.f0_n(m, db.fiber_db)
    s = result.settings
    assert s.path_length_cm == pytest.approx(m.l0_cm + m.l0t_cm)  # auto path length
    # the activation ramp runs 0 -> 1; force starts at the passive level and rises
    assert result.ramp_activation[0] == 0.0 and result.ramp_activation[-1] == pytest.approx(1.0)
    assert result.ramp_force_n[0] < 0.01 * f0 and result.ramp_force_n[-1] > 0.7 * f0
    # tetanus at U = 1 approaches VM's steady ~0.95 F0 (spec 8.3: fmax = 2 gives 0.947 F0 at L0)
    assert 0.85 * f0 < result.tetanus_force_n.max() < 1.0 * f0
    # the twitch-like pulse is a small, transient force
    assert 0.0 < result.twitch_force_n.max() < 0.3 * result.tetanus_force_n.max()
    assert result.twitch_force_n[-1] < 0.2 * result.twitch_force_n.max()
    # force against path length: passive rises monotonically to ~0.026 F0 at the path Lmax (spec 3.2)
    assert result.path_cm[-1] == pytest.approx(m.path_lmax_cm)
    assert np.all(np.diff(result.passive_force_n) > 0)
    assert result.passive_force_n[-1] / f0 == pytest.approx(0.025951, rel=0.05)
    assert result.total_force_n.max() > 0.8 * f0
    # the plots carry units and curves
    assert plots.ramp_plot.plot_item.getAxis("left").labelUnits == "N"
    assert plots.ramp_plot.plot_item.getAxis("right").labelUnits == "F0"
    assert plots.time_plot.plot_item.getAxis("bottom").labelUnits == "s"
    assert plots.length_plot.plot_item.getAxis("bottom").labelUnits == "cm"
    assert len(plots.length_plot.plot_item.listDataItems()) == 3
    # export
    plots.length_plot.export_csv(tmp_path / "fl.csv")
    with open(tmp_path / "fl.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][0] == "total (U = 1): path length (cm)" and rows[0][1] == "total (U = 1): force (N)"
    assert len(rows) == 1 + len(result.path_cm)
    plots.time_plot.export_png(tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 1000


def test_force_follows_edits_debounced(editor: MuscleEditor, qtbot) -> None:
    db = editor.document.db
    editor.select_muscle(0)
    plots = editor.force_plots
    plots.compute_now()
    first = wait_result(qtbot, plots)
    # an edit schedules a new run (debounced) whose F0 doubles with the mass
    editor.set_cell(0, "mass_g", str(2 * db.muscles[0].mass_g))
    assert plots._timer.isActive()
    second = wait_result(qtbot, plots, first)
    assert second.tetanus_force_n.max() == pytest.approx(2 * first.tetanus_force_n.max(), rel=1e-3)
    # a chosen path length
    plots.auto_path.setChecked(False)
    plots.path_spin.setValue(first.settings.path_length_cm - 2.0)
    third = wait_result(qtbot, plots, second)
    assert third.settings.path_length_cm == pytest.approx(first.settings.path_length_cm - 2.0)


def test_uncompilable_muscle_gives_a_message(editor: MuscleEditor, qtbot) -> None:
    editor.table.setCurrentIndex(editor.table_model.index(-1, -1))
    editor.edit_insert()  # blank row: mass 0, no units
    plots = editor.force_plots
    with qtbot.waitSignal(plots.status_message, timeout=2000):
        assert not plots.compute_now()
    assert plots.last_error


def test_fes_mode_shows_stimulus(editor: MuscleEditor, qtbot) -> None:
    editor.select_muscle(0)
    plots = editor.force_plots
    assert not plots.stim_spin.isVisible()
    editor.set_recruitment_mode("fes")
    assert plots.stim_spin.isVisible()
    plots.compute_now()
    result = wait_result(qtbot, plots)
    assert result.settings.stimulus_pps == 40.0
    assert result.tetanus_force_n.max() > 0
