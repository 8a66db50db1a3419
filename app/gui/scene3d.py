"""The 3D view: the board, its sensor axes, the ground, a compass rose, field vectors and the path.

Drawn in OpenGL's native frame (x right, y up, z towards the viewer, depth along −z). Every world
(ENU) position or direction goes through :func:`imuscope.core.frames.enu_to_gl` / ``ENU_TO_GL`` — the one
mapping of interfaces.md; nothing here converts frames by hand. The scene is built once in
``__init__``; a frame only changes item transforms and line data. The native GL window it is
drawn in and its y-up camera: ``gl_window``.
"""

from __future__ import annotations

from math import radians

import numpy as np
import pyqtgraph.opengl as gl
from pyqtgraph.Qt import QtGui

from imuscope.app.gui.gl_labels import GLLabels
from imuscope.app.gui.gl_window import DEFAULT_CAMERA, GLSceneWindow
from imuscope.app.gui.uncertainty_view import SceneUncertainty
from imuscope.core.frames import ENU_TO_GL, enu_to_gl, quat_to_matrix
from imuscope.core.session.plot_table import X_COLOUR, Y_COLOUR, Z_COLOUR

BOARD_SIZE_M = np.array([0.40, 0.32, 0.05])  # drawn size (exaggerated so it reads at room scale)
AXIS_LENGTH_M = 0.38
VECTOR_LENGTH_M = 0.6  # gravity / field arrows, unit vectors drawn this long
VELOCITY_SCALE_S = 0.5  # velocity arrow length = speed × this
COMPASS_RADIUS_M = 1.5
GRID_SIZE_M = 10.0
GRID_STEP_DOWN_M = 0.5  # the grid steps down under a sinking board by this much at a time
GRID_CLEARANCE_M = 0.1  # … once its centre is this far under the ground
MAX_TRAIL_POINTS = 800  # a fading tail needs no more; each point is uploaded every frame
PATH_AHEAD_ALPHA = 0.3  # a replay's path still to come, drawn faint
MAX_PATH_POINTS = 4000  # a replay's whole path: enough for an hour's walk to keep its corners

COMPARE_TRAIL_COLOUR = (
    "#ff79c6"  # the second trajectory; the compare box shows it beside its entries
)


def _rgba(hex_colour: str, alpha: float = 1.0) -> tuple[float, float, float, float]:
    colour = QtGui.QColor(hex_colour)
    return (colour.redF(), colour.greenF(), colour.blueF(), alpha)


def _qmatrix(matrix4: np.ndarray) -> QtGui.QMatrix4x4:
    return QtGui.QMatrix4x4(*np.asarray(matrix4, dtype=float).reshape(-1).tolist())


def enu_to_gl_matrix4() -> np.ndarray:
    """ENU_TO_GL as a 4×4 homogeneous transform."""
    matrix = np.eye(4)
    matrix[:3, :3] = ENU_TO_GL
    return matrix


