"""Devices: one interface, backends chosen by URL (``sim://``, ``replay://``, ``usb://``)."""

from imuscope.core.devices.base import Device, DeviceCounters, DeviceEvent, DeviceInfo
from imuscope.core.devices.registry import available_devices, open_device, register_scheme

__all__ = [
    "Device",
    "DeviceCounters",
    "DeviceEvent",
    "DeviceInfo",
    "available_devices",
    "open_device",
    "register_scheme",
]
