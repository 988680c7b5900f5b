"""The results view's widget: a calibration's Tables I and II, its figures and its
identifiability report, in four tabs under a heading.

What is shown comes ready from ``usecases.results_content``: this module only lays it
out. The figures are the report's matplotlib figures rendered to PNG
(``results_content.FIGURE_DPI``) when the Figures tab is first shown; a click on one
(or Enlarge) shows it at full size, Save PNG... writes it. The view is a document tab
(an MDI sub-window) opened, refreshed and closed by ``gui/results_tabs.py``.
"""

import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.formats.atomic import write_bytes_atomic
from ThreePlanesWorkbench.gui.styles import WARN_STYLE

#: Narrowest a figure gets in the Figures tab (px): two a row share the tab's width above
#: it; the full size is one click away.
TILE_MIN_WIDTH = 240
TAB_NAMES = ("Table I: parameters", "Table II: pose errors", "Figures", "Identifiability")


def choose_png_path(parent, name):
    """Ask where a figure goes ("" when cancelled); tests replace this."""
    path, _ = QtGui.QFileDialog.getSaveFileName(parent, "Save the figure as PNG", name,
                                                "PNG images (*.png)")
    if path and not path.lower().endswith(".png"):
        path += ".png"
    return path


class ResultsView(QtGui.QWidget):
    """The view's widget: a heading and four tabs (:data:`TAB_NAMES`)."""

    def __init__(self, content, stale=""):
        super().__init__()
        self.subwindow = None
        self.key = None        # (document name, Result name); None: not kept yet
        self.document = None   # name of the document the view belongs to
        self.setObjectName("ThreePlanesResultsView")
        self._outer = QtGui.QVBoxLayout(self)
        self._outer.setContentsMargins(0, 0, 0, 0)
        self.body = None       # the widget showing the content; a refresh makes a new one
        self.show_content(content, stale)

    def show_content(self, content, stale=""):
        """Lay out ``content`` (a ``ResultsContent``); again on a refresh, which keeps the
        tab shown (the figures are rendered anew when it is the Figures tab)."""
        shown = self.tabs.currentIndex() if self.body is not None else 0
        old = self.body
        self.content = content
        self.pngs = {}
        self.tiles = []
        self.body = QtGui.QWidget()
        self._outer.addWidget(self.body)
        if old is not None:
            self._outer.removeWidget(old)
            old.hide()
            old.deleteLater()
        layout = QtGui.QVBoxLayout(self.body)
        heading = QtGui.QLabel(f"<b>{_escape(content.title)}</b>: {_escape(content.summary)}")
        heading.setWordWrap(True)
        layout.addWidget(heading)
        self.stale_label = QtGui.QLabel(f"Stale: {stale}" if stale else "")
        self.stale_label.setWordWrap(True)
        self.stale_label.setStyleSheet(WARN_STYLE)
        self.stale_label.setVisible(bool(stale))
        layout.addWidget(self.stale_label)
        self.warnings_label = QtGui.QLabel("\n".join(f"• {w}" for w in content.warnings))
        self.warnings_label.setObjectName("warnings")
        self.warnings_label.setWordWrap(True)
        self.warnings_label.setStyleSheet(WARN_STYLE)
        self.warnings_label.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        self.warnings_label.setVisible(bool(content.warnings))
        layout.addWidget(self.warnings_label)
        self.tabs = QtGui.QTabWidget()
        layout.addWidget(self.tabs, 1)
        self.table_one = self._table(content.table_one, numeric_from=3)
        self.tabs.addTab(self.table_one, TAB_NAMES[0])
        page = QtGui.QWidget()
        column = QtGui.QVBoxLayout(page)
        self.table_two = self._table(content.table_two, numeric_from=2)
        self.table_two.setSizeAdjustPolicy(QtGui.QAbstractScrollArea.AdjustToContents)
        self.table_two_note = QtGui.QLabel(content.table_two_note)
        self.table_two_note.setWordWrap(True)
        column.addWidget(self.table_two_note)
        column.addWidget(self.table_two)
        # The paper's Table II proper: poses not used in the fit (the Verify command's).
        self.verification_tables = []
        for title, note, cells in content.verification_tables:
            heading = QtGui.QLabel(f"<b>{_escape(title)}</b>. {_escape(note)}")
            heading.setWordWrap(True)
            column.addWidget(heading)
            table = self._table(cells, numeric_from=2)
            table.setSizeAdjustPolicy(QtGui.QAbstractScrollArea.AdjustToContents)
            column.addWidget(table)
            self.verification_tables.append(table)
        column.addStretch(1)
        self.tabs.addTab(page, TAB_NAMES[1])
        self.figures_page = QtGui.QWidget()
        self.figures_grid = QtGui.QGridLayout(self.figures_page)
        self.figures_scroll = _ResizingScrollArea(self._fit_tiles)
        self.figures_scroll.setWidgetResizable(True)
        # Always there: a bar appearing once the figures are in would narrow the room the
        # tiles were fitted to, and the tab would scroll sideways.
        self.figures_scroll.setVerticalScrollBarPolicy(QtCore.Qt.ScrollBarAlwaysOn)
        self.figures_scroll.setWidget(self.figures_page)
        self.tabs.addTab(self.figures_scroll, TAB_NAMES[2])
        self.identifiability = QtGui.QPlainTextEdit(content.identifiability_text())
        self.identifiability.setReadOnly(True)
        self.identifiability.setObjectName("identifiability")
        self.tabs.addTab(self.identifiability, TAB_NAMES[3])
        self.tabs.currentChanged.connect(self._tab_changed)
        self.tabs.setCurrentIndex(shown)

    @staticmethod
    def _table(cells, numeric_from):
        table = QtGui.QTableWidget(len(cells) - 1, len(cells[0]))
        table.setHorizontalHeaderLabels(cells[0])
        table.verticalHeader().setVisible(False)
        table.setEditTriggers(QtGui.QAbstractItemView.NoEditTriggers)
        for r, row in enumerate(cells[1:]):
            for c, text in enumerate(row):
                item = QtGui.QTableWidgetItem(text)
                if c >= numeric_from:
                    item.setTextAlignment(QtCore.Qt.AlignRight | QtCore.Qt.AlignVCenter)
                table.setItem(r, c, item)
        table.horizontalHeader().setSectionResizeMode(QtGui.QHeaderView.ResizeToContents)
        return table

    # -- figures ---------------------------------------------------------------------
    def _tab_changed(self, index):
        if index == 2:
            self.render_figures()

    def render_figures(self):
        """Render the figures to PNG once, and lay them out two a row."""
        if self.tiles:
            return
        QtGui.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        try:
            for index, figure in enumerate(self.content.figures):
                self.pngs[index] = figure.png()
                tile = FigureTile(self, index)
                self.figures_grid.addWidget(tile, index // 2, index % 2)
                self.tiles.append(tile)
            self.figures_grid.setRowStretch(len(self.tiles) // 2 + 1, 1)
        finally:
            QtGui.QApplication.restoreOverrideCursor()
        self._fit_tiles()

    def tile_width(self):
        """Width (px) of each of two figures a row in the Figures tab as wide as it is now."""
        margins = self.figures_grid.contentsMargins()
        room = (self.figures_scroll.viewport().width() - margins.left() - margins.right()
                - self.figures_grid.horizontalSpacing() - 2 * 4 - 2)
        return max(TILE_MIN_WIDTH, room // 2)

    def _fit_tiles(self):
        width = self.tile_width()
        for tile in self.tiles:
            tile.fit(width)

    def pixmap(self, index):
        pixmap = QtGui.QPixmap()
        pixmap.loadFromData(self.pngs[index], "PNG")
        return pixmap

    def save_png(self, index, path=None):
        """Write figure ``index``'s PNG to ``path`` (asked for when None); returns the path
        written ("" when cancelled)."""
        self.render_figures()
        if path is None:
            path = choose_png_path(self, self.content.figures[index].name)
        if not path:
            return ""
        try:
            write_bytes_atomic(path, self.pngs[index])
        except OSError as error:
            QtGui.QMessageBox.critical(self, "Figure not saved", f"{path}: {error}")
            return ""
        FreeCADGui.getMainWindow().statusBar().showMessage(f"Figure saved: {path}", 10000)
        return path

    def enlarge(self, index):
        """Show figure ``index`` at its full size in a window of its own; returns it."""
        self.render_figures()
        dialog = FigureDialog(self, index)
        dialog.show()
        return dialog


class FigureTile(QtGui.QWidget):
    """One figure in the Figures tab: the picture (click: enlarge), Enlarge and Save PNG..."""

    def __init__(self, view, index):
        super().__init__()
        self.view, self.index = view, index
        figure = view.content.figures[index]
        layout = QtGui.QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 6)
        self.original = view.pixmap(index)
        self.picture = QtGui.QLabel()
        self.fit(TILE_MIN_WIDTH)
        self.picture.setToolTip(f"{figure.title}\nClick to enlarge")
        self.picture.setCursor(QtCore.Qt.PointingHandCursor)
        self.picture.mousePressEvent = lambda _event: view.enlarge(index)
        layout.addWidget(self.picture)
        row = QtGui.QHBoxLayout()
        self.enlarge_button = QtGui.QPushButton("Enlarge")
        self.enlarge_button.clicked.connect(lambda: view.enlarge(index))
        self.save_button = QtGui.QPushButton("Save PNG...")
        self.save_button.setToolTip(f"Write {figure.name} where you choose")
        self.save_button.clicked.connect(lambda: view.save_png(index))
        row.addWidget(self.enlarge_button)
        row.addWidget(self.save_button)
        row.addStretch(1)
        layout.addLayout(row)

    def fit(self, width):
        """Show the figure ``width`` px wide (never wider than its full size)."""
        width = min(int(width), self.original.width())
        if self.picture.pixmap() is None or self.picture.pixmap().width() != width:
            self.picture.setPixmap(self.original.scaledToWidth(width,
                                                               QtCore.Qt.SmoothTransformation))


class _ResizingScrollArea(QtGui.QScrollArea):
    """A scroll area that calls ``on_resize()`` when its size changes."""

    def __init__(self, on_resize):
        super().__init__()
        self.on_resize = on_resize

    def resizeEvent(self, event):  # Qt API
        super().resizeEvent(event)
        self.on_resize()


class FigureDialog(QtGui.QDialog):
    """A figure at full size (scrolled when the screen is smaller), with Save PNG..."""

    def __init__(self, view, index):
        super().__init__(view)
        figure = view.content.figures[index]
        self.setWindowTitle(figure.title)
        self.setAttribute(QtCore.Qt.WA_DeleteOnClose)
        layout = QtGui.QVBoxLayout(self)
        self.picture = QtGui.QLabel()
        self.picture.setPixmap(view.pixmap(index))
        scroll = QtGui.QScrollArea()
        scroll.setWidget(self.picture)
        layout.addWidget(scroll, 1)
        row = QtGui.QHBoxLayout()
        save = QtGui.QPushButton("Save PNG...")
        save.clicked.connect(lambda: view.save_png(index))
        close = QtGui.QPushButton("Close")
        close.clicked.connect(self.close)
        row.addStretch(1)
        row.addWidget(save)
        row.addWidget(close)
        layout.addLayout(row)
        size = self.picture.pixmap().size()
        screen = FreeCADGui.getMainWindow().size()
        self.resize(min(size.width() + 40, screen.width()),
                    min(size.height() + 80, screen.height()))


def _escape(text):
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;"))


__all__ = ["ResultsView", "TAB_NAMES", "choose_png_path"]
