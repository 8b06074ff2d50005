"""List of validation issues with one-click fixes (spec 3.4; STYLE.md habit 4 "validation is data").

The issues come from ``vm_studio.model.validation.validate_muscle_db``; each issue's fixes are domain
commands (rescale unit sizes, accept the unit sum, rescale fractions to 1, ...). Clicking a fix emits
:attr:`ValidationPanel.fix_chosen`; the editor pushes the command on the undo stack, so a fix is one
undoable step. "Go to" selects the offending muscle (Virtual Muscle's "cancel and edit manually").

"Accept as is" (a fix whose command changes nothing) is not an edit: the warning is remembered as
accepted for this database (:func:`accepted_issues`) while it stays the same, listed as accepted, not
counted in the summary or the tab title, and its cells are no longer coloured (the table models ask
:func:`accepted_issues` too). Nothing is pushed on the undo stack; "Warn again" takes the acceptance
back.
"""

from __future__ import annotations

import weakref
from typing import Any

from PySide6.QtCore import QObject, Qt, QTimer, Signal
from PySide6.QtGui import QBrush
from PySide6.QtWidgets import (
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QTabWidget,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from vm_studio.gui.theme import severity_colour
from vm_studio.model import commands
from vm_studio.model.validation import Issue

#: Severity shown for an accepted warning.
ACCEPTED = "accepted"


def issue_key(issue: Issue) -> tuple:
    """What identifies an issue across validations: severity, place and message (a changed value
    changes the message, so an accepted warning about another value is a new warning)."""
    loc = issue.location
    place = tuple(sorted((str(k), repr(v)) for k, v in loc.items() if k != "row"))
    return (issue.severity, place, issue.message)


def is_acceptance(command: Any) -> bool:
    """True for the command of an "accept as is" fix: one that changes nothing."""
    return isinstance(command, commands.Macro) and not command.commands


class AcceptedIssues(QObject):
    """The warnings accepted "as is" in one database (for this session; not saved in the file).

    Signals
    -------
    changed()
        A warning was accepted or un-accepted.
    """

    changed = Signal()

    def __init__(self) -> None:
        super().__init__()
        self._keys: set[tuple] = set()

    def is_accepted(self, issue: Any) -> bool:
        return issue_key(issue) in self._keys

    def accept(self, issue: Any) -> None:
        if issue_key(issue) not in self._keys:
            self._keys.add(issue_key(issue))
            self.changed.emit()

    def withdraw(self, issue: Any) -> None:
        if issue_key(issue) in self._keys:
            self._keys.discard(issue_key(issue))
            self.changed.emit()

    def keep_only(self, issues: list[Any]) -> None:
        """Forget acceptances of warnings that are gone (a warning that comes back is new)."""
        present = {issue_key(i) for i in issues}
        self._keys &= present

    def open_issues(self, issues: list[Any]) -> list[Any]:
        """``issues`` without the accepted ones."""
        return [i for i in issues if not self.is_accepted(i)]


_ACCEPTED: weakref.WeakKeyDictionary[Any, AcceptedIssues] = weakref.WeakKeyDictionary()


def accepted_issues(db: Any) -> AcceptedIssues | None:
    """The :class:`AcceptedIssues` of database ``db`` (created on first use; None for no database)."""
    if db is None:
        return None
    store = _ACCEPTED.get(db)
    if store is None:
        store = _ACCEPTED[db] = AcceptedIssues()
    return store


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
        (issue, fix) the user clicked (not for "accept as is", which is not an edit).
    issue_accepted(object)
        A warning was accepted as is.
    issue_activated(object)
        An issue was double-clicked or its "Go to" button pressed.
    """

    fix_chosen = Signal(object, object)
    issue_accepted = Signal(object)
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
        self._db: Any = None
        self._store: AcceptedIssues | None = None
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

    # -- the database whose acceptances apply ----------------------------------------------------------
    def set_database(self, db: Any) -> None:
        """The database the issues are about (its accepted warnings are not counted)."""
        self._db = db

    def database(self) -> Any:
        """The database set with :meth:`set_database`, else the one of the editor holding the panel."""
        if self._db is not None:
            return self._db
        widget = self.parentWidget()
        while widget is not None:
            # any ancestor widget: an editor's document is a Document (or None), a QTextEdit's a method,
            # most widgets have none
            document = getattr(widget, "document", None)
            db = getattr(document, "db", None) if not callable(document) else None
            if db is not None:
                return db
            widget = widget.parentWidget()
        return None

    def acceptances(self) -> AcceptedIssues | None:
        store = accepted_issues(self.database())
        if store is not self._store:
            if self._store is not None:
                self._store.changed.disconnect(self._refresh)
            self._store = store
            if store is not None:
                store.changed.connect(self._refresh)
        return store

    def is_accepted(self, issue: Any) -> bool:
        store = self.acceptances()
        return store is not None and store.is_accepted(issue)

    def open_issues(self) -> list[Any]:
        """The issues not accepted as is."""
        return [i for i in self.issues if not self.is_accepted(i)]

    def tab_title(self) -> str:
        """ "Issues (n)" with n the open (not accepted) issues; "Issues" when there are none."""
        n = len(self.open_issues())
        return f"Issues ({n})" if n else "Issues"

    # -- contents --------------------------------------------------------------------------------------
    def set_issues(self, issues: list[Any]) -> None:
        """Show ``issues`` (replacing the previous list); accepted warnings are listed last."""
        self.issues = list(issues)
        store = self.acceptances()
        if store is not None:
            store.keep_only(self.issues)
        self._refresh()

    def _refresh(self) -> None:
        # the fix buttons go at once (the view would only schedule their deletion): a second refresh
        # before the event loop runs must not leave two sets of buttons
        for k in range(self.tree.topLevelItemCount()):
            widget = self.tree.itemWidget(self.tree.topLevelItem(k), 3)
            if widget is not None:
                widget.setParent(None)
                widget.deleteLater()
        self.tree.clear()
        open_issues = self.open_issues()
        accepted = [i for i in self.issues if self.is_accepted(i)]
        for issue in open_issues + accepted:
            n = self.issues.index(issue)
            is_accepted = issue in accepted
            severity = f"{issue.severity} ({ACCEPTED})" if is_accepted else issue.severity
            item = QTreeWidgetItem([severity, location_text(issue.location), issue.message, ""])
            item.setData(0, Qt.ItemDataRole.UserRole, n)
            colour = severity_colour(ACCEPTED if is_accepted else issue.severity, self.palette())
            item.setForeground(0, QBrush(colour))
            item.setToolTip(2, issue.message)
            self.tree.addTopLevelItem(item)
            self.tree.setItemWidget(item, 3, self._fix_buttons(issue, is_accepted))
        errors = sum(1 for i in open_issues if i.severity == "error")
        warnings = len(open_issues) - errors
        note = f" {len(accepted)} accepted as is." if accepted else ""
        if not open_issues:
            self.summary.setText((self.ready_text if not accepted else "No open issues.") + note)
        else:
            self.summary.setText(
                f"{errors} error(s), {warnings} warning(s). Click a fix to apply it (undoable).{note}"
            )
        self._retitle_tab()
        # the editor may set the tab title right after set_issues: set it again at the next turn
        QTimer.singleShot(0, self, self._retitle_tab)

    def _retitle_tab(self) -> None:
        """Keep the title of the tab holding this panel at :meth:`tab_title`."""
        stack = self.parentWidget()
        tabs = stack.parentWidget() if stack is not None else None
        if isinstance(tabs, QTabWidget):
            index = tabs.indexOf(self)
            if index >= 0 and tabs.tabText(index) != self.tab_title():
                tabs.setTabText(index, self.tab_title())

    def _fix_buttons(self, issue: Any, accepted: bool = False) -> QWidget:
        box = QWidget()
        row = QHBoxLayout(box)
        row.setContentsMargins(0, 0, 0, 0)
        row.setSpacing(4)
        if accepted:
            again = QPushButton("Warn again")
            again.setObjectName("warn_again_button")
            again.setToolTip("Take back the acceptance: list and colour this warning again")
            again.clicked.connect(lambda _=False, i=issue: self._withdraw(i))
            row.addWidget(again)
        else:
            for fix in issue.fixes:
                button = QPushButton(fix.label)
                button.setObjectName("fix_button")
                button.clicked.connect(lambda _=False, i=issue, f=fix: self._on_fix(i, f))
                row.addWidget(button)
        goto = QPushButton("Go to")
        goto.setToolTip(self.goto_tip)
        goto.clicked.connect(lambda _=False, i=issue: self.issue_activated.emit(i))
        row.addWidget(goto)
        row.addStretch(1)
        return box

    def _on_fix(self, issue: Any, fix: Any) -> None:
        """Apply ``fix`` through the editor, or accept the warning if the fix changes nothing."""
        try:
            command = fix.make_command()
        except Exception:  # the editor reports why the fix cannot be made
            command = None
        store = self.acceptances()
        if command is not None and is_acceptance(command) and store is not None:
            store.accept(issue)
            self.issue_accepted.emit(issue)
            return
        self.fix_chosen.emit(issue, fix)

    def _withdraw(self, issue: Any) -> None:
        store = self.acceptances()
        if store is not None:
            store.withdraw(issue)

    def fix_labels(self, index: int) -> list[str]:
        """Labels of the fixes offered for issue ``index`` (for tests)."""
        return [f.label for f in self.issues[index].fixes]

    def buttons(self, index: int) -> list[QPushButton]:
        """The fix buttons of issue ``index`` of :attr:`issues` (real widgets, for tests)."""
        for row in range(self.tree.topLevelItemCount()):
            item = self.tree.topLevelItem(row)
            if item.data(0, Qt.ItemDataRole.UserRole) == index:
                widget = self.tree.itemWidget(item, 3)
                return [b for b in widget.findChildren(QPushButton) if b.objectName() == "fix_button"]
        return []

    def _on_double_clicked(self, item: QTreeWidgetItem, _column: int) -> None:
        n = item.data(0, Qt.ItemDataRole.UserRole)
        if n is not None and 0 <= int(n) < len(self.issues):
            self.issue_activated.emit(self.issues[int(n)])
