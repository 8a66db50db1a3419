"""Replay → Score the engines…: every engine on the loaded log (or the selected range), as
``imuscope score`` prints it, with the best figure of each column in bold and a button that
puts the chosen engine on screen."""

from __future__ import annotations

from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from imuscope.core.analysis.scoring import SCORE_COLUMNS, EngineScore, best_rows, figure_text

HEADINGS = ("engine", *(column.title for column in SCORE_COLUMNS))


def scores_text(scores: list[EngineScore], title: str) -> str:
    """Tab-separated, with a comment line saying what was scored (what Copy takes)."""
    lines = [f"# {title}", "\t".join(HEADINGS)]
    for s in scores:
        lines.append(
            "\t".join([s.label, *(figure_text(c.value(s), c.digits) for c in SCORE_COLUMNS)])
        )
    return "\n".join(lines) + "\n"


class ScoreDialog(QtWidgets.QDialog):
    engine_chosen = QtCore.Signal(str)  # the chosen row's engine spec
    score_chosen = QtCore.Signal(
        object
    )  # the chosen row's EngineScore (its engine and its detector)

    def __init__(
        self,
        scores: list[EngineScore],
        title: str,
        note: str,
        parent=None,
        swept: tuple[str, list[float]] | None = None,
        pages: list[tuple[str, list[EngineScore]]] | None = None,
    ):
        """``swept``: (parameter, its value on each row) for a tuning: a chart of the error
        against the value is drawn under the table. ``pages``: (name, scores) of further tables
        to show in place of ``scores`` (each log of a scoring over several), chosen above it."""
        super().__init__(parent)
        self.setWindowTitle(f"Engines on {title}")
        self.note = QtWidgets.QLabel(note)
        self.note.setWordWrap(True)
        self.table = QtWidgets.QTableWidget(0, len(HEADINGS))
        self.table.setHorizontalHeaderLabels(HEADINGS)
        for c, column in enumerate(SCORE_COLUMNS):
            self.table.horizontalHeaderItem(c + 1).setToolTip(column.description)
        self.table.verticalHeader().setVisible(False)
        self.table.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.SingleSelection)
        self.pages = [(title, scores), *(pages or [])]
        self.page_box = QtWidgets.QComboBox(toolTip="The table to show")
        for name, _ in self.pages:
            self.page_box.addItem(name)
        self.page_box.currentIndexChanged.connect(lambda i: self.show_page(i))
        self.show_page(0)
        self.table.itemSelectionChanged.connect(self._on_selection)
        self.table.itemDoubleClicked.connect(lambda item: self._use(item.row()))
        self.use_button = QtWidgets.QPushButton("Use this engine")
        self.use_button.setEnabled(False)
        self.use_button.clicked.connect(lambda: self._use(self.table.currentRow()))
        copy_button = QtWidgets.QPushButton("Copy")
        copy_button.clicked.connect(
            lambda: QtWidgets.QApplication.clipboard().setText(self.text)
        )  # the table shown
        close_button = QtWidgets.QPushButton("Close")
        close_button.clicked.connect(self.close)
        buttons = QtWidgets.QHBoxLayout()
        buttons.addWidget(self.use_button)
        buttons.addStretch(1)
        buttons.addWidget(copy_button)
        buttons.addWidget(close_button)
        layout = QtWidgets.QVBoxLayout(self)
        layout.addWidget(self.note)
        if len(self.pages) > 1:
            layout.addWidget(self.page_box)
        layout.addWidget(self.table, 1)
        self.chart = None if swept is None else self._sweep_chart(*swept)
        if self.chart is not None:
            layout.addWidget(self.chart, 1)
        layout.addLayout(buttons)
        header = self.table.horizontalHeader()
        width = sum(header.sectionSize(i) for i in range(self.table.columnCount())) + 40
        self.resize(
            max(width, 640),
            120
            + self.table.verticalHeader().defaultSectionSize() * (len(scores) + 3)
            + (260 if self.chart is not None else 0)
            + (30 if len(self.pages) > 1 else 0),
        )

    def show_page(self, index: int) -> None:
        """Fill the table with the scores of page ``index`` (0: the ones given first)."""
        name, scores = self.pages[index]
        self.scores = scores
        self.text = scores_text(scores, name)
        self.table.clearSelection()
        self.table.setRowCount(len(scores))
        best = best_rows(scores)
        bold = QtGui.QFont(self.font())
        bold.setBold(True)
        for r, score in enumerate(scores):
            self.table.setItem(r, 0, QtWidgets.QTableWidgetItem(score.label))
            for c, column in enumerate(SCORE_COLUMNS):
                item = QtWidgets.QTableWidgetItem(figure_text(column.value(score), column.digits))
                item.setTextAlignment(
                    QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter
                )
                if best.get(c) == r:
                    item.setFont(bold)
                self.table.setItem(r, c + 1, item)
        self.table.resizeColumnsToContents()
        if self.page_box.currentIndex() != index:
            self.page_box.setCurrentIndex(index)

    def _sweep_chart(self, parameter: str, values: list[float]):
        """The error column that tells the rows apart against the swept value (None: none does)."""
        import math

        import pyqtgraph as pg

        for column in SCORE_COLUMNS:
            figures = [column.value(s) for s in self.scores]
            if (
                column.error
                and all(math.isfinite(f) for f in figures)
                and len({round(f, 9) for f in figures}) > 1
            ):
                break
        else:
            return None
        order = sorted(range(len(values)), key=values.__getitem__)
        chart = pg.PlotWidget(background="w")
        chart.setMinimumHeight(220)
        chart.plot(
            [values[i] for i in order],
            [figures[i] for i in order],
            pen=pg.mkPen("#4a90e2", width=2),
            symbol="o",
            symbolBrush="#4a90e2",
            symbolPen=None,
        )
        best = min(range(len(figures)), key=figures.__getitem__)
        chart.plot(
            [values[best]],
            [figures[best]],
            pen=None,
            symbol="o",
            symbolSize=12,
            symbolBrush="#e8514a",
            symbolPen=None,
        )
        chart.setLabel("bottom", parameter)
        chart.setLabel("left", column.title)
        chart.showGrid(x=True, y=True, alpha=0.3)
        chart.setTitle(f"{column.title} for each {parameter} scored; red: the lowest")
        positive = [v for v in values if v > 0]
        if len(positive) == len(values) and max(values) >= 8 * min(values):
            chart.setLogMode(x=True)  # values spread by factors (¼×…4×): evenly along the axis
            chart.getAxis("bottom").setTicks(
                [[(math.log10(v), f"{v:g}") for v in sorted(set(values))]]
            )
        self.chart_figures = (column.title, [values[i] for i in order], [figures[i] for i in order])
        return chart

    def value(self, engine: str, heading: str) -> str:
        """The cell shown for the row ``engine`` (its label) under ``heading`` (for tests and scripts)."""
        row = [s.label for s in self.scores].index(engine)
        return self.table.item(row, HEADINGS.index(heading)).text()

    def is_best(self, engine: str, heading: str) -> bool:
        row = [s.label for s in self.scores].index(engine)
        return self.table.item(row, HEADINGS.index(heading)).font().bold()

    def _on_selection(self) -> None:
        self.use_button.setEnabled(self.table.currentRow() >= 0)

    def _use(self, row: int) -> None:
        if 0 <= row < len(self.scores):
            self.engine_chosen.emit(self.scores[row].engine)
            self.score_chosen.emit(self.scores[row])
