"""The auto-scaling dialogs of the fibre-type editor (spec 2.1-2.3).

Virtual Muscle never rescales silently: editing the optimal sarcomere length, V0.5 or f0.5 of a column
whose old value was not 0 asks what else to scale. Each dialog here lists the choices Virtual Muscle
offers, and for the selected choice every value that would change (type, parameter with unit, before,
after: shown with 6 significant digits, the full value in the tooltip and in a copy). The numbers
come from :mod:`vm_studio.model.scaling`; this module only shows them.

The dialog is opened non-modally (``open()``), so it never blocks a test; callers connect
``finished`` and read :meth:`ScalingDialog.selected_changes`.

A choice whose rule cannot be applied to the current values (outside the rule's domain, e.g. a
negative base under a fractional power in the ω rescale, spec 2.1; see
:class:`vm_studio.model.scaling.ScalingError`) is shown disabled with the reason, and its ``changes`` are a
:class:`~vm_studio.model.scaling.RefusedChanges` that ``commands.ApplyChanges`` refuses: such a choice
can never change the database. The default choice is the first one that can be applied.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QGuiApplication, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemView,
    QButtonGroup,
    QDialog,
    QDialogButtonBox,
    QHeaderView,
    QLabel,
    QPushButton,
    QRadioButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.fiber_table_models import format_full, format_short, param_label
from vm_studio.model import scaling


@dataclass
class ChangeRow:
    """One line of a dialog's table: what changes where."""

    where: str
    key: str
    old: Any
    new: Any


@dataclass
class ScalingOption:
    """One choice of a scaling dialog.

    ``changes`` are the model's change objects (``scaling.Change`` lists for the editor, or
    ``(key, old, new)`` lists per type for an import); ``rows`` is what the dialog shows. ``problem``
    is why the choice cannot be applied (then ``changes`` is a ``RefusedChanges``), or None.
    """

    label: str
    changes: Any
    rows: list[ChangeRow] = field(default_factory=list)
    scales: bool = True
    problem: str | None = None


@dataclass
class ScalingRequest:
    """Everything a scaling dialog shows: a title, the question and the choices.

    ``default`` is the choice selected first; it is moved to the first applicable choice when the one
    given cannot be applied.
    """

    title: str
    question: str
    options: list[ScalingOption]
    default: int = 0
    #: Section of the scaling help page that explains this question (a heading slug or its prefix).
    help_anchor: str = ""

    def __post_init__(self) -> None:
        if self.options and self.options[self.default].problem is not None:
            usable = [n for n, option in enumerate(self.options) if option.problem is None]
            self.default = usable[0] if usable else self.default


def change_rows(db: Any, changes: Sequence[Any]) -> list[ChangeRow]:
    """Table rows for a list of ``scaling.Change`` (``type_index`` None = global parameter)."""
    rows = []
    for change in changes:
        where = "all (global)" if change.type_index is None else str(db.types[change.type_index]["name"])
        rows.append(ChangeRow(where, change.key, change.old, change.new))
    return rows


def _single_change(db: Any, type_index: int | None, key: str, new: Any) -> list[Any]:
    old = db.globals[key] if type_index is None else db.types[type_index][key]
    return [scaling.Change(type_index, key, old, new)]


def _option(
    label: str,
    compute: Callable[[], Any],
    rows: Callable[[Any], list[ChangeRow]],
    scales: bool = True,
    db: Any = None,
) -> ScalingOption:
    """A choice whose changes come from ``compute()``; a refusal of the rule - or, with ``db``, a result
    that ``scaling.check_changes`` refuses (e.g. out of bounds) - makes it a disabled choice."""
    try:
        changes = compute()
        if db is not None:
            scaling.check_changes(db, changes)
    except ValueError as exc:
        problem = str(exc)
        return ScalingOption(label, scaling.RefusedChanges(problem), [], scales, problem)
    return ScalingOption(label, changes, rows(changes), scales)


def _is_zero(value: Any) -> bool:
    try:
        return float(value) == 0.0
    except (TypeError, ValueError):
        return True


