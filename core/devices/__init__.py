"""Devices: one interface, backends chosen by URL (``sim://``, ``replay://``, ``usb://``)."""

from core.devices.base import Device, DeviceCounters, DeviceEvent, DeviceInfo
from core.devices.registry import available_devices, open_device, register_scheme

__all__ = [
    "Device",
    "DeviceCounters",
    "DeviceEvent",
    "DeviceInfo",
    "available_devices",
    "open_device",
    "register_scheme",
]
