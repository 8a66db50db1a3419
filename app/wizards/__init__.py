"""Calibration wizards (Qt): compass, gyro offsets, compass latency.

Each opener shows a non-modal dialog and returns it:

    open_compass_wizard(parent, source, device=None, serial=None, expected_field_gauss=None)
    open_gyro_wizard(parent, source, device=None, serial=None, duration_s=10.0)
    open_latency_wizard(parent, source, device=None, serial=None, duration_s=20.0)

``source``: a :class:`core.ringbuffer.SampleRing` (live device or simulator; anything with
``read_new(cursor)`` or ``latest(seconds)``) or a :class:`core.samples.SampleBlock` (a loaded
log). ``device``: the open device to apply a compass correction to (optional). Results are saved
into the profile of ``serial`` (default: the device's serial, else "simulator").
"""

from __future__ import annotations


def _feed(source):
    from app.wizards.feed import WizardFeed

    return WizardFeed(source)


def open_compass_wizard(parent, source, device=None, serial=None, expected_field_gauss=None):
    from app.wizards.compass_wizard import CompassWizard

    wizard = CompassWizard(parent, _feed(source), device=device, serial=serial,
                           expected_field_gauss=expected_field_gauss)
    wizard.show()
    return wizard


def open_gyro_wizard(parent, source, device=None, serial=None, duration_s: float = 10.0):
    from app.wizards.gyro_wizard import GyroWizard

    wizard = GyroWizard(parent, _feed(source), device=device, serial=serial, duration_s=duration_s)
    wizard.show()
    return wizard


def open_latency_wizard(parent, source, device=None, serial=None, duration_s: float = 20.0):
    from app.wizards.latency_wizard import LatencyWizard

    wizard = LatencyWizard(parent, _feed(source), device=device, serial=serial, duration_s=duration_s)
    wizard.show()
    return wizard


__all__ = ["open_compass_wizard", "open_gyro_wizard", "open_latency_wizard"]
