"""The native OpenGL window the 3D view draws in, its y-up orbit camera, and its embedding.

pyqtgraph's stock camera orbits about GL +z (a z-up world); ours is y-up (OpenGL's native frame,
x right, y up, z towards the viewer), so :class:`YUpCamera` replaces the view matrix: azimuth
turns about GL +y, elevation tilts towards +y. :class:`GLSceneWindow` is pyqtgraph's GL view as a
``QOpenGLWindow``; :func:`embed_scene` puts one in a widget layout. What is drawn: ``scene3d``.
"""

from __future__ import annotations

import atexit
import time
from math import cos, radians, sin, tan

import numpy as np
import shiboken6
from OpenGL import GL
from pyqtgraph.opengl.GLViewWidget import GLViewMixin
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets
from PySide6 import QtOpenGL  # QOpenGLWindow (pyqtgraph.Qt does not re-export it)

DEFAULT_CAMERA = {"distance": 3.2, "elevation": 28.0, "azimuth": -35.0}


class YUpCamera:
    """Orbit camera that keeps GL +y (world Up) up on screen (mixed in before GLViewMixin)."""

    def reset(self):
        super().reset()
        self.opts.update(DEFAULT_CAMERA)

    def viewMatrix(self):
        transform = QtGui.QMatrix4x4()
        transform.translate(0.0, 0.0, -self.opts["distance"])
        transform.rotate(self.opts["elevation"], 1, 0, 0)
        transform.rotate(-self.opts["azimuth"], 0, 1, 0)
        centre = self.opts["center"]
        transform.translate(-centre.x(), -centre.y(), -centre.z())
        return transform

    def cameraPosition(self):
        centre = self.opts["center"]
        distance = self.opts["distance"]
        elevation, azimuth = radians(self.opts["elevation"]), radians(self.opts["azimuth"])
        return QtGui.QVector3D(
            centre.x() + distance * cos(elevation) * sin(azimuth),
            centre.y() + distance * sin(elevation),
            centre.z() + distance * cos(elevation) * cos(azimuth),
        )

    def orbit(self, azim, elev):
        self.opts["azimuth"] += azim
        self.opts["elevation"] = float(np.clip(self.opts["elevation"] + elev, -90.0, 90.0))
        self.update()

    def pan(self, dx, dy, dz, relative="global"):
        if relative == "global":
            self.opts["center"] += QtGui.QVector3D(dx, dy, dz)
        else:
            # Screen right/up in world GL coordinates: rows of the view rotation.
            view = np.array(self.viewMatrix().data()).reshape(4, 4).T[:3, :3]
            right, up = view[0], view[1]
            scale = (
                self.opts["distance"]
                * 2.0
                * tan(0.5 * radians(self.opts["fov"]))
                / max(self.width(), 1)
            )
            shift = scale * (-dx * right + dy * up) + scale * dz * view[2]
            self.opts["center"] += QtGui.QVector3D(*shift.tolist())
        self.update()


_EMBEDDED: dict = {}  # id(container) → (container, scene), while the container exists


def embed_scene(scene: "GLSceneWindow", parent=None) -> QtWidgets.QWidget:
    """A widget showing ``scene`` (QWidget.createWindowContainer), for layouts and docks.

    The container owns the native window on the C++ side, but PySide does not know that: were
    the scene's Python wrapper deleted first (PySide deletes Python-owned objects in any order
    at exit), the container would keep a dangling pointer and crash. So the scene stays
    referenced while its container exists, and containers still alive at interpreter exit are
    deleted (taking their scene with them) before PySide's own clean-up runs.
    """
    global _EXIT_HOOK
    container = QtWidgets.QWidget.createWindowContainer(scene, parent)
    key = id(container)
    _EMBEDDED[key] = (container, scene)
    container.destroyed.connect(lambda *_: _EMBEDDED.pop(key, None))
    if not _EXIT_HOOK:
        atexit.register(_delete_containers)  # atexit runs last-registered first: before PySide's
        _EXIT_HOOK = True
    return container


_EXIT_HOOK = False


def _delete_containers() -> None:
    for container, _scene in list(_EMBEDDED.values()):
        if shiboken6.isValid(container):
            shiboken6.delete(container)
    _EMBEDDED.clear()


class GLSceneWindow(YUpCamera, GLViewMixin, QtOpenGL.QOpenGLWindow):
    """pyqtgraph's GL view as a native ``QOpenGLWindow`` (embedded with createWindowContainer).

    Why not ``GLViewWidget`` (a QOpenGLWidget): a QOpenGLWidget renders into an offscreen
    framebuffer that Qt then composites with the *whole* main window through OpenGL on every
    update of any widget; on software OpenGL (llvmpipe) that upload + composition + full-window
    swap cost more than drawing the scene. A native GL window swaps only its own pixels and
    leaves the rest of the window on the plain raster backing store.
    """

    drop_paths = QtCore.Signal(list)  # local file paths dropped onto the 3D view

    def __init__(self):
        super().__init__()  # NoPartialUpdate: every frame redraws all, no extra blit
        surface = QtGui.QSurfaceFormat.defaultFormat()
        surface.setDepthBufferSize(24)
        surface.setSwapInterval(0)  # never wait for a (virtual) vertical blank
        self.setFormat(surface)

    # QWidget API that GLViewMixin and pyqtgraph's items expect from their view.
    def devicePixelRatioF(self) -> float:
        return float(self.devicePixelRatio())

    def rect(self) -> QtCore.QRect:
        return QtCore.QRect(0, 0, self.width(), self.height())

    def render_image(self) -> QtGui.QImage:
        """The scene drawn now, read back (for PNG export and tests; never per frame).

        Draws into the back buffer without swapping and reads it back, so the window on
        screen is untouched; the text labels (QPainter) are in the picture too.
        """
        if not self.isValid():
            # The GL context is made on the first expose; a window just shown may not have
            # had one yet.
            self.update()
            deadline = time.monotonic() + 5.0
            while not self.isValid() and time.monotonic() < deadline:
                QtGui.QGuiApplication.processEvents(
                    QtCore.QEventLoop.ProcessEventsFlag.AllEvents, 20
                )
            if not self.isValid():
                return QtGui.QImage()
        self.makeCurrent()
        ratio = self.devicePixelRatio()
        GL.glViewport(0, 0, int(self.width() * ratio), int(self.height() * ratio))
        self.paintGL()
        image = self.grabFramebuffer()
        self.doneCurrent()
        return image

    def event(self, event):
        # A native child window gets its own drag-and-drop events: hand dropped files to the app.
        kind = event.type()
        if kind in (QtCore.QEvent.Type.DragEnter, QtCore.QEvent.Type.DragMove):
            if event.mimeData().hasUrls():
                event.acceptProposedAction()
                return True
        elif kind == QtCore.QEvent.Type.Drop:
            paths = [url.toLocalFile() for url in event.mimeData().urls() if url.isLocalFile()]
            if paths:
                event.acceptProposedAction()
                self.drop_paths.emit(paths)
                return True
        return super().event(event)
