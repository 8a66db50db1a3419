"""The message strip above the 3D view: hints, warnings and errors that never block the app,
optionally with one button that acts on the message (e.g. "Use foot-mounted ZUPT")."""

from __future__ import annotations

from pyqtgraph.Qt import QtCore, QtWidgets


class Banner(QtWidgets.QFrame):
    """A non-modal message strip above the 3D view (hints and errors; never blocks the app)."""

    STYLES = {
        "info": "background:#24405e; color:#e8eef5;",
        "error": "background:#6b2424; color:#fbeaea;",
        "warning": "background:#5e4a1f; color:#fbf3e0;",
    }

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("banner")
        layout = QtWidgets.QHBoxLayout(self)
        layout.setContentsMargins(10, 6, 6, 6)
        self.label = QtWidgets.QLabel()
        self.label.setWordWrap(True)
        self.label.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        close = QtWidgets.QToolButton(text="✕", toolTip="Dismiss")
        close.setAutoRaise(True)
        close.clicked.connect(self.hide)
        self.action_button = QtWidgets.QPushButton()
        self.action_button.clicked.connect(self._run_action)
        self.action_button.hide()
        self._action = None
        layout.addWidget(self.label, 1)
        layout.addWidget(self.action_button)
        layout.addWidget(close)
        self.kind = ""
        self.topic = ""
        self.hide()

    def show_message(self, text: str, kind: str = "info", action=None, topic: str = "") -> None:
        """Show ``text``; ``action=(label, callback)`` adds a button that runs it and hides the
        banner; ``topic`` names the message so that its sender can take it back (:meth:`retract`)."""
        self.kind = kind
        self.topic = topic
        self.label.setText(text)
        self._action = action
        self.action_button.setVisible(action is not None)
        if action is not None:
            self.action_button.setText(action[0])
        self.setStyleSheet(
            f"QFrame#banner {{{self.STYLES.get(kind, '')}}} QLabel {{{self.STYLES.get(kind, '')}}}"
        )
        self.show()

    def text(self) -> str:
        return self.label.text() if self.isVisible() else ""

    def retract(self, topic: str) -> None:
        """Hide the banner if it is showing the message about ``topic``."""
        if self.isVisible() and self.topic == topic:
            self.hide()

    def _run_action(self) -> None:
        action, self._action = self._action, None
        self.hide()
        if action is not None:
            action[1]()
