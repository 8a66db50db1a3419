"""Pieces the three wizards share: the profile to save into, styled labels, the pull timer rate."""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

PULL_INTERVAL_MS = 40  # 25 Hz: new samples are pulled and the view updated at this rate

GOOD = "#2e9d4f"
BAD = "#c0392b"
NEUTRAL = "#7f8c8d"


def device_serial(device, fallback: str = "simulator") -> str:
    info = getattr(device, "info", None)
    serial = getattr(info, "serial", "") if info is not None else ""
    if serial:
        return str(serial)
    kind = getattr(info, "kind", "") if info is not None else ""
    return kind or fallback


def status_label(text: str = "") -> QtWidgets.QLabel:
    label = QtWidgets.QLabel(text)
    label.setWordWrap(True)
    label.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
    return label


def big_label(text: str, larger_pt: int) -> QtWidgets.QLabel:
    """A bold label ``larger_pt`` points above the default size (verdicts, countdowns)."""
    label = QtWidgets.QLabel(text)
    font = label.font()
    font.setPointSize(font.pointSize() + larger_pt)
    font.setBold(True)
    label.setFont(font)
    return label


def set_coloured(label: QtWidgets.QLabel, text: str, good: bool | None) -> None:
    colour = NEUTRAL if good is None else (GOOD if good else BAD)
    label.setText(text)
    label.setStyleSheet(f"color: {colour};")


class WizardBase(QtWidgets.QDialog):
    """A non-modal dialog with a pull timer, a status line and the profile to save into."""

    profile_saved = QtCore.Signal(str)  # the serial whose profile was just written

    def __init__(self, parent, title: str, feed, device=None, serial: str | None = None):
        super().__init__(parent)
        self.setWindowTitle(title)
        self.setAttribute(QtCore.Qt.WidgetAttribute.WA_DeleteOnClose, False)
        self.feed = feed
        self.device = device
        self.serial = serial or device_serial(device)
        self.saved_profile_path = None
        self.timer = QtCore.QTimer(self)
        self.timer.setInterval(PULL_INTERVAL_MS)
        self.timer.timeout.connect(self.tick)

    state = "idle"  # the wizards' own: idle | capturing | done | refused

    def tick(self) -> None:  # overridden
        raise NotImplementedError

    def run_to_end(self, max_pulls: int = 100000) -> None:
        """Drive the capture without the timer (tests, scripts) until it finishes or is refused;
        between pulls it waits for a log's next block, as the timer would."""
        for _ in range(max_pulls):
            if self.state != "capturing":
                return
            self.tick()
            self.feed.wait(PULL_INTERVAL_MS / 1000.0)

    def add_buttons(self, layout, labels_and_slots) -> list:
        """A row of push buttons from (label, slot) pairs; returns the buttons in order."""
        row = QtWidgets.QHBoxLayout()
        buttons = []
        for label, slot in labels_and_slots:
            button = QtWidgets.QPushButton(label)
            button.clicked.connect(slot)
            row.addWidget(button)
            buttons.append(button)
        layout.addLayout(row)
        return buttons

    def add_status_result_and_buttons(self, layout):
        """The status line (``self.status``), a label for the result (returned), and the Start,
        Save to profile (disabled until there is a result) and Close buttons."""
        self.status = status_label("")
        layout.addWidget(self.status)
        result = status_label("")
        layout.addWidget(result)
        self.start_button, self.save_button, self.close_button = self.add_buttons(
            layout, [("Start", self.start), ("Save to profile", self.save), ("Close", self.reject)]
        )
        self.save_button.setEnabled(False)
        return result

    def pull_while_capturing(self, blocks: list, refuse) -> bool:
        """One tick's pull into ``blocks``: False when not capturing (the timer stops) or when
        nothing is collected yet; a log that ends before its first sample is ``refuse``d."""
        if self.state != "capturing":
            self.timer.stop()
            return False
        self.keep_new(blocks, self.feed.pull())
        if not blocks:
            if self.feed.exhausted:
                refuse("the log holds no samples")
            return False
        return True

    def keep_new(self, blocks: list, block):
        """Append the part of ``block`` later than what ``blocks`` holds (a ring hands out overlaps
        when restarted); returns that part, possibly empty."""
        if len(block) and blocks:
            block = block.take(block.time_s > blocks[-1].time_s[-1])
        if len(block):
            blocks.append(block)
        return block

    def load_profile(self):
        from imuscope.core.calibration.profiles import load_profile

        return load_profile(self.serial)

    def save_result(self, setter_name: str) -> bool:
        """Store an accepted ``self.result`` in the profile with ``Profile.<setter_name>``."""
        if self.result is None or not self.result.accepted:
            return False
        profile = self.load_profile()
        getattr(profile, setter_name)(self.result.as_json())
        path = self.save_profile(profile)
        if path is None:
            return False
        set_coloured(self.status, f"Saved to the profile of {self.serial} ({path}).", True)
        return True

    def save_profile(self, profile) -> str | None:
        """Write the profile; None (and the reason in the status line) when it cannot be written."""
        from imuscope.core.calibration.profiles import save_profile

        try:
            self.saved_profile_path = save_profile(profile)
        except OSError as exc:
            set_coloured(
                self.status,
                f"Not saved: cannot write {exc.filename or 'the profile'}: {exc.strerror or exc}.",
                False,
            )
            return None
        self.profile_saved.emit(self.serial)
        return str(self.saved_profile_path)

    def closeEvent(self, event) -> None:
        self.timer.stop()
        self.feed.close()  # a log's playback stops with the wizard
        super().closeEvent(event)

    def done(self, result: int) -> None:
        self.timer.stop()
        self.feed.close()
        super().done(result)
