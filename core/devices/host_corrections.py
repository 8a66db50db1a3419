"""What the host applies to the 1056's readings after decoding: gyro offsets/zeroing, compass correction.

The 1056 stores neither (spec §3.3, §3.4), so these live on the host, survive a replug in the
driver, and are re-applied to the new connection. The same object replays a raw capture, so the
capture's settings records reproduce the live output exactly.
"""

from __future__ import annotations

import threading
from collections import deque

import numpy as np

from imuscope.core.calibration.phidget13 import Phidget13Correction
from imuscope.core.devices.usb.zero_gyro import GyroZeroer
from imuscope.core.samples import SampleBlock


class HostCorrections:
    """gyro − offsets (zero while zeroing), then the compass correction on valid compass samples.

    Settings are *requested* from any thread (the GUI) and take effect at the start of the next
    read on the device's own thread (:meth:`apply_pending`), so a raw capture records them in the
    same place in the stream. ``on_setting(kind, value)`` is told of each one as it takes effect.
    """

    def __init__(self, on_zero_finished=None, on_setting=None):
        self.zeroer = GyroZeroer(on_finished=on_zero_finished)
        self.compass = Phidget13Correction.identity()
        self.on_setting = on_setting
        self._pending: deque = deque()
        self._lock = threading.Lock()
        self._settled = threading.Condition(self._lock)

    # --- requests (any thread) ------------------------------------------------------------
    def request_zero_gyro(self) -> None:
        """Start host-side zeroing with the next read: 2 s of rate become the offsets."""
        self._request("zero_gyro", None)

    def request_gyro_offsets(self, offsets_dps) -> None:
        """Replace the gyro offsets (°/s, 3; subtracted from the readings), e.g. from a profile."""
        self._request(
            "gyro_offsets", [float(v) for v in np.asarray(offsets_dps, dtype=float).reshape(3)]
        )

    def request_compass_correction(self, params) -> None:
        """The 13 Phidget numbers (dict or sequence, or a Phidget13Correction), None to reset.

        Validated now (CalibrationError with the reason), applied from the next read on.
        """
        if params is None:
            correction = Phidget13Correction.identity()
        elif isinstance(params, Phidget13Correction):
            params.validate()
            correction = params
        else:
            correction = Phidget13Correction.from_phidget13(params)
        self._request("compass_correction", correction)

    def zero_status(self) -> tuple[str, str]:
        """('idle' | 'zeroing' | 'done' | 'refused', reason); 'zeroing' from the moment zeroing is
        requested, so a caller polling for the outcome never reads the previous attempt's."""
        with self._lock:
            if any(kind == "zero_gyro" for kind, _ in self._pending):
                return "zeroing", ""
        return self.zeroer.status, self.zeroer.reason

    def wait_settled(self, timeout_s: float) -> bool:
        """Wait until every requested setting has taken effect (True), or ``timeout_s`` passed.

        From then on every block delivered carries them: they are applied at the start of a read,
        and the reader hands a block on before it reads the next. So a recording started after
        this describes its first sample's corrections in its header.
        """
        with self._settled:
            return self._settled.wait_for(lambda: not self._pending, timeout=timeout_s)

    def _request(self, kind: str, value) -> None:
        with self._lock:
            self._pending.append((kind, value))

    # --- the device's thread --------------------------------------------------------------
    def apply_pending(self) -> None:
        """Make the requested settings take effect, oldest first. They stay listed as pending
        until they have (device info included), so :meth:`wait_settled` never returns early."""
        with self._lock:
            pending = list(self._pending)
        for kind, value in pending:
            if kind == "zero_gyro":
                started = self.zeroer.start()
            elif kind == "gyro_offsets":
                self.zeroer.set_offsets(value)
                started = True
            else:
                self.compass = value
                started = True
            if started and self.on_setting is not None:
                self.on_setting(kind, value)
        with self._settled:
            for _ in pending:
                self._pending.popleft()
            if not self._pending:
                self._settled.notify_all()

    def apply(self, block: SampleBlock | None) -> SampleBlock | None:
        if block is None or not len(block):
            return block
        block = self.zeroer.process(block)
        if not self.compass.is_identity:
            block.mag_gauss = self.compass.apply(block.mag_gauss, block.mag_valid)
        return block

    def as_dict(self) -> dict:
        """The host-side corrections in force, JSON-able (for log headers)."""
        return {
            "gyro_offsets_dps": [float(v) for v in self.zeroer.offsets_dps],
            "compass_correction_phidget13": self.compass.as_phidget13(),
        }
