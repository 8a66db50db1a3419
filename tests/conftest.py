"""Fixtures shared by the whole suite.

- Every test runs with ``IMUSCOPE_CONFIG_DIR`` pointing at its own temporary folder, so no test
  ever reads or writes the real user's settings or profiles.
- A test that leaves a non-daemon thread running fails: threads must end cleanly (stop/close).
- Tests marked ``gui`` (and any using pytest-qt's fixtures) skip with the reason when Qt cannot
  open a window here: no display, PySide6 unable to load its libraries, or Qt's xcb plugin
  missing one (imuscope.app.qt_preflight names it and its package). The run never aborts: when PySide6
  does not even import, pytest-qt is left out and test modules that import Qt skip. We never
  force the offscreen platform: under ``make test`` they render for real on Xvfb's OpenGL.
- GUI tests fail on Qt warnings (``qt_warnings`` fixture), except a short list of harmless
  messages from the X server set-up itself.
"""

from __future__ import annotations

import threading
import time

import pytest

from imuscope.app.qt_preflight import import_problem, window_problem
from tests.support.recordings import simulated_log
from tests.support.data import need

# Messages Qt prints because of the headless X server, not because of our code.
HARMLESS_QT_MESSAGES = (
    "XDG_RUNTIME_DIR",
    "QStandardPaths",
    "propagateSizeHints",
    "This plugin does not support",
    "Could not find the Qt platform plugin",
    "qt.qpa.xcb",
    "qt.glx",
    "libEGL",
    "Failed to create",  # Mesa probing DRI drivers on Xvfb
)


# Asked once, before anything imports Qt: None when the GUI tests can run.
QT_IMPORT_PROBLEM = import_problem()
QT_WINDOW_PROBLEM = QT_IMPORT_PROBLEM or window_problem()
QT_FIXTURES = {"qtbot", "qapp", "qtlog", "qtmodeltester", "qt_warnings", "make_window", "replay"}


def pytest_addoption(parser, pluginmanager):
    # The one hook that sees the plugin manager before pytest-qt's pytest_configure, which
    # imports PySide6 and would end the run in an INTERNALERROR when it cannot.
    if QT_IMPORT_PROBLEM and pluginmanager.has_plugin("pytest-qt"):
        pluginmanager.unregister(name="pytest-qt")


def pytest_configure(config):
    # pyqtgraph caches compiled shader programs per item class, not per OpenGL context; with
    # shared contexts a second window (one test after another) can use them. Must be set before
    # the QApplication exists; importing QtCore needs no display.
    try:
        from PySide6 import QtCore
    except ImportError:
        return
    QtCore.QCoreApplication.setAttribute(QtCore.Qt.ApplicationAttribute.AA_ShareOpenGLContexts)


def pytest_collection_modifyitems(config, items):
    if not QT_WINDOW_PROBLEM:
        return
    skip = pytest.mark.skip(reason="GUI test: " + QT_WINDOW_PROBLEM.removeprefix("imuscope: "))
    for item in items:
        if "gui" in item.keywords or QT_FIXTURES.intersection(getattr(item, "fixturenames", ())):
            item.add_marker(skip)


@pytest.hookimpl(wrapper=True)
def pytest_make_collect_report(collector):
    """A test module that cannot import because Qt does not (its import names PySide6 or
    pyqtgraph) is skipped with the reason, not counted as a collection error."""
    report = yield
    if (
        QT_IMPORT_PROBLEM
        and report.failed
        and isinstance(collector, pytest.Module)
        and any(name in str(report.longrepr) for name in ("PySide6", "pyqtgraph", "shiboken6"))
    ):
        report.outcome = "skipped"
        report.longrepr = (
            str(collector.path),
            0,
            "Skipped: imports Qt: " + QT_IMPORT_PROBLEM.removeprefix("imuscope: "),
        )
    return report


@pytest.fixture(autouse=True)
def config_dir(tmp_path_factory, monkeypatch):
    """A fresh, empty config folder for this test (IMUSCOPE_CONFIG_DIR)."""
    folder = tmp_path_factory.mktemp("imuscope-config")
    monkeypatch.setenv("IMUSCOPE_CONFIG_DIR", str(folder))
    return folder


