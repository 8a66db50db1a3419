"""While a window is open, cyclic garbage is collected in the GUI thread only: a cycle holding a
Qt object freed by the reader thread's collection once deadlocked the window (see
app/gui/gui_thread_gc.py)."""

from __future__ import annotations

import gc
import threading

import pytest

from imuscope.app.gui import gui_thread_gc

pytestmark = pytest.mark.gui


class Cycle:
    """A reference cycle that notes the thread it is freed in."""

    freed_in: list = []

    def __init__(self):
        self.me = self

    def __del__(self):
        Cycle.freed_in.append(threading.current_thread().name)


def test_garbage_made_while_a_window_is_open_is_freed_in_the_gui_thread(make_window, qtbot):
    window = make_window()
    assert gui_thread_gc.collecting_in_gui_thread()
    Cycle.freed_in.clear()
    for _ in range(50):
        Cycle()

    def allocate():  # enough to pass the collector's thresholds many times over
        junk = [[object()] for _ in range(200_000)]
        del junk

    worker = threading.Thread(target=allocate, name="a worker")
    worker.start()
    worker.join()
    qtbot.waitUntil(lambda: len(Cycle.freed_in) == 50, timeout=5000)
    assert set(Cycle.freed_in) == {threading.main_thread().name}
    window.close()
    assert gc.isenabled() and not gui_thread_gc.collecting_in_gui_thread()  # as before the window