def sarcomere_length_request(db: Any, new_um: float) -> ScalingRequest | None:
    """The dialog of spec 2.1, or None when no dialog is due (old value 0 or unchanged)."""
    old = db.globals["sarcomere_length_um"]
    if _is_zero(old) or float(old) == float(new_um):
        return None

    def rows(changes: Any) -> list[ChangeRow]:
        return change_rows(db, changes)

    only = _single_change(db, None, "sarcomere_length_um", new_um)
    return ScalingRequest(
        "Optimal sarcomere length changed",
        f"The optimal sarcomere length changes from {format_short(old)} to {format_short(new_um)} µm.\n"
        "Scale FL and PE2 for all fibres in proportion to the optimal sarcomere length?",
        [
            _option(
                "Scale FL and PE2 for all fibres (as Virtual Muscle)",
                lambda: scaling.scale_sarcomere_length(db, new_um),
                rows,
                db=db,
            ),
            _option(
                "Scale FL and PE2 with the corrected ω derivative (not what Virtual Muscle does)",
                lambda: scaling.scale_sarcomere_length(db, new_um, corrected_derivative=True),
                rows,
                db=db,
            ),
            ScalingOption(
                "Don't scale: change the sarcomere length only", only, change_rows(db, only), False
            ),
        ],
        help_anchor="optimal-sarcomere-length",
    )


def v_half_request(db: Any, index: int, new_v: float) -> ScalingRequest | None:
    """The dialog of spec 2.2 for fibre type ``index``, or None when no dialog is due."""
    old = db.types[index]["v_half_l0_per_s"]
    if _is_zero(old) or float(old) == float(new_v):
        return None
    name = db.types[index]["name"]
    only = _single_change(db, index, "v_half_l0_per_s", new_v)

    def rows(changes: Any) -> list[ChangeRow]:
        return change_rows(db, changes)

    return ScalingRequest(
        "V0.5 changed",
        f"V0.5 of {name} changes from {format_short(old)} to {format_short(new_v)} L0/s.\n"
        "Scale the force-velocity coefficients and energy rates in proportion?",
        [
            _option(
                "Scale f0.5 and time constants as well",
                lambda: scaling.scale_v_half(db, index, new_v, True),
                rows,
                db=db,
            ),
            _option(
                "FV and energy rates only", lambda: scaling.scale_v_half(db, index, new_v, False), rows, db=db
            ),
            ScalingOption("Don't scale: change V0.5 only", only, change_rows(db, only), False),
        ],
        help_anchor="v05-one-fibre-type",
    )


def f_half_request(db: Any, index: int, new_f: float) -> ScalingRequest | None:
    """The dialog of spec 2.3 for fibre type ``index``, or None when no dialog is due."""
    old = db.types[index]["f_half_pps"]
    if _is_zero(old) or float(old) == float(new_f):
        return None
    name = db.types[index]["name"]
    only = _single_change(db, index, "f_half_pps", new_f)

    def rows(changes: Any) -> list[ChangeRow]:
        return change_rows(db, changes)

    return ScalingRequest(
        "f0.5 changed",
        f"f0.5 of {name} changes from {format_short(old)} to {format_short(new_f)} pps.\n"
        "Scale other terms in proportion?",
        [
            _option(
                "Scale time constants and V0.5 (with FV and energy rates)",
                lambda: scaling.scale_f_half(db, index, new_f, True),
                rows,
                db=db,
            ),
            _option(
                "Scale time constants only",
                lambda: scaling.scale_f_half(db, index, new_f, False),
                rows,
                db=db,
            ),
            ScalingOption("Don't scale any other terms", only, change_rows(db, only), False),
        ],
        help_anchor="f05-one-fibre-type",
    )


def import_rescale_request(types: Sequence[Any], old_um: float, new_um: float) -> ScalingRequest | None:
    """The FL rescale offered when importing fibre types from a database with another sarcomere length.

    The option's ``changes`` is a list (one per type, same order) of ``(key, old, new)`` lists.
    """
    if _is_zero(old_um) or _is_zero(new_um) or float(old_um) == float(new_um):
        return None

    def rows(per_type: Any) -> list[ChangeRow]:
        return [
            ChangeRow(str(ft["name"]), key, old, new)
            for ft, changes in zip(types, per_type, strict=True)
            for key, old, new in changes
        ]

    return ScalingRequest(
        "Import: sarcomere lengths differ",
        f"The source database has an optimal sarcomere length of {format_short(old_um)} µm, this one "
        f"{format_short(new_um)} µm.\nScale FL of the imported fibre types in proportion?",
        [
            _option(
                "Scale FL of the imported fibre types",
                lambda: [scaling.scale_fl_for_import(ft, old_um, new_um) for ft in types],
                rows,
            ),
            ScalingOption("Import unchanged", [[] for _ in types], [], False),
        ],
        help_anchor="optimal-sarcomere-length",
    )