def board_gl_matrix(quat_sensor_to_enu, position_enu_m=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4×4 taking board (sensor-frame) points to GL: ENU_TO_GL · [R(q) | p]."""
    pose = np.eye(4)
    pose[:3, :3] = quat_to_matrix(np.asarray(quat_sensor_to_enu, dtype=float))
    pose[:3, 3] = np.asarray(position_enu_m, dtype=float)
    return enu_to_gl_matrix4() @ pose


def _box_mesh(size: np.ndarray) -> gl.MeshData:
    """A box centred on the origin with one colour per face (top +z is the PCB's component side)."""
    hx, hy, hz = size / 2.0
    corners = np.array(
        [[sx * hx, sy * hy, sz * hz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)]
    )
    # corner index = (sz>0)*4 + (sy>0)*2 + (sx>0)
    quads = {
        "top": (4, 5, 7, 6),
        "bottom": (0, 2, 3, 1),
        "+x": (1, 3, 7, 5),
        "-x": (0, 4, 6, 2),
        "+y": (2, 6, 7, 3),
        "-y": (0, 1, 5, 4),
    }
    colours = {
        "top": (0.10, 0.55, 0.25, 1.0),
        "bottom": (0.12, 0.20, 0.15, 1.0),
        "+x": (0.75, 0.30, 0.28, 1.0),
        "-x": (0.45, 0.45, 0.45, 1.0),
        "+y": (0.35, 0.65, 0.35, 1.0),
        "-y": (0.45, 0.45, 0.45, 1.0),
    }
    faces, face_colours = [], []
    for name, (a, b, c, d) in quads.items():
        faces += [(a, b, c), (a, c, d)]
        face_colours += [colours[name], colours[name]]
    return gl.MeshData(vertexes=corners, faces=np.array(faces), faceColors=np.array(face_colours))


def _box_edges(size: np.ndarray) -> np.ndarray:
    """The 12 edges of a box centred on the origin, as vertex pairs (for mode="lines")."""
    hx, hy, hz = size / 2.0
    corners = np.array(
        [[sx * hx, sy * hy, sz * hz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)]
    )
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    return corners[np.array(edges).ravel()]


class Scene3D(GLSceneWindow):
    """The 3D view. Feed it with :meth:`set_pose`, :meth:`set_vectors`, :meth:`set_trail`."""

    def __init__(self):
        super().__init__()
        self.setBackgroundColor((24, 26, 30))
        self.follow_device = True
        self._board_position_enu = np.zeros(3)
        self._grid_origin = np.eye(4)  # the grid's placement under the board (whole metres)
        self.labels = GLLabels()  # every text label, drawn in one pass after the rest (added last)
        self._build_world()
        self._build_board()
        self._build_vectors()
        self._build_trails()
        self.uncertainty = SceneUncertainty(self)  # the 2σ ellipse at the board (an INS's results)
        self.addItem(self.labels)

    # --- construction (once) ---------------------------------------------------------------
    def _build_world(self) -> None:
        # No line smoothing: on software OpenGL smoothed lines made the grid the costliest item.
        self.grid = gl.GLGridItem(color=(255, 255, 255, 40), antialias=False)
        self.grid.setSize(GRID_SIZE_M, GRID_SIZE_M)
        self.grid.setSpacing(0.5, 0.5)
        self.grid.setTransform(
            _qmatrix(enu_to_gl_matrix4())
        )  # its local xy plane is the ENU ground
        self.addItem(self.grid)

        radius = COMPASS_RADIUS_M
        angles = np.linspace(0, 2 * np.pi, 73)
        circle_enu = np.column_stack(
            [radius * np.cos(angles), radius * np.sin(angles), np.zeros_like(angles)]
        )
        circle_segments = np.repeat(circle_enu, 2, axis=0)[
            1:-1
        ]  # consecutive pairs, for mode="lines"
        cross_enu = np.array(
            [[0, -radius, 0], [0, radius, 0], [-radius, 0, 0], [radius, 0, 0]], dtype=float
        )
        # Circle and cross in one item: every item costs a shader bind and a draw call per frame.
        self.compass_rose = gl.GLLinePlotItem(
            pos=enu_to_gl(np.vstack([circle_segments, cross_enu])),
            mode="lines",
            width=1.0,
            color=(0.8, 0.8, 0.8, 0.35),
            glOptions="translucent",
        )
        self.addItem(self.compass_rose)
        north_enu = np.array([[0, radius * 0.75, 0], [0, radius, 0]], dtype=float)
        self.compass_north = gl.GLLinePlotItem(
            pos=enu_to_gl(north_enu), width=3.0, color=_rgba("#e8514a")
        )
        self.addItem(self.compass_north)
        font = QtGui.QFont("Sans Serif", 12)
        font.setBold(True)
        labels = []
        for label, direction in (
            ("N", (0, 1, 0)),
            ("E", (1, 0, 0)),
            ("S", (0, -1, 0)),
            ("W", (-1, 0, 0)),
        ):
            position = enu_to_gl(np.array(direction, dtype=float) * radius * 1.1)
            labels.append((position, label, "#e8514a" if label == "N" else "#d2d2d2"))
        self.compass_labels = self.labels.add_group(labels, font)

    def _build_board(self) -> None:
        self.board = gl.GLMeshItem(
            meshdata=_box_mesh(BOARD_SIZE_M), smooth=False, shader=None, glOptions="opaque"
        )
        self.addItem(self.board)
        # Axes and labels are children: they inherit the board transform (sensor frame).
        axes = np.array(
            [
                [0, 0, 0],
                [AXIS_LENGTH_M, 0, 0],
                [0, 0, 0],
                [0, AXIS_LENGTH_M, 0],
                [0, 0, 0],
                [0, 0, AXIS_LENGTH_M],
            ],
            dtype=float,
        )
        colours = np.array([_rgba(X_COLOUR)] * 2 + [_rgba(Y_COLOUR)] * 2 + [_rgba(Z_COLOUR)] * 2)
        self.board_axes = gl.GLLinePlotItem(
            pos=axes, color=colours, mode="lines", width=4.0, glOptions="opaque"
        )
        self.board_axes.setParentItem(self.board)
        font = QtGui.QFont("Sans Serif", 11)
        font.setBold(True)
        tips = []
        for i, (label, colour) in enumerate((("x", X_COLOUR), ("y", Y_COLOUR), ("z", Z_COLOUR))):
            tip = np.zeros(3)
            tip[i] = AXIS_LENGTH_M * 1.12
            tips.append((tip, label, colour))
        self.axis_labels = self.labels.add_group(
            tips, font, anchor=self.board
        )  # they turn with the board
        # The compared attitude (another engine's, the reference): the board's outline in the
        # compare colour, around the board, so the two attitudes differ where they are drawn.
        self.board_compare = gl.GLLinePlotItem(
            pos=_box_edges(BOARD_SIZE_M * 1.08),
            mode="lines",
            width=1.5,
            color=_rgba(COMPARE_TRAIL_COLOUR, 0.95),
            glOptions="translucent",
        )
        self.board_compare.setVisible(False)
        self.addItem(self.board_compare)
        self.set_pose(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3))

    def _build_vectors(self) -> None:
        # Gravity, field and velocity arrows in one item (mode="lines", 2 + 2 + 6 vertices, one
        # colour per vertex): each GL item costs a shader bind and ~20 GL calls per frame. A
        # hidden arrow is a zero-length segment.
        colours = [_rgba("#f5f5f5", 0.9)] * 2 + [_rgba("#c678dd", 0.9)] * 2 + [_rgba("#f0ad4e")] * 6
        self.vector_colours = np.array(colours, dtype=np.float32)
        self._vector_points_enu = np.zeros((10, 3))
        self.vectors = gl.GLLinePlotItem(
            pos=np.zeros((10, 3)),
            color=self.vector_colours,
            mode="lines",
            width=2.5,
            glOptions="translucent",
        )
        self.addItem(self.vectors)

    def _build_trails(self) -> None:
        self.trail = gl.GLLinePlotItem(
            pos=np.zeros((2, 3)), color=(0.3, 0.8, 1.0, 0.0), width=2.0, glOptions="translucent"
        )
        self.addItem(self.trail)
        # A second engine's trajectory, side by side (replay comparison).
        self.trail_compare = gl.GLLinePlotItem(
            pos=np.zeros((2, 3)),
            color=_rgba(COMPARE_TRAIL_COLOUR, 0.8),
            width=1.5,
            glOptions="translucent",
        )
        self.trail_compare.setVisible(False)
        self.addItem(self.trail_compare)

    # --- per frame -------------------------------------------------------------------------
    def set_pose(self, quat_sensor_to_enu: np.ndarray, position_enu_m: np.ndarray) -> None:
        """Place the board: attitude sensor→ENU (w-first) and position in ENU metres."""
        quat = np.asarray(quat_sensor_to_enu, dtype=float)
        if not np.all(np.isfinite(quat)) or np.linalg.norm(quat) < 1e-9:
            quat = np.array([1.0, 0.0, 0.0, 0.0])
        position = np.asarray(position_enu_m, dtype=float)
        if not np.all(np.isfinite(position)):
            position = np.zeros(3)
        self._quat = quat
        self._rotation = quat_to_matrix(quat)  # sensor → ENU, for the arrows (set_vectors) too
        self._board_position_enu = position
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = self._rotation, position
        self.board.setTransform(
            _qmatrix(enu_to_gl_matrix4() @ pose)
        )  # board_gl_matrix(quat, position)
        # The ground grid follows the board in whole metres, so a long walk never leaves it; and
        # it steps down (half metres) under a board that sank below it (a live drift in height),
        # so the board is never seen from under the floor.
        grid_origin = np.eye(4)
        grid_origin[:2, 3] = np.round(position[:2])
        if position[2] < -GRID_CLEARANCE_M:
            grid_origin[2, 3] = GRID_STEP_DOWN_M * np.floor(position[2] / GRID_STEP_DOWN_M)
        if not np.array_equal(grid_origin, self._grid_origin):  # it moves in whole steps: seldom
            self._grid_origin = grid_origin
            self.grid.setTransform(_qmatrix(enu_to_gl_matrix4() @ grid_origin))
        if self.follow_device:
            self.opts["center"] = QtGui.QVector3D(*enu_to_gl(position).tolist())
        self.update()

    def set_compare_pose(self, quat_sensor_to_enu: np.ndarray | None) -> None:
        """The compared attitude as an outline around the board (None or no value: hidden)."""
        quat = None if quat_sensor_to_enu is None else np.asarray(quat_sensor_to_enu, dtype=float)
        if quat is None or not np.all(np.isfinite(quat)) or np.linalg.norm(quat) < 1e-9:
            if self.board_compare.visible():
                self.board_compare.setVisible(False)
            return
        self.board_compare.setTransform(_qmatrix(board_gl_matrix(quat, self._board_position_enu)))
        self.board_compare.setVisible(True)

    def set_vectors(
        self, acc_g: np.ndarray | None, mag_gauss: np.ndarray | None, vel_enu_mps: np.ndarray | None
    ) -> None:
        """Measured gravity (−specific force) and magnetic field, rotated into the world by the
        current attitude, and the velocity arrow; each drawn from the board's centre."""
        origin = self._board_position_enu
        points = np.repeat(origin[None, :], 10, axis=0)  # all hidden (zero length) unless set below
        shown = {}

        def unit_world(direction_sensor):
            if (
                direction_sensor is None
                or not np.all(np.isfinite(direction_sensor))
                or np.linalg.norm(direction_sensor) < 1e-9
            ):
                return None
            world = self._rotation @ np.asarray(
                direction_sensor, dtype=float
            )  # quat_rotate(self._quat, …)
            return world / np.linalg.norm(world) * VECTOR_LENGTH_M

        for name, first, direction in (
            ("gravity", 0, None if acc_g is None else -np.asarray(acc_g, dtype=float)),
            ("field", 2, mag_gauss),
        ):
            world = unit_world(direction)
            shown[name] = world is not None
            if world is not None:
                points[first + 1] = origin + world
        speed_ok = (
            vel_enu_mps is not None
            and np.all(np.isfinite(vel_enu_mps))
            and np.linalg.norm(vel_enu_mps) >= 1e-3
        )
        shown["velocity"] = bool(speed_ok)
        if speed_ok:
            tip = origin + np.asarray(vel_enu_mps, dtype=float) * VELOCITY_SCALE_S
            shaft = tip - origin
            length = np.linalg.norm(shaft)
            back = -shaft / length * min(0.08, 0.4 * length)
            side = np.cross(shaft / length, [0.0, 0.0, 1.0])
            if np.linalg.norm(side) < 1e-6:
                side = np.array([1.0, 0.0, 0.0])
            side = side / np.linalg.norm(side) * np.linalg.norm(back) * 0.6
            points[4:] = [origin, tip, tip, tip + back + side, tip, tip + back - side]
        self.vectors_shown = shown  # which arrows are drawn, for tests and status
        self._vector_points_enu = points
        self.vectors.setData(pos=enu_to_gl(points).astype(np.float32))

    def set_trail(
        self, time_s: np.ndarray, pos_enu_m: np.ndarray, tail_s: float, now_s: float | None = None
    ) -> None:
        """The trajectory up to ``now_s``, fading out over the last ``tail_s`` seconds."""
        time_s = np.asarray(time_s, dtype=float)
        pos = np.asarray(pos_enu_m, dtype=float)
        if now_s is None:
            now_s = time_s[-1] if len(time_s) else 0.0
        lo = int(np.searchsorted(time_s, now_s - tail_s, side="left"))
        hi = int(np.searchsorted(time_s, now_s, side="right"))
        time_s, pos = time_s[lo:hi], pos[lo:hi]
        keep = np.all(np.isfinite(pos), axis=1)
        time_s, pos = time_s[keep], pos[keep]
        if len(time_s) < 2:
            self.trail.setVisible(False)
            return
        if len(time_s) > MAX_TRAIL_POINTS:
            step = int(np.ceil(len(time_s) / MAX_TRAIL_POINTS))
            index = np.r_[np.arange(0, len(time_s) - 1, step), len(time_s) - 1]
            time_s, pos = time_s[index], pos[index]
        age = np.clip((now_s - time_s) / max(tail_s, 1e-6), 0.0, 1.0)
        colours = np.empty((len(time_s), 4))
        colours[:, :3] = (0.30, 0.80, 1.00)
        colours[:, 3] = 0.95 * (1.0 - age) ** 1.5
        self.trail.setData(pos=enu_to_gl(pos), color=colours)
        self.trail.setVisible(True)

    def set_path(self, time_s: np.ndarray, pos_enu_m: np.ndarray, now_s: float) -> None:
        """A replay's whole trajectory: bright up to ``now_s`` (where the board is), dim after."""
        time_s = np.asarray(time_s, dtype=float)
        pos = np.asarray(pos_enu_m, dtype=float)
        keep = np.all(np.isfinite(pos), axis=1)
        time_s, pos = time_s[keep], pos[keep]
        if len(time_s) < 2:
            self.trail.setVisible(False)
            return
        if len(time_s) > MAX_PATH_POINTS:
            step = int(np.ceil(len(time_s) / MAX_PATH_POINTS))
            index = np.r_[np.arange(0, len(time_s) - 1, step), len(time_s) - 1]
            time_s, pos = time_s[index], pos[index]
        colours = np.empty((len(time_s), 4))
        colours[:, :3] = (0.30, 0.80, 1.00)
        colours[:, 3] = np.where(time_s <= now_s, 0.95, PATH_AHEAD_ALPHA)
        self.trail.setData(pos=enu_to_gl(pos), color=colours)
        self.trail.setVisible(True)
        self.path_points = len(time_s)  # what is drawn (for tests and the fit)

    def set_compare_trail(self, pos_enu_m: np.ndarray | None) -> None:
        """A second engine's whole trajectory (None hides it)."""
        if pos_enu_m is None or len(pos_enu_m) < 2:
            self.trail_compare.setVisible(False)
            return
        pos = np.asarray(pos_enu_m, dtype=float)
        pos = pos[np.all(np.isfinite(pos), axis=1)]
        if len(pos) > MAX_TRAIL_POINTS:
            pos = pos[:: int(np.ceil(len(pos) / MAX_TRAIL_POINTS))]
        self.trail_compare.setData(pos=enu_to_gl(pos))
        self.trail_compare.setVisible(len(pos) >= 2)

    def reset_view(self) -> None:
        self.opts.update(DEFAULT_CAMERA)
        self.opts["center"] = QtGui.QVector3D(*enu_to_gl(self._board_position_enu).tolist())
        self.update()

    def top_view(self) -> None:
        """Look straight down on the ground: a map, north up and east to the right."""
        self.opts["elevation"], self.opts["azimuth"] = 90.0, 0.0
        self.update()

    def fit_view(self, points_enu: np.ndarray, margin: float = 1.15) -> bool:
        """Centre the camera on ``points_enu`` (N, 3; NaN rows ignored) and back off until the
        sphere around them fits the narrower side of the view. False when there are none."""
        points = np.asarray(points_enu, dtype=float).reshape(-1, 3)
        points = points[np.all(np.isfinite(points), axis=1)]
        if not len(points):
            return False
        low, high = points.min(axis=0), points.max(axis=0)
        radius = max(0.5 * float(np.linalg.norm(high - low)), float(BOARD_SIZE_M.max()))
        half_fov = 0.5 * radians(
            self.opts["fov"]
        )  # vertical; the narrower side when wider than tall
        aspect = max(self.width(), 1) / max(self.height(), 1)
        half_fov = min(half_fov, np.arctan(np.tan(half_fov) * aspect))
        self.opts["center"] = QtGui.QVector3D(*enu_to_gl(0.5 * (low + high)).tolist())
        self.opts["distance"] = margin * radius / np.sin(half_fov)
        self.update()
        return True

    def project_enu(self, point_enu: np.ndarray) -> tuple[float, float]:
        """Widget pixel (x right, y down) where a world ENU point is drawn."""
        gl_point = enu_to_gl(np.asarray(point_enu, dtype=float))
        region = self.getViewport()
        mvp = self.projectionMatrix(region, region) * self.viewMatrix()
        ndc = mvp.map(QtGui.QVector3D(*gl_point.tolist()))
        return ((ndc.x() + 1.0) * 0.5 * self.width(), (1.0 - ndc.y()) * 0.5 * self.height())
