"""Small things a new user trips over: numbers at human precision (the full value when editing and
copying), short undo/redo labels, a positive V0.5 explained, no references to a document users do not
have, PNG export at a chosen resolution, a question before deleting a fibre type muscles use, and
recruitment plots that match the recruitment mode."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QGuiApplication, QImage
from PySide6.QtWidgets import QAbstractButton, QLabel, QWidget

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fiber_fixtures import copy_all, edit_type_value, make_editor, temp_settings

from vm_studio.gui.main_window import MainWindow
from vm_studio.gui.scaling_dialogs import ScalingDialog, v_half_request
from vm_studio.model import commands, recruitment

SPEC_REFERENCE = re.compile(r"\bspec(?:ification)?\s*\d|\bdev-contracts\b|\bDecision \d", re.IGNORECASE)


@pytest.fixture
def window(qtbot, tmp_path):
    folder = copy_all(tmp_path)
    win = MainWindow(settings=temp_settings(tmp_path))
    win.fiber_editor.show_message_boxes = False
    win.ask_unsaved = lambda docs: "discard"
    qtbot.addWidget(win)
    win.show()
    win.open_initial(folder / "human.yaml", folder / "human_arm.yaml")
    yield win
    win.ask_unsaved = lambda docs: "discard"
    win.fiber_editor.curves.runner.wait()
    win.muscle_editor.force_plots.runner.wait()


# ------------------------------------------------------------------------------- precision
def test_cells_show_human_precision_and_edit_and_copy_the_full_value(qtbot, tmp_path):
    editor = make_editor(qtbot, copy_all(tmp_path) / "human.yaml")
    editor.document.push(commands.SetTypeValue(editor.db, 1, "fmax_f05", 2.1999999999999997))
    model = editor.first_level_model
    index = model.index(model.row_of("fmax_f05"), 1)
    assert model.data(index, Qt.ItemDataRole.DisplayRole) == "2.2"
    assert model.data(index, Qt.ItemDataRole.EditRole) == "2.1999999999999997"
    assert "2.1999999999999997" in model.data(index, Qt.ItemDataRole.ToolTipRole)
    editor.sheets.setCurrentIndex(0)
    editor.first_level_view.setCurrentIndex(index)
    editor.first_level_view.selectionModel().select(
        index, editor.first_level_view.selectionModel().SelectionFlag.ClearAndSelect
    )
    editor.edit_copy()
    assert QGuiApplication.clipboard().text().strip() == "2.1999999999999997"


def test_scaling_dialog_shows_human_precision_and_copies_the_full_value(qtbot, tmp_path):
    from vm_studio.model import storage

    db = storage.load_fiber_db(copy_all(tmp_path) / "human.yaml")
    new = -1.6697080291970805  # a value with a long tail
    assert db.types[1]["v_half_l0_per_s"] != new
    request = v_half_request(db, 1, new)
    dialog = ScalingDialog(request)
    qtbot.addWidget(dialog)
    question = dialog.findChild(QLabel).text()
    assert repr(new) not in question and f"{new:.6g}" in question
    long_numbers = re.findall(r"\d+\.\d{7,}", question)
    assert not long_numbers, question
    for r in range(dialog.table.rowCount()):
        for c in (2, 3):
            item = dialog.table.item(r, c)
            assert not re.search(r"\d\.\d{7,}", item.text()), item.text()
    row = next(r for r in range(dialog.table.rowCount()) if "V0.5" in dialog.table.item(r, 1).text())
    after = dialog.table.item(row, 3)
    assert after.toolTip() == repr(new) or after.toolTip().endswith(repr(new))
    dialog.table.setCurrentItem(after)
    after.setSelected(True)
    dialog.copy_selection()
    assert QGuiApplication.clipboard().text().strip() == repr(new)


# ------------------------------------------------------------------------------- undo labels
def test_undo_and_redo_labels_in_the_toolbar_are_short(qtbot, window):
    document = window.fiber_document
    window.tabs.setCurrentWidget(window.fiber_editor)
    long_text = "Auto-scale: Scale f0.5 and time constants as well, for every fibre type of the database"
    document.push(commands.Macro(long_text, [commands.SetTypeValue(document.db, 1, "fmin_f05", 0.6)]))
    button = window.toolbar.widgetForAction(window.undo_action)
    assert len(button.text()) <= 24, button.text()
    assert long_text in window.undo_action.toolTip()
    window.undo_action.trigger()
    redo = window.toolbar.widgetForAction(window.redo_action)
    assert len(redo.text()) <= 24, redo.text()
    assert long_text in window.redo_action.toolTip()
    # the menu keeps the whole text
    assert long_text in window.redo_action.text()


# ------------------------------------------------------------------------------- V0.5 sign
def test_positive_v_half_is_refused_with_a_clear_message(qtbot, tmp_path):
    editor = make_editor(qtbot, copy_all(tmp_path) / "human.yaml")
    before = editor.db.types[1]["v_half_l0_per_s"]
    editor.scaling_chooser = lambda request: pytest.fail("no scaling question for a refused entry")
    edit_type_value(qtbot, editor, "v_half_l0_per_s", 1, "1.2")
    assert editor.db.types[1]["v_half_l0_per_s"] == before
    assert "negative" in editor.last_error and "-1.2" in editor.last_error


# ------------------------------------------------------------------------------- user-facing text
def _texts_of(widget: QWidget) -> list[str]:
    texts = [widget.toolTip(), widget.statusTip(), widget.whatsThis()]
    if isinstance(widget, QLabel | QAbstractButton):
        texts.append(widget.text())
    for action in widget.actions():
        texts += [action.text(), action.toolTip(), action.statusTip()]
    return texts


def _model_texts(model) -> list[str]:
    texts = []
    roles = (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.ToolTipRole)
    for r in range(model.rowCount()):
        for c in range(model.columnCount()):
            for role in roles:
                value = model.data(model.index(r, c), role)
                texts.append(value if isinstance(value, str) else "")
        for role in roles:
            value = model.headerData(r, Qt.Orientation.Vertical, role)
            texts.append(value if isinstance(value, str) else "")
    for c in range(model.columnCount()):
        for role in roles:
            value = model.headerData(c, Qt.Orientation.Horizontal, role)
            texts.append(value if isinstance(value, str) else "")
    return texts


def test_no_user_facing_text_cites_the_specification(qtbot, window):
    window.muscle_editor.select_muscle(0)
    window.muscle_editor.pcsa_editor.redraw_plots()
    texts: list[str] = []
    for widget in [window, *window.findChildren(QWidget)]:
        texts += _texts_of(widget)
    for menu_action in window.menuBar().actions():
        texts.append(menu_action.text())
        if menu_action.menu() is not None:
            for action in menu_action.menu().actions():
                texts += [action.text(), action.toolTip(), action.statusTip()]
    editor = window.fiber_editor
    for model in (
        editor.first_level_model,
        editor.coefficient_model,
        editor.globals_model,
        editor.coefficient_globals_model,
        window.muscle_editor.table_model,
        window.muscle_editor.pcsa_editor.model,
    ):
        texts += _model_texts(model)
    cited = sorted({t for t in texts if t and SPEC_REFERENCE.search(t)})
    assert not cited, "\n".join(cited[:20])


def test_help_pages_do_not_cite_the_specification():
    from vm_studio.data import help_dir
    from vm_studio.model import schema

    for page in sorted(help_dir().glob("*.md")):
        text = page.read_text(encoding="utf-8")
        if schema.BOUNDS_BEGIN in text:  # the generated ranges table comes from the schema
            start = text.index(schema.BOUNDS_BEGIN)
            end = text.index(schema.BOUNDS_END) + len(schema.BOUNDS_END)
            text = text[:start] + text[end:]
        cited = [line for line in text.splitlines() if SPEC_REFERENCE.search(line)]
        assert not cited, f"{page.name}:\n" + "\n".join(cited[:10])


# ------------------------------------------------------------------------------- PNG resolution
def test_png_export_at_a_chosen_resolution(qtbot, tmp_path):
    from vm_studio.gui.plot_panel import PNG_SCALES, PlotPanel

    panel = PlotPanel("A plot", "x", "", "y", "F0")
    qtbot.addWidget(panel)
    panel.resize(500, 300)
    panel.show()
    panel.add_curve([0.0, 1.0, 2.0], [0.0, 0.5, 0.9], "curve")
    width, height = panel.plot_widget.width(), panel.plot_widget.height()
    for scale in (1, 3):
        path = tmp_path / f"plot_{scale}x.png"
        panel.export_png(path, scale=scale)
        image = QImage(str(path))
        assert (image.width(), image.height()) == (width * scale, height * scale)
    assert 2 in PNG_SCALES and 3 in PNG_SCALES
    labels = [a.text() for a in panel.png_button.menu().actions()]
    assert any("3×" in label for label in labels)


# ------------------------------------------------------------------------------- deleting used types
def test_deleting_a_fibre_type_used_by_muscles_asks_first(qtbot, window):
    editor = window.fiber_editor
    db = editor.db
    window.tabs.setCurrentWidget(editor)
    users = [m.name for m in window.muscle_document.db.muscles if "S" in m.composition]
    assert users
    asked = []
    editor.confirm = lambda title, message: asked.append(message) or False
    editor.select_types([db.names().index("S")])
    editor.edit_delete()
    assert len(asked) == 1 and f"{len(users)} muscle" in asked[0] and "S" in asked[0]
    assert "S" in db.names()  # declined: nothing deleted
    editor.confirm = lambda title, message: True
    editor.select_types([db.names().index("S")])
    editor.edit_delete()
    assert "S" not in db.names()
    # a type no muscle uses is deleted without a question
    window.undo_action.trigger()
    assert "S" in db.names()
    editor.edit_insert()
    unused = next(i for i, ft in enumerate(db.types) if ft["name"] not in ("SS", "S", "F"))
    n_types = len(db.types)
    editor.confirm = lambda title, message: pytest.fail("an unused type needs no question")
    editor.select_types([unused])
    editor.edit_delete()
    assert len(db.types) == n_types - 1


# ------------------------------------------------------------------------------- recruitment plots
def test_recruitment_plots_follow_the_recruitment_mode(qtbot, window):
    muscle_editor = window.muscle_editor
    pcsa = muscle_editor.pcsa_editor
    db = window.muscle_document.db
    row = db.muscle_index("biceps_long")
    muscle_editor.select_muscle(row)
    window.tabs.setCurrentWidget(muscle_editor)
    muscle = db.muscles[row]
    n_units = sum(c.n_units for c in muscle.composition.values())
    pcsa.redraw_plots()
    assert len(pcsa.envelope_plot.plot_item.listDataItems()) == n_units  # natural: one curve per unit

    muscle_editor.set_recruitment_mode("natural_continuous")
    pcsa.redraw_plots()
    used = [t for t, c in muscle.composition.items() if c.n_units > 0]
    curves = pcsa.envelope_plot.plot_item.listDataItems()
    assert len(curves) == len(used)  # one lumped unit per type
    order = recruitment.recruitment_order(muscle, db.fiber_db, "natural_continuous")
    u, f_env = curves[0].getData()
    assert u[f_env > 0].min() == pytest.approx(order[0].threshold, abs=2e-3)
    assert "continuous" in pcsa.envelope_plot.title_label.full_text().lower()
    assert "continuous" in pcsa.activation_plot.title_label.full_text().lower()
    weights = pcsa.activation_plot.plot_item.listDataItems()
    total = np.sum([w.getData()[1] for w in weights if "w" in (w.name() or "")], axis=0)
    on = pcsa.plot_data()["u"] > 0.01
    assert np.allclose(total[on], 1.0)

    muscle_editor.set_recruitment_mode("fes")
    pcsa.redraw_plots()
    assert pcsa.envelope_plot.plot_item.listDataItems() == []  # no U-driven envelope in FES
    assert "does not apply" in pcsa.envelope_plot.title_label.full_text()
    assert "fes" in pcsa.activation_plot.title_label.full_text().lower()
    fes_order = recruitment.recruitment_order(muscle, db.fiber_db, "fes")
    recruited = next(
        c for c in pcsa.activation_plot.plot_item.listDataItems() if c.name() == "recruited PCSA"
    )
    x, y = recruited.getData()
    first = fes_order[0].threshold
    assert y[x >= first + 1e-6].min() >= first - 1e-9 and y[x < first - 1e-6].max() == 0.0

    muscle_editor.set_recruitment_mode("natural")
    pcsa.redraw_plots()
    assert len(pcsa.envelope_plot.plot_item.listDataItems()) == n_units
    assert "does not apply" not in pcsa.envelope_plot.title_label.full_text()
