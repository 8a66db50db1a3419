"""QAction construction shared by the window and its parts (one place for text, shortcut, tip)."""

from __future__ import annotations

from pyqtgraph.Qt import QtGui


def make_action(
    owner, text: str, slot=None, shortcut=None, checkable=False, tip=None, icon=None
) -> QtGui.QAction:
    """An action of the widget ``owner`` (its shortcut works wherever the window has focus)."""
    action = QtGui.QAction(text, owner)
    if icon is not None:
        action.setIcon(owner.style().standardIcon(icon))
    if shortcut:
        action.setShortcut(QtGui.QKeySequence(shortcut))
    action.setCheckable(checkable)
    if tip:
        action.setToolTip(tip)
        action.setStatusTip(tip)
    if slot is not None:
        action.triggered.connect(slot)
    owner.addAction(action)
    return action