def _live_non_daemon_threads(before: set[int]) -> list[threading.Thread]:
    return [
        t
        for t in threading.enumerate()
        if t.ident not in before
        and not t.daemon
        and t is not threading.current_thread()
        and t.is_alive()
    ]


@pytest.fixture(autouse=True)
def no_leaked_threads():
    """Fail the test if it leaves a non-daemon thread running (1 s grace to finish)."""
    before = {t.ident for t in threading.enumerate()}
    yield
    deadline = time.monotonic() + 1.0
    leaked = _live_non_daemon_threads(before)
    while leaked and time.monotonic() < deadline:
        time.sleep(0.02)
        leaked = _live_non_daemon_threads(before)
    if leaked:
        names = ", ".join(sorted(t.name for t in leaked))
        for thread in leaked:  # give them a last chance so one leak does not cascade
            thread.join(timeout=2.0)
        pytest.fail(f"test left non-daemon thread(s) running: {names}")


@pytest.fixture
def qt_warnings(qtlog):
    """Use in GUI tests: fails the test if Qt printed a warning (or worse) during it."""
    yield qtlog
    from pytestqt.qt_compat import qt_api

    bad_types = {
        qt_api.QtCore.QtMsgType.QtWarningMsg,
        qt_api.QtCore.QtMsgType.QtCriticalMsg,
        qt_api.QtCore.QtMsgType.QtFatalMsg,
    }
    bad = [
        r.message
        for r in qtlog.records
        if r.type in bad_types and not any(h in r.message for h in HARMLESS_QT_MESSAGES)
    ]
    if bad:
        pytest.fail("Qt warnings during the test:\n  " + "\n  ".join(bad))


@pytest.fixture
def make_window(qtbot, qt_warnings):
    """``make(size=(w, h), **MainWindow kwargs)``: a shown main window whose start-up (device,
    logs) is done; every window is closed after the test (settings saved, threads stopped)."""
    from imuscope.app.gui.main_window import MainWindow
    from imuscope.app.settings import load_settings

    windows = []

    def make(size=(1400, 900), **kwargs):
        window = MainWindow(load_settings(), **kwargs)
        qtbot.addWidget(window)
        if size:
            window.resize(*size)
        window.show()
        qtbot.waitExposed(window)
        windows.append(window)
        # The device and logs open after the first frame (start-up speed).
        qtbot.waitUntil(lambda: window.started_up, timeout=20000)
        return window

    yield make
    for window in windows:
        window.close()  # saves settings, stops the reader thread and every worker


@pytest.fixture
def write_sim_log():
    """``write_sim_log(path, scenario, seconds, seed, **header)``: see :func:`simulated_log`."""
    return simulated_log


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory):
    """A 12 s figure-8 log in CSV v1, written by the project's own log writer."""
    return simulated_log(
        tmp_path_factory.mktemp("logs") / "figure8.csv", "figure8", 12.0, seed=1, serial="SIM-1056"
    )


@pytest.fixture
def replay(make_window, qtbot):
    """``replay(path, **MainWindow kwargs)``: a shown window, no live device, with the log at
    ``path`` loaded and processed."""

    def open_replay(path, **kwargs):
        window = make_window(start_live=False, **kwargs)
        with qtbot.waitSignal(window.replay.log_loaded, timeout=60000):
            window.replay.open_files([path])
        return window

    return open_replay


class CollectingListener:
    """A reader-thread listener that keeps everything it is given (blocks, event kinds, stop)."""

    def __init__(self):
        self.blocks, self.events, self.stopped = [], [], False

    def on_block(self, block):
        self.blocks.append(block)

    def on_event(self, event):
        self.events.append(event.kind)

    def on_stop(self):
        self.stopped = True


@pytest.fixture
def udp_listener():
    """A :class:`tests.support.udp_listener.UdpListener` on a free local port, closed after the test."""
    from tests.support.udp_listener import UdpListener

    listener = UdpListener()
    yield listener
    listener.close()


@pytest.fixture
def collector():
    """A fresh CollectingListener (call the fixture's value again for more)."""
    return CollectingListener


@pytest.fixture(scope="session")
def shared_data():
    """``shared_data(*parts)``: the shared data file (tests/support/data.py), the test skipping
    with where it looked when it is not there."""
    return need
