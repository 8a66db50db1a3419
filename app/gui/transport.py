"""Replay transport: play/pause, speed, step, seek slider with the time, loop.

:class:`PlaybackClock` is the Qt-free logic (time advances by wall time × speed, clamps or loops
at the ends); :class:`TransportBar` is its widget. The window owns one clock and drives it from its
display timer, so playback never runs faster than the screen can show.
"""

from __future__ import annotations

import numpy as np
from pyqtgraph.Qt import QtCore, QtWidgets

SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 0.0)  # 0.0 = as fast as possible
FAST_AS_POSSIBLE_FACTOR = 100.0  # "as fast as possible": 100 s of log per second of wall time
SLIDER_STEPS = 10_000


def speed_label(speed: float) -> str:
    return "as fast as possible" if speed == 0.0 else f"{speed:g}×"


class PlaybackClock:
    """Playback position over a log with sample times ``time_s`` (seconds, non-decreasing)."""

    def __init__(self):
        self.time_s = np.zeros(1)
        self.position_s = 0.0
        self.playing = False
        self.speed = 1.0
        self.loop = False

    def load(self, time_s: np.ndarray) -> None:
        self.time_s = np.asarray(time_s, dtype=float)
        self.position_s = float(self.time_s[0]) if len(self.time_s) else 0.0
        self.playing = False

    @property
    def start_s(self) -> float:
        return float(self.time_s[0]) if len(self.time_s) else 0.0

    @property
    def stop_s(self) -> float:
        return float(self.time_s[-1]) if len(self.time_s) else 0.0

    def index(self) -> int:
        """Index of the last sample at or before the position."""
        return int(
            np.clip(
                np.searchsorted(self.time_s, self.position_s + 1e-9, side="right") - 1,
                0,
                max(len(self.time_s) - 1, 0),
            )
        )

    def seek(self, time_s: float) -> None:
        self.position_s = float(np.clip(time_s, self.start_s, self.stop_s))

    def step(self, samples: int) -> None:
        """Move by whole samples (negative: back); pauses playback."""
        self.playing = False
        index = int(np.clip(self.index() + samples, 0, max(len(self.time_s) - 1, 0)))
        self.position_s = float(self.time_s[index]) if len(self.time_s) else 0.0

    def advance(self, wall_dt_s: float) -> None:
        """Called every display frame with the wall time since the previous one."""
        if not self.playing:
            return
        factor = FAST_AS_POSSIBLE_FACTOR if self.speed == 0.0 else self.speed
        target = self.position_s + wall_dt_s * factor
        if target >= self.stop_s:
            if self.loop and self.stop_s > self.start_s:
                target = self.start_s + (target - self.stop_s) % (self.stop_s - self.start_s)
            else:
                target = self.stop_s
                self.playing = False
        self.position_s = target


class JumpSlider(QtWidgets.QSlider):
    """A slider whose track, clicked, jumps there (a page step of a 10 000-step slider moves a
    replay by a few milliseconds: no user means that); dragging goes on from there."""

    def mousePressEvent(self, event) -> None:
        if event.button() == QtCore.Qt.MouseButton.LeftButton:
            option = QtWidgets.QStyleOptionSlider()
            self.initStyleOption(option)
            handle = self.style().subControlRect(
                QtWidgets.QStyle.ComplexControl.CC_Slider,
                option,
                QtWidgets.QStyle.SubControl.SC_SliderHandle,
                self,
            )
            if not handle.contains(event.position().toPoint()):
                span = max(self.width() - handle.width(), 1)
                x = int(event.position().x()) - handle.width() // 2
                self.setValue(
                    QtWidgets.QStyle.sliderValueFromPosition(
                        self.minimum(), self.maximum(), x, span
                    )
                )
        super().mousePressEvent(event)


