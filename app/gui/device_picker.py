"""The device picker: attached 1056s, the simulator's scenarios, a UDP stream, recent logs, and
Connect / Disconnect (an action, not a toggle: it names what it does next).

A part of the window (``imuscope.app.gui.session``). Choosing a device asks for it (``device_wanted``),
choosing a log asks for its replay (``Session.open_requested``); the picker shows what is on
screen (:meth:`show_device`, :meth:`show_log`).
"""

from __future__ import annotations

from pathlib import Path

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.gui.actions import make_action
from imuscope.core.devices.usb.choice import is_1056_url
from imuscope.core.udp.stream import DEFAULT_PORT as UDP_PORT

DEFAULT_SIM_URL = "sim://?scenario=mixed&realtime=1"


def default_device_url() -> tuple[str, bool]:
    """(url, is_simulator_fallback): the first attached 1056, else the real-time simulator."""
    try:
        from imuscope.core.devices import available_devices

        for url, _description in available_devices():
            if is_1056_url(url):
                return url, False
    except Exception:  # a broken USB stack must not stop the app from starting on the simulator
        pass
    return DEFAULT_SIM_URL, True


def device_label(url: str) -> str:
    """A short name for the device picker: "Simulator: walk (seed=2)" for a sim:// URL."""
    if not url.startswith("sim://"):
        return url
    query = dict(part.split("=", 1) for part in url.split("?", 1)[-1].split("&") if "=" in part)
    scenario = query.pop("scenario", "mixed")
    query.pop("realtime", None)
    extra = ", ".join(f"{key}={value}" for key, value in query.items())
    return f"Simulator: {scenario}" + (f" ({extra})" if extra else "")


class DevicePickerPart(QtCore.QObject):
    """The picker (``device_box``) and ``connect_action`` ("Connect" / "Disconnect")."""

    device_wanted = QtCore.Signal(str)  # connect this URL
    disconnect_wanted = QtCore.Signal()

    def __init__(self, session, parent_widget):
        super().__init__(parent_widget)
        self.session = session
        self.device_box = QtWidgets.QComboBox(
            toolTip="Device: attached 1056s, the simulator, recent logs"
        )
        self.device_box.setMinimumWidth(230)
        self.device_box.activated.connect(
            self._on_device_chosen
        )  # filled once the window has started
        self.connect_action = make_action(
            parent_widget,
            "Connect",
            self._on_connect_triggered,
            tip="Connect to / disconnect from the chosen device",
        )
        session.mode_changed.connect(self._on_mode)
        session.recent_files_changed.connect(self.fill)

    def _on_mode(self, mode: str) -> None:
        self.connect_action.setText("Disconnect" if mode == "live" else "Connect")

    def fill(self) -> None:
        box = self.device_box
        shown = box.currentData()
        box.clear()
        try:
            from imuscope.core.devices import available_devices

            devices = available_devices()
        except Exception:
            devices = []
        for url, description in devices:
            if is_1056_url(url):
                box.addItem(f"1056 {url.split('://', 1)[1]} — {description}", ("device", url))
        try:
            from imuscope.core.simulator import SCENARIOS

            scenarios = list(SCENARIOS)
        except ImportError:
            scenarios = ["mixed"]
        for name in scenarios:
            box.addItem(f"Simulator: {name}", ("device", f"sim://?scenario={name}&realtime=1"))
        # what another machine's imuscope stream sends (imuscope.core.devices.udp): the loopback unless
        # the network is chosen
        box.addItem(
            f"UDP stream from this machine (port {UDP_PORT})", ("device", f"udp://:{UDP_PORT}")
        )
        box.addItem(
            f"UDP stream from the network (0.0.0.0:{UDP_PORT})",
            ("device", f"udp://0.0.0.0:{UDP_PORT}"),
        )
        for path in self.session.settings.recent_files:
            box.addItem(f"Log: {Path(path).name}", ("log", path))
        # keep showing what is on screen (a device given by URL is listed again)
        if shown is not None and shown[0] == "device":
            self.show_device(shown[1])
        elif shown is not None and self._index(shown) >= 0:
            box.setCurrentIndex(self._index(shown))

    def _index(self, data) -> int:
        """Row of the picker holding ``data`` (("device", url) or ("log", path)), −1 if none."""
        for index in range(self.device_box.count()):
            if tuple(self.device_box.itemData(index) or ()) == tuple(data):
                return index
        return -1

    def show_device(self, url: str) -> None:
        index = self._index(("device", url))
        if index >= 0:
            self.device_box.setCurrentIndex(index)
            return
        self.device_box.insertItem(
            0, device_label(url), ("device", url)
        )  # a URL given on the command line
        self.device_box.setCurrentIndex(0)

    def show_log(self, path) -> None:
        index = self._index(("log", str(Path(path).resolve())))
        if index >= 0:  # the picker shows what is on screen
            self.device_box.setCurrentIndex(index)

    def _on_device_chosen(self, index: int) -> None:
        kind, value = self.device_box.itemData(index)
        if kind == "log":
            self.session.open_requested.emit([value])
        else:
            self.device_wanted.emit(value)

    def _on_connect_triggered(self) -> None:
        if self.session.mode == "live":
            self.disconnect_wanted.emit()
            return
        data = self.device_box.currentData()
        if data and data[0] == "device":
            self.device_wanted.emit(data[1])
        elif data:
            self.session.open_requested.emit([data[1]])
