"""List of validation issues with one-click fixes (spec 3.4; STYLE.md habit 4 "validation is data").

The issues come from ``vm_studio.model.validation.validate_muscle_db``; each issue's fixes are domain
commands (rescale unit sizes, accept the unit sum, rescale fractions to 1, ...). Clicking a fix emits
:attr:`ValidationPanel.fix_chosen`; the editor pushes the command on the undo stack, so a fix is one
undoable step. "Go to" selects the offending muscle (Virtual Muscle's "cancel and edit manually").
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.user_text import for_users

SEVERITY_COLOURS = {"error": "#b00020", "warning": "#9a6700"}


def location_text(location: dict[str, Any]) -> str:
    """Human text of an issue location, e.g. "biceps / S / fraction"."""
    parts = [str(location[k]) for k in ("muscle", "type", "field") if location.get(k) not in (None, "")]
    extra = [
        f"{k} {v + 1}" if k == "row" and isinstance(v, int) else f"{k} {v}"
        for k, v in location.items()
        if k not in ("muscle", "type", "field")
    ]
    return " / ".join(parts + extra) or "database"


class ValidationPanel(QWidget):
    """Issues list: severity, location, message and a button per fix.

    Signals
    -------
    fix_chosen(object, object)
        (issue, fix) the user clicked.
    issue_activated(object)
        An issue was double-clicked or its "Go to" button pressed.
    """

    fix_chosen = Signal(object, object)
    issue_activated = Signal(object)

    def __init__(
        self,
        parent: QWidget | None = None,
        ready_text: str = "No issues: the muscle database is ready to export.",
        goto_tip: str = "Select the muscle to edit it by hand",
    ) -> None:
        super().__init__(parent)
        self.ready_text = ready_text
        self.goto_tip = goto_tip
        self.issues: list[Any] = []
        self.summary = QLabel("No issues.")
        self.tree = QTreeWidget()
        self.tree.setColumnCount(4)
        self.tree.setHeaderLabels(["Severity", "Where", "Problem", "Fixes"])
        self.tree.setRootIsDecorated(False)
        self.tree.setWordWrap(True)
        header = self.tree.header()
        header.setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(1, QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(2, QHeaderView.ResizeMode.Stretch)
        header.setSectionResizeMode(3, QHeaderView.ResizeMode.ResizeToContents)
        header.setStretchLastSection(False)
        self.tree.itemDoubleClicked.connect(self._on_double_clicked)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.summary)
        layout.addWidget(self.tree, 1)

    def set_issues(self, issues: list[Any]) -> None:
        """Show ``issues`` (replacing the previous list)."""
        self.issues = list(issues)
        self.tree.clear()
        for n, issue in enumerate(self.issues):
            item = QTreeWidgetItem(
                [
                    issue.severity,
                    location_text(getattr(issue, "location", {}) or {}),
                    for_users(issue.message),
                    "",
                ]
            )
            item.setData(0, Qt.ItemDataRole.UserRole, n)
            item.setForeground(0, QBrush(QColor(SEVERITY_COLOURS.get(issue.severity, "#000000"))))
            item.setToolTip(2, for_users(issue.message))
            self.tree.addTopLevelItem(item)
            self.tree.setItemWidget(item, 3, self._fix_buttons(issue))
        errors = sum(1 for i in self.issues if i.severity == "error")
        warnings = len(self.issues) - errors
        if not self.issues:
            self.summary.setText(self.ready_text)
        else:
            self.summary.setText(
                f"{errors} error(s), {warnings} warning(s). Click a fix to apply it (undoable)."
            )

    def _fix_buttons(self, issue: Any) -> QWidget:
        box = QWidget()
        row = QHBoxLayout(box)
        row.setContentsMargins(0, 0, 0, 0)
        row.setSpacing(4)
        for fix in getattr(issue, "fixes", []) or []:
            button = QPushButton(fix.label)
            button.setObjectName("fix_button")
            button.clicked.connect(lambda _=False, i=issue, f=fix: self.fix_chosen.emit(i, f))
            row.addWidget(button)
        goto = QPushButton("Go to")
        goto.setToolTip(self.goto_tip)
        goto.clicked.connect(lambda _=False, i=issue: self.issue_activated.emit(i))
        row.addWidget(goto)
        row.addStretch(1)
        return box

    def fix_labels(self, index: int) -> list[str]:
        """Labels of the fixes offered for issue ``index`` (for tests)."""
        return [f.label for f in (getattr(self.issues[index], "fixes", []) or [])]

    def buttons(self, index: int) -> list[QPushButton]:
        """The fix buttons of issue ``index`` (real widgets, for tests)."""
        item = self.tree.topLevelItem(index)
        widget = self.tree.itemWidget(item, 3)
        return [b for b in widget.findChildren(QPushButton) if b.objectName() == "fix_button"]

    def _on_double_clicked(self, item: QTreeWidgetItem, _column: int) -> None:
        n = item.data(0, Qt.ItemDataRole.UserRole)
        if n is not None and 0 <= int(n) < len(self.issues):
            self.issue_activated.emit(self.issues[int(n)])