class TransportBar(QtWidgets.QWidget):
    """The replay controls. Emits ``seek_requested(seconds)`` when the slider is moved."""

    play_toggled = QtCore.Signal()
    step_requested = QtCore.Signal(int)
    seek_requested = QtCore.Signal(float)
    speed_changed = QtCore.Signal(float)
    loop_changed = QtCore.Signal(bool)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("transport")
        layout = QtWidgets.QHBoxLayout(self)
        layout.setContentsMargins(6, 2, 6, 2)
        style = self.style()
        self.back_button = QtWidgets.QToolButton(toolTip="Step back one sample (Left)")
        self.back_button.setIcon(
            style.standardIcon(QtWidgets.QStyle.StandardPixmap.SP_MediaSeekBackward)
        )
        self.play_button = QtWidgets.QToolButton(toolTip="Play / pause (Space)")
        self.play_button.setIcon(style.standardIcon(QtWidgets.QStyle.StandardPixmap.SP_MediaPlay))
        self.forward_button = QtWidgets.QToolButton(toolTip="Step forward one sample (Right)")
        self.forward_button.setIcon(
            style.standardIcon(QtWidgets.QStyle.StandardPixmap.SP_MediaSeekForward)
        )
        self.slider = JumpSlider(QtCore.Qt.Orientation.Horizontal)
        self.slider.setRange(0, SLIDER_STEPS)
        self.slider.setToolTip("Seek: click the track to jump there, or drag")
        self.time_label = QtWidgets.QLabel(
            "0.000 s / 0.000 s",
            toolTip="The cursor's time and the log's end, on the log's own clock (as the plots)",
        )
        self.time_label.setMinimumWidth(150)
        self.speed_box = QtWidgets.QComboBox(toolTip="Playback speed")
        for speed in SPEEDS:
            self.speed_box.addItem(speed_label(speed), speed)
        self.speed_box.setCurrentIndex(SPEEDS.index(1.0))
        self.loop_box = QtWidgets.QCheckBox("Loop")
        for widget in (self.back_button, self.play_button, self.forward_button):
            layout.addWidget(widget)
        layout.addWidget(self.slider, 1)
        layout.addWidget(self.time_label)
        layout.addWidget(QtWidgets.QLabel("Speed"))
        layout.addWidget(self.speed_box)
        layout.addWidget(self.loop_box)

        self.play_button.clicked.connect(self.play_toggled)
        self.back_button.clicked.connect(lambda: self.step_requested.emit(-1))
        self.forward_button.clicked.connect(lambda: self.step_requested.emit(1))
        self.speed_box.currentIndexChanged.connect(
            lambda i: self.speed_changed.emit(float(self.speed_box.itemData(i)))
        )
        self.loop_box.toggled.connect(self.loop_changed)
        self.slider.valueChanged.connect(self._on_slider)
        self._range = (0.0, 1.0)
        self._updating = False

    def set_range(self, start_s: float, stop_s: float) -> None:
        self._range = (start_s, max(stop_s, start_s + 1e-9))

    def set_speed(self, speed: float) -> None:
        speed = min(SPEEDS, key=lambda s: abs(s - speed))
        self.speed_box.setCurrentIndex(SPEEDS.index(speed))

    def show_position(self, time_s: float, playing: bool) -> None:
        start, stop = self._range
        self._updating = True
        try:
            self.slider.setValue(int(round((time_s - start) / (stop - start) * SLIDER_STEPS)))
        finally:
            self._updating = False
        # the log's own clock, as the plots' time axis and the markers read it (one origin)
        self.time_label.setText(f"{time_s:8.3f} s / {stop:.3f} s")
        icon = (
            QtWidgets.QStyle.StandardPixmap.SP_MediaPause
            if playing
            else QtWidgets.QStyle.StandardPixmap.SP_MediaPlay
        )
        self.play_button.setIcon(self.style().standardIcon(icon))

    def _on_slider(self, value: int) -> None:
        if self._updating:
            return
        start, stop = self._range
        self.seek_requested.emit(start + (stop - start) * value / SLIDER_STEPS)