class ScalingDialog(QDialog):
    """Shows a :class:`ScalingRequest`: the choices as radio buttons and the changes of the selected one.

    Buttons: *Apply* (accept the selected choice), *Cancel* (no edit at all) and *Help*
    (``help_requested`` signal; the editor opens ``scaling.md``). A choice that cannot be applied is
    disabled, its reason in the tooltip and below the question; Apply is disabled while it is selected.
    """

    help_requested = Signal()

    def __init__(self, request: ScalingRequest, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.request = request
        self.setWindowTitle(request.title)
        self.setObjectName("scaling_dialog")
        self.resize(640, 420)
        layout = QVBoxLayout(self)
        question = QLabel(request.question)
        question.setWordWrap(True)
        layout.addWidget(question)
        self.option_group = QButtonGroup(self)
        self.option_buttons: list[QRadioButton] = []
        for n, option in enumerate(request.options):
            label = option.label if option.problem is None else f"{option.label} (not possible)"
            button = QRadioButton(label.replace("&", "&&"))
            if option.problem is not None:
                button.setEnabled(False)
                button.setToolTip(option.problem)
            self.option_group.addButton(button, n)
            self.option_buttons.append(button)
            layout.addWidget(button)
        problems = [f"{o.label}: {o.problem}" for o in request.options if o.problem is not None]
        self.problem_label = QLabel("\n".join(problems))
        self.problem_label.setObjectName("scaling_problems")
        self.problem_label.setWordWrap(True)
        self.problem_label.setVisible(bool(problems))
        layout.addWidget(self.problem_label)
        self.table = QTableWidget(0, 4)
        self.table.setHorizontalHeaderLabels(["Fibre type", "Parameter", "Before", "After"])
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.verticalHeader().setVisible(False)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Stretch)
        layout.addWidget(self.table, 1)
        self.button_box = QDialogButtonBox()
        self.apply_button = self.button_box.addButton("Apply", QDialogButtonBox.ButtonRole.AcceptRole)
        self.cancel_button = self.button_box.addButton(QDialogButtonBox.StandardButton.Cancel)
        self.help_button: QPushButton = self.button_box.addButton(QDialogButtonBox.StandardButton.Help)
        self.button_box.accepted.connect(self.accept)
        self.button_box.rejected.connect(self.reject)
        self.button_box.helpRequested.connect(self.help_requested.emit)
        layout.addWidget(self.button_box)
        self.option_group.idToggled.connect(lambda _id, on: on and self._show_option(_id))
        self.select(request.default)

    def copy_selection(self) -> str:
        """Copy the selected cells of the changes table at full precision (tab-separated rows)."""
        cells = sorted((i.row(), i.column()) for i in self.table.selectedIndexes())
        lines: dict[int, list[str]] = {}
        for r, c in cells:
            item = self.table.item(r, c)
            full = item.data(Qt.ItemDataRole.UserRole) if item is not None else ""
            lines.setdefault(r, []).append(str(full if full is not None else item.text()))
        text = "\n".join("\t".join(values) for values in lines.values())
        QGuiApplication.clipboard().setText(text)
        return text

    def keyPressEvent(self, event) -> None:
        if event.matches(QKeySequence.StandardKey.Copy) and self.table.hasFocus():
            self.copy_selection()
            return
        super().keyPressEvent(event)

    def select(self, index: int) -> None:
        """Select choice ``index`` (and show its changes)."""
        self.option_buttons[index].setChecked(True)
        self._show_option(index)

    def selected_index(self) -> int:
        return self.option_group.checkedId()

    def selected_option(self) -> ScalingOption:
        return self.request.options[self.selected_index()]

    def selected_changes(self) -> Any:
        return self.selected_option().changes

    def choose(self, index: int) -> None:
        """Select choice ``index`` and accept (for keyboard users and tests); a choice that cannot be
        applied is selected but not accepted."""
        self.select(index)
        if self.request.options[index].problem is None:
            self.accept()

    def _show_option(self, index: int) -> None:
        self.apply_button.setEnabled(self.request.options[index].problem is None)
        rows = self.request.options[index].rows
        self.table.setRowCount(len(rows))
        for r, row in enumerate(rows):
            cells = [
                (row.where, row.where),
                (param_label(row.key), param_label(row.key)),
                (format_short(row.old), format_full(row.old)),
                (format_short(row.new), format_full(row.new)),
            ]
            for c, (text, full) in enumerate(cells):
                item = QTableWidgetItem(text)
                item.setData(Qt.ItemDataRole.UserRole, full)
                if c >= 2:
                    item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                    item.setToolTip(full)
                self.table.setItem(r, c, item)
        if not rows:
            self.table.setRowCount(0)
