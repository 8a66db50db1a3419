"""What the host applies to the 1056's readings after decoding: gyro offsets/zeroing, compass correction.

The 1056 stores neither (spec §3.3, §3.4), so these live on the host, survive a replug in the
driver, and are re-applied to the new connection. The same object replays a raw capture, so the
capture's settings records reproduce the live output exactly.
"""

from __future__ import annotations

from core.devices.usb.compass_correction import CompassCorrection
from core.devices.usb.zero_gyro import GyroZeroer
from core.samples import SampleBlock


class HostCorrections:
    """gyro − offsets (zero while zeroing), then the compass correction on valid compass samples."""

    def __init__(self, on_zero_finished=None):
        self.zeroer = GyroZeroer(on_finished=on_zero_finished)
        self.compass = CompassCorrection.identity()

    def apply(self, block: SampleBlock | None) -> SampleBlock | None:
        if block is None or not len(block):
            return block
        block = self.zeroer.process(block)
        if not self.compass.is_identity:
            block.mag_gauss = self.compass.apply(block.mag_gauss, block.mag_valid)
        return block

    def as_dict(self) -> dict:
        """The host-side corrections in force, JSON-able (for log headers)."""
        return {"gyro_offsets_dps": [float(v) for v in self.zeroer.offsets_dps],
                "compass_correction_phidget13": self.compass.as_phidget13()}
