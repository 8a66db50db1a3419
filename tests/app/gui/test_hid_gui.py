"""The window on a 1056 that only hidapi sees: the device picker offers it and the window starts on it."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.gui

pytest.importorskip("pyqtgraph.opengl")


def test_the_window_starts_on_a_1056_seen_only_through_hidapi(make_window, qtbot, monkeypatch):
    monkeypatch.setenv(
        "IMUSCOPE_USB_BACKEND", "imuscope.core.devices.usb.fake_backend:Fake1056Backend"
    )  # pyusb: nothing
    monkeypatch.setenv(
        "IMUSCOPE_HID_MODULE", "imuscope.core.devices.usb.fake_hid:realtime_fake_hid"
    )
    window = make_window()
    assert window.live is not None and window.live.url == "hid://301234"
    entries = [
        (window.device_box.itemText(i), window.device_box.itemData(i))
        for i in range(window.device_box.count())
    ]
    offered = [(text, data) for text, data in entries if data == ("device", "hid://301234")]
    assert len(offered) == 1 and offered[0][0].startswith("1056 301234 — PhidgetSpatial 3/3/3 1056")
    assert not any(
        str(data[1]).startswith("usb://") for _, data in entries
    )  # one entry for the one device
    qtbot.waitUntil(lambda: window.live.device.counters.samples > 100, timeout=10000)
    assert (
        window.live.device.transport.name == "hidapi" and window.live.device.info.serial == "301234"
    )
