"""``imuscope`` / ``imuscope FILE...`` / ``imuscope gui [--device URL]``: open the desktop app.

With FILEs the window replays them; with ``--device`` it starts on that device URL; otherwise on
the first attached 1056, else on the real-time simulator (and says so).
"""

from __future__ import annotations

import sys


def run(args) -> int:
    # Before anything loads Qt: a missing library gets one line and exit 2, never Qt's abort.
    from imuscope.app.qt_preflight import refuse_if_window_cannot_start

    if status := refuse_if_window_cannot_start():
        return status
    # Imported here so the rest of the command line never loads Qt.
    from pyqtgraph.Qt import QtCore, QtWidgets

    from imuscope.app.gui.main_window import MainWindow, app_icon

    # pyqtgraph caches shader programs per class: every GL widget must share one context group.
    QtCore.QCoreApplication.setAttribute(QtCore.Qt.ApplicationAttribute.AA_ShareOpenGLContexts)
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv[:1])
    app.setApplicationName("imuscope")
    app.setOrganizationName("imuscope")
    app.setDesktopFileName("imuscope")
    app.setWindowIcon(app_icon())
    device = getattr(args, "device", None)
    if device in ("usb", "hid"):  # a bare word, as for record: pyusb or hidapi by platform
        from imuscope.core.devices.usb.choice import bare_usb_url

        device = bare_usb_url() if device == "usb" else "hid://"
    if getattr(args, "key_file", None):
        from imuscope.app.commands.record import with_key_file
        from imuscope.core.errors import DeviceError

        try:
            device = with_key_file(device or "", args.key_file)
        except DeviceError as exc:
            print(f"imuscope gui: {exc}", file=sys.stderr)
            return 2
    window = MainWindow(device_url=device, files=getattr(args, "files", []) or [])
    sys.excepthook = error_banner_hook(window)
    window.show()
    return int(app.exec())


def error_banner_hook(window, previous=None):
    """An excepthook for the app: a bug in an event handler is printed as usual and also shown in
    the window's banner, so the user learns something failed (Qt only prints it)."""
    previous = previous or sys.__excepthook__

    def hook(kind, value, traceback):
        previous(kind, value, traceback)
        if issubclass(kind, KeyboardInterrupt):
            return
        try:
            window.banner.show_message(
                f"Unexpected error: {kind.__name__}: {value} (details on the terminal; "
                "please report it)",
                "error",
            )
        except RuntimeError:  # the window is already gone
            pass

    return hook
