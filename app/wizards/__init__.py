"""Calibration wizards (Qt): compass, gyro offsets, accelerometer offsets and gains, compass latency.

Each opener shows a non-modal dialog and returns it:

    open_compass_wizard(parent, source, device=None, serial=None, expected_field_gauss=None, header=None)
    open_gyro_wizard(parent, source, device=None, serial=None, duration_s=10.0, header=None)
    open_accelerometer_wizard(parent, source, device=None, serial=None, header=None)
    open_latency_wizard(parent, source, device=None, serial=None, duration_s=20.0, header=None)

``source``: a :class:`imuscope.core.session.ringbuffer.SampleRing` (live device or simulator; anything with
``read_new(cursor)`` or ``latest(seconds)``), or a log: its path (played through ``replay://``
into a ring of its own, as a device would fill one; ``imuscope.core.session.log_playback``) or a
:class:`~imuscope.core.session.log_playback.LogPlayback`. ``device``: the open device the samples come from (its host-side corrections in force are
undone before measuring; a compass correction can be applied to it); ``header``: a loaded log's
header (its recorded ``calibration.host`` is undone the same way). Results are saved into the
profile of ``serial`` (default: the device's serial, else "simulator"); each wizard's
``profile_saved`` signal says when.
"""

from __future__ import annotations


def _feed(source, device=None, header=None):
    import os

    from imuscope.app.wizards.feed import WizardFeed
    from imuscope.core.calibration.raw_readings import host_corrections, undo_host_corrections
    from imuscope.core.samples import SampleBlock
    from imuscope.core.session.log_playback import LogPlayback

    if isinstance(source, SampleBlock):
        raise TypeError(
            "a wizard plays a log from its file (its path), through replay:// as a device, "
            "not from samples in memory"
        )
    if isinstance(source, (str, os.PathLike)):
        source = LogPlayback(source)
    if isinstance(source, LogPlayback) and header is None:
        header = source.header  # what the log says was applied on the host
    if device is not None:  # what is in force now (a wizard may change it while capturing)

        def raw_of(block):
            return undo_host_corrections(
                block, host_corrections(getattr(device.info, "calibration", None))
            )
    else:
        host = host_corrections((header or {}).get("calibration"))

        def raw_of(block):
            return undo_host_corrections(block, host)

    return WizardFeed(source, raw_of=raw_of)


def open_compass_wizard(
    parent, source, device=None, serial=None, expected_field_gauss=None, header=None
):
    from imuscope.app.wizards.compass_wizard import CompassWizard

    wizard = CompassWizard(
        parent,
        _feed(source, device, header),
        device=device,
        serial=serial,
        expected_field_gauss=expected_field_gauss,
    )
    wizard.show()
    return wizard


def open_gyro_wizard(
    parent, source, device=None, serial=None, duration_s: float = 10.0, header=None
):
    from imuscope.app.wizards.gyro_wizard import GyroWizard

    wizard = GyroWizard(
        parent, _feed(source, device, header), device=device, serial=serial, duration_s=duration_s
    )
    wizard.show()
    return wizard


def open_accelerometer_wizard(parent, source, device=None, serial=None, header=None):
    from imuscope.app.wizards.accelerometer_wizard import AccelerometerWizard

    wizard = AccelerometerWizard(
        parent, _feed(source, device, header), device=device, serial=serial
    )
    wizard.show()
    return wizard


def open_latency_wizard(
    parent, source, device=None, serial=None, duration_s: float = 20.0, header=None
):
    from imuscope.app.wizards.latency_wizard import LatencyWizard

    wizard = LatencyWizard(
        parent, _feed(source, device, header), device=device, serial=serial, duration_s=duration_s
    )
    wizard.show()
    return wizard


__all__ = [
    "open_compass_wizard",
    "open_gyro_wizard",
    "open_accelerometer_wizard",
    "open_latency_wizard",
]
