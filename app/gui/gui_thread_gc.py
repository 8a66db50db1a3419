"""Python's cyclic garbage collector runs only in the GUI thread while a window is open.

Left to itself, the collector runs in whichever thread happens to allocate, the device's reader
thread included. When a cycle it frees holds a Qt object (a plot item, a dialog), that object is
destroyed in the reader thread: Qt takes its connection lock, then waits for the GIL that the GUI
thread holds while it waits for that same lock — a deadlock, seen once in the test suite
(a reader thread in ``gc_collect_main`` → ``QObject::disconnect``, the GUI thread in
``QObject::connectImpl``). pyqtgraph's ``GarbageCollector`` turns automatic collection off and
collects on a timer in the GUI thread instead; ``hold``/``release`` bracket the windows, so that
automatic collection comes back once the last one is gone (a test run goes on without windows).
"""

from __future__ import annotations

import gc

INTERVAL_S = 0.25

_holders: set[int] = set()
_collector = None


def hold(window) -> None:
    """From now on, and until :func:`release` of the last holder, collect in the GUI thread only.
    Call it in the GUI thread."""
    global _collector
    if _collector is None:
        from pyqtgraph.util.garbage_collector import GarbageCollector

        _collector = GarbageCollector(interval=INTERVAL_S)  # gc.disable(), and a timer here
    _holders.add(id(window))


def release(window) -> None:
    """``window`` no longer needs it; the last one gives automatic collection back."""
    global _collector
    _holders.discard(id(window))
    if not _holders and _collector is not None:
        _collector.timer.stop()
        _collector = None
        gc.enable()
        gc.collect()  # what built up since the last tick, collected here, in the GUI thread


def collecting_in_gui_thread() -> bool:
    return _collector is not None and not gc.isenabled()
