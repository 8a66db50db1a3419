"""Device → Stream over UDP: what the window shows goes out as JSON, one datagram per sample.

A part of the window (``imuscope.app.gui.session``): it owns the toggle, the status-bar count and the
streamer. The messages are ``imuscope.core.udp.stream``'s, as ``imuscope stream`` sends them. Live, every
sample the live pipeline releases goes out with its result, sent by the live session's worker
thread (``imuscope.core.session.live_session``: this part hands it the streamer). On a
replay, the samples the cursor passes while it plays go out, with the log's own times (a paused
cursor sends nothing, a seek while playing only the sample it lands on: ``Session.replay_moved``).
Positions are the ones on screen, so Reset position resets them for the listener too.
"""

from __future__ import annotations

from dataclasses import replace

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.actions import make_action
from imuscope.core.udp.stream import UdpStreamer


class UdpOutputPart(QtCore.QObject):
    """The Stream over UDP toggle (``action``), its address and the status-bar count (``label``)."""

    def __init__(self, session, parent_widget):
        super().__init__(parent_widget)
        self.session = session
        self.streamer: UdpStreamer | None = None
        self._replay_index: int | None = None  # the last replay row sent
        self.action = make_action(
            parent_widget,
            "Stream over UDP…",
            self._on_toggled,
            checkable=True,
            tip="Send every sample, with its attitude, velocity and position, as JSON datagrams to HOST:PORT "
            "(e.g. PlotJuggler's UDP server); live, and a replay as it plays",
        )
        self.label = QtWidgets.QLabel("")
        self.label.hide()
        session.replay_moved.connect(self.send_replay)
        session.mode_changed.connect(lambda mode: self._hand_over())

    def _on_toggled(self, checked: bool) -> None:
        if not checked:
            self.stop()
            return
        text, accepted = QtWidgets.QInputDialog.getText(
            self.session.dialog_parent,
            "Stream over UDP",
            "Send each sample as JSON to HOST:PORT\n"
            '(PlotJuggler: UDP server, JSON, timestamp field "timestamp"):',
            text=self.session.settings.udp_target,
        )
        if not accepted or not self.stream_to(text):
            self.action.setChecked(False)

    def stream_to(self, text: str) -> bool:
        """Start sending to ``text`` (HOST:PORT, or HOST:PORT?key_file=KEY to sign each datagram);
        False, with the reason in the banner, when it is not an address or the key cannot be used."""
        self.stop()
        try:
            self.streamer = UdpStreamer.for_target(text)
        except (ValueError, OSError) as exc:
            self.session.banner.show_message(f"Cannot stream over UDP: {exc}", "error")
            return False
        for warning in self.streamer.key_warnings:
            self.session.banner.show_message(f"Streaming over UDP, but {warning}", "warning")
        self.session.settings.udp_target = (
            text.strip() if self.streamer.key is not None else self.streamer.target
        )
        self._replay_index = None
        self._hand_over()
        self.action.setChecked(True)
        self.update_label()
        return True

    def _hand_over(self) -> None:
        """The live session sends with ``streamer`` (or stops sending) from its next step."""
        self.session.udp_streamer = self.streamer
        if self.session.live_session is not None:
            self.session.live_session.set_streamer(self.streamer)

    def stop(self) -> None:
        streamer, self.streamer = self.streamer, None
        self._hand_over()  # returns once the worker is done with it
        if streamer is not None:
            streamer.close()
        self.action.setChecked(False)
        self.update_label()

    def send_replay(self, index: int, jumped: bool = False) -> None:
        """The rows the playing cursor passed since the last frame, up to ``index``; after a
        jump (a seek, a reprocessed log) only the row it landed on."""
        if self.streamer is None:
            return
        last, self._replay_index = self._replay_index, index
        session = self.session
        if not session.clock.playing or session.loaded is None:
            return
        if jumped or last is None or index < last:  # a seek, the first frame, a loop back
            start = index
        elif index == last:  # a frame too short to reach the next sample
            return
        else:
            start = last + 1
        rows = slice(start, index + 1)
        results = session.loaded.results.take(rows)
        self.streamer.send(
            session.loaded.block.take(rows), replace(results, pos_m=session.replay_pos[rows])
        )

    def update_label(self) -> None:
        streamer = self.streamer
        if streamer is None:
            self.label.setText("")
            self.label.hide()
            return
        dropped = (
            f" · {streamer.dropped:,} not sent ({streamer.last_error})" if streamer.dropped else ""
        )
        self.label.setText(f"UDP → {streamer.target} · {streamer.sent:,} sent{dropped}")
        self.label.show()
