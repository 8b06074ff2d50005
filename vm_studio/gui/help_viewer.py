"""The help screens: the Markdown pages of ``resources/help/`` shown in a ``QTextBrowser``.

Pages link to each other with relative links (``[scaling](scaling.md)``); the viewer follows them,
keeps a back/forward history, and opens web links in the system browser. One viewer window is shared
by the whole application (:func:`show_help`), so the scaling dialogs' Help buttons and the Help menu
land in the same window.
"""

from __future__ import annotations

import re
from pathlib import Path

from PySide6.QtCore import Qt, QUrl
from PySide6.QtGui import QDesktopServices, QKeySequence
from PySide6.QtWidgets import (
    QListWidget,
    QListWidgetItem,
    QSplitter,
    QTextBrowser,
    QToolBar,
    QVBoxLayout,
    QWidget,
)

from vm_studio.data import help_dir

#: Folder holding the help pages (Markdown).
HELP_DIR = help_dir()

#: Pages in the order of the contents list; pages found on disk but not listed here follow them.
PAGE_ORDER = ["index.md", "parameters.md", "scaling.md", "recruitment.md", "databases.md", "model.md"]


def help_pages(help_dir: Path = HELP_DIR) -> list[str]:
    """File names of the available help pages, in contents order."""
    present = sorted(p.name for p in help_dir.glob("*.md")) if help_dir.is_dir() else []
    ordered = [p for p in PAGE_ORDER if p in present]
    return ordered + [p for p in present if p not in ordered]


def page_title(path: Path) -> str:
    """The first Markdown heading of a page, or its file name."""
    try:
        for line in path.read_text(encoding="utf-8").splitlines():
            match = re.match(r"^#+\s+(.*)", line)
            if match:
                return match.group(1).strip()
    except OSError:
        pass
    return path.stem.replace("_", " ").capitalize()


class HelpViewer(QWidget):
    """A help window: the list of pages at the left, the page at the right.

    Parameters
    ----------
    help_dir
        Folder of the Markdown pages (default ``resources/help``).
    """

    def __init__(self, help_dir: Path = HELP_DIR, parent: QWidget | None = None) -> None:
        super().__init__(parent, Qt.WindowType.Window)
        self.help_dir = Path(help_dir)
        self.setWindowTitle("VM Studio help")
        self.resize(900, 650)
        self.current_page: str | None = None
        self._history: list[tuple[str, str]] = []
        self._future: list[tuple[str, str]] = []

        self.contents = QListWidget()
        self.contents.setMaximumWidth(300)
        self.contents.setMinimumWidth(240)
        self.browser = QTextBrowser()
        self.browser.setOpenLinks(False)
        self.browser.anchorClicked.connect(self._on_link)
        self.browser.setSearchPaths([str(self.help_dir)])
        for name in help_pages(self.help_dir):
            item = QListWidgetItem(page_title(self.help_dir / name))
            item.setData(Qt.ItemDataRole.UserRole, name)
            self.contents.addItem(item)
        self.contents.itemClicked.connect(lambda item: self.open_page(item.data(Qt.ItemDataRole.UserRole)))

        toolbar = QToolBar()
        self.back_action = toolbar.addAction("◀ Back", self.back)
        self.back_action.setShortcut(QKeySequence.StandardKey.Back)
        self.forward_action = toolbar.addAction("Forward ▶", self.forward)
        self.forward_action.setShortcut(QKeySequence.StandardKey.Forward)
        toolbar.addAction("Contents", lambda: self.open_page("index.md"))

        splitter = QSplitter()
        splitter.addWidget(self.contents)
        splitter.addWidget(self.browser)
        splitter.setStretchFactor(1, 1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(toolbar)
        layout.addWidget(splitter, 1)
        self._update_actions()

    # -- navigation ------------------------------------------------------------------------------------
    def open_page(self, name: str, anchor: str = "", _record: bool = True) -> bool:
        """Show page ``name`` (a file name in the help folder); returns False if it does not exist."""
        path = self.help_dir / name
        if _record and self.current_page is not None:
            self._history.append((self.current_page, ""))
            self._future.clear()
        if not path.is_file():
            self.browser.setMarkdown(
                f"# Page not found\n\nThe help page `{name}` is not installed in `{self.help_dir}`."
            )
            self.current_page = name
            self._update_actions()
            return False
        self.browser.setMarkdown(path.read_text(encoding="utf-8"))
        self.current_page = name
        if anchor:
            self.browser.scrollToAnchor(anchor)
        for row in range(self.contents.count()):
            item = self.contents.item(row)
            if item.data(Qt.ItemDataRole.UserRole) == name:
                self.contents.setCurrentItem(item)
        self.setWindowTitle(f"VM Studio help — {page_title(path)}")
        self._update_actions()
        return True

    def back(self) -> None:
        if self._history:
            self._future.append((self.current_page or "index.md", ""))
            page, anchor = self._history.pop()
            self.open_page(page, anchor, _record=False)

    def forward(self) -> None:
        if self._future:
            self._history.append((self.current_page or "index.md", ""))
            page, anchor = self._future.pop()
            self.open_page(page, anchor, _record=False)

    def _update_actions(self) -> None:
        self.back_action.setEnabled(bool(self._history))
        self.forward_action.setEnabled(bool(self._future))

    def _on_link(self, url: QUrl) -> None:
        if url.scheme() in ("http", "https", "mailto"):
            QDesktopServices.openUrl(url)
            return
        target = url.path()
        if not target:  # in-page anchor
            self.browser.scrollToAnchor(url.fragment())
            return
        name = Path(target).name
        if not name.endswith(".md"):
            name += ".md"
        self.open_page(name, url.fragment())


_viewer: HelpViewer | None = None


def show_help(page: str = "index.md", parent: QWidget | None = None) -> HelpViewer:
    """Open (or raise) the application's help window at ``page``."""
    global _viewer
    if _viewer is None:
        _viewer = HelpViewer()
        _viewer.destroyed.connect(_forget_viewer)
        _viewer.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose, False)
    _viewer.open_page(page)
    _viewer.show()
    _viewer.raise_()
    _viewer.activateWindow()
    return _viewer


def _forget_viewer(*_args) -> None:
    global _viewer
    _viewer = None
