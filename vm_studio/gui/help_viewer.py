"""The help screens: the Markdown pages of ``resources/help/`` shown in a ``QTextBrowser``.

Pages link to each other with relative links (``[scaling](scaling.md)``); the viewer follows them,
keeps a back/forward history, and opens web links in the system browser. One viewer window is shared
by the whole application (:func:`show_help`), so the scaling dialogs' Help buttons and the Help menu
land in the same window. The viewer is a separate window owned by the main window it was opened from:
it closes with it, so quitting never leaves a help window keeping the application alive.

Sections are addressed by the slug of their heading (:func:`heading_slug`, GitHub style:
``## V0.5 (one fibre type)`` is ``v05-one-fibre-type``); an anchor may be a prefix of the slug.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

from PySide6.QtCore import Qt, QTimer, QUrl
from PySide6.QtGui import QDesktopServices, QKeySequence, QTextCursor, QTextOption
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
PAGE_ORDER = [
    "index.md",
    "parameters.md",
    "scaling.md",
    "recruitment.md",
    "databases.md",
    "model.md",
    "fitting.md",
]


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


def heading_slug(text: str) -> str:
    """The anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    kept = "".join(c for c in text.strip().lower() if c.isalnum() or c in " -_")
    return "-".join(kept.split())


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
        self.current_anchor = ""
        self._history: list[tuple[str, str]] = []
        self._future: list[tuple[str, str]] = []

        self.contents = QListWidget()
        self.contents.setMaximumWidth(300)
        self.contents.setMinimumWidth(240)
        self.browser = QTextBrowser()
        # wrap at word boundaries: long parameter keys in the tables stay whole
        self.browser.setWordWrapMode(QTextOption.WrapMode.WordWrap)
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
        self.current_anchor = ""
        if anchor:
            self.scroll_to_section(anchor)
        for row in range(self.contents.count()):
            item = self.contents.item(row)
            if item.data(Qt.ItemDataRole.UserRole) == name:
                self.contents.setCurrentItem(item)
        self.setWindowTitle(f"VM Studio help — {page_title(path)}")
        self._update_actions()
        return True

    def section_slugs(self) -> list[str]:
        """The slugs of the current page's headings, in page order."""
        slugs = []
        block = self.browser.document().begin()
        while block.isValid():
            if block.blockFormat().headingLevel() > 0:
                slugs.append(heading_slug(block.text()))
            block = block.next()
        return slugs

    def scroll_to_section(self, anchor: str) -> bool:
        """Scroll so that the heading ``anchor`` (its slug or a prefix of it) is at the top."""
        wanted = anchor.lstrip("#").lower()
        block = self.browser.document().begin()
        while block.isValid():
            if block.blockFormat().headingLevel() > 0 and heading_slug(block.text()).startswith(wanted):
                self.browser.setTextCursor(QTextCursor(block))
                self.current_anchor = heading_slug(block.text())
                position = block.position()
                self._scroll_to_block(position)
                # once more when the window has its final size (the scroll range depends on it)
                QTimer.singleShot(0, self, functools.partial(self._scroll_to_block, position))
                return True
            block = block.next()
        self.browser.scrollToAnchor(anchor)
        return False

    def _scroll_to_block(self, position: int) -> None:
        document = self.browser.document()
        block = document.findBlock(position)
        if not block.isValid():
            return
        top = document.documentLayout().blockBoundingRect(block).top()
        self.browser.verticalScrollBar().setValue(int(top))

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
            self.scroll_to_section(url.fragment())
            return
        name = Path(target).name
        if not name.endswith(".md"):
            name += ".md"
        self.open_page(name, url.fragment())


_viewer: HelpViewer | None = None


def _owner_window(widget: QWidget | None) -> QWidget | None:
    """The top-level window that owns ``widget`` (a dialog's main window, not the dialog)."""
    while widget is not None and widget.parentWidget() is not None:
        widget = widget.parentWidget()
    return widget


def show_help(page: str = "index.md", parent: QWidget | None = None, anchor: str = "") -> HelpViewer:
    """Open (or raise) the application's help window at ``page`` (and section ``anchor``).

    The window is owned by ``parent``'s top-level window (it stays a window of its own, and is closed
    and destroyed with its owner).
    """
    global _viewer
    owner = _owner_window(parent)
    if _viewer is None:
        _viewer = HelpViewer(parent=owner)
        _viewer.destroyed.connect(_forget_viewer)
        _viewer.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose, False)
    elif owner is not None and _viewer.parentWidget() is not owner:
        _viewer.setParent(owner, Qt.WindowType.Window)
    _viewer.open_page(page, anchor)
    _viewer.show()
    _viewer.raise_()
    _viewer.activateWindow()
    return _viewer


def current_viewer() -> HelpViewer | None:
    """The help window, if one is open."""
    return _viewer


def _forget_viewer(*_args) -> None:
    global _viewer
    _viewer = None
