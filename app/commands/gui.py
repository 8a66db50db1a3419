"""``imuscope`` / ``imuscope FILE...`` / ``imuscope gui [--device URL]``: open the desktop app.

With FILEs the window replays them; with ``--device`` it starts on that device URL; otherwise on
the first attached 1056, else on the real-time simulator (and says so).
"""

from __future__ import annotations

import sys


def run(args) -> int:
    # Imported here so the rest of the command line never loads Qt.
    from pyqtgraph.Qt import QtCore, QtWidgets

    from app.gui.main_window import MainWindow, app_icon

    # pyqtgraph caches shader programs per class: every GL widget must share one context group.
    QtCore.QCoreApplication.setAttribute(QtCore.Qt.ApplicationAttribute.AA_ShareOpenGLContexts)
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv[:1])
    app.setApplicationName("imuscope")
    app.setOrganizationName("imuscope")
    app.setDesktopFileName("imuscope")
    app.setWindowIcon(app_icon())
    window = MainWindow(device_url=getattr(args, "device", None), files=getattr(args, "files", []) or [])
    window.show()
    return int(app.exec())
