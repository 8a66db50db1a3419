"""Text labels in the 3D view, every one drawn in one QPainter pass a frame (the compass letters,
the axis tips)."""

from __future__ import annotations

from pyqtgraph.opengl.GLGraphicsItem import GLGraphicsItem
from pyqtgraph.Qt import QtCore, QtGui


class LabelGroup:
    """Labels that move together: at 3D points in ``anchor``'s coordinates (an item whose
    transform they follow, the board's axis tips), or the world's when ``anchor`` is None."""

    def __init__(self, owner: "GLLabels", labels, font: QtGui.QFont, anchor=None):
        self.owner, self.anchor = owner, anchor
        self.font = QtGui.QFont(font)
        self.shown = True
        metrics = QtGui.QFontMetrics(self.font)
        self.labels = []
        for position, text, colour in labels:
            rect = metrics.tightBoundingRect(text)  # centre the text on its point
            self.labels.append(
                (
                    QtGui.QVector4D(*[float(v) for v in position], 1.0),
                    text,
                    QtGui.QColor(colour),
                    QtCore.QPointF(-rect.width() / 2.0, rect.height() / 2.0),
                )
            )

    def setVisible(self, visible: bool) -> None:
        self.shown = bool(visible)
        self.owner.update()

    def visible(self) -> bool:
        return self.shown


class GLLabels(GLGraphicsItem):
    """Groups of text at 3D points, all drawn in one QPainter pass (add it to the view last).

    pyqtgraph's GLTextItem opens a QPainter on the GL window per label per frame; on software
    OpenGL each QPainter session costs about a third of a millisecond, so seven labels cost more
    than the board and the grid together. One item for every group: one session a frame.
    """

    def __init__(self):
        super().__init__()
        self.setGLOptions("translucent")
        self.groups: list[LabelGroup] = []

    def add_group(self, labels, font: QtGui.QFont, anchor=None) -> LabelGroup:
        """``labels``: (position (3,), text, colour) in ``anchor``'s coordinates (None: the world's)."""
        group = LabelGroup(self, labels, font, anchor)
        self.groups.append(group)
        return group

    def paint(self):
        view = self.view()
        groups = [
            group
            for group in self.groups
            if group.shown and group.labels and (group.anchor is None or group.anchor.visible())
        ]
        if view is None or not groups:
            return
        self.setupGLState()
        width, height = float(view.width()), float(view.height())
        world_mvp = self.mvpMatrix()  # a top-level item: the camera's projection × view
        painter = QtGui.QPainter(view)
        painter.setRenderHint(QtGui.QPainter.RenderHint.TextAntialiasing)
        for group in groups:
            mvp = world_mvp if group.anchor is None else world_mvp * group.anchor.viewTransform()
            painter.setFont(group.font)
            for position, text, colour, offset in group.labels:
                clip = mvp.map(position)
                if clip.w() <= 1e-6:
                    continue  # behind the camera
                x = (clip.x() / clip.w() + 1.0) * 0.5 * width
                y = (1.0 - clip.y() / clip.w()) * 0.5 * height
                painter.setPen(colour)
                painter.drawText(QtCore.QPointF(x, y) + offset, text)
        painter.end()
