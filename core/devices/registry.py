"""Opening devices by URL: ``sim://?scenario=walk&seed=1``, ``replay://path.csv?speed=2``,
``usb://`` or ``usb://301234`` (serial; the 1056 through pyusb), ``hid://`` or ``hid://301234``
(the 1056 through hidapi), ``udp://:9870`` (a stream from ``imuscope stream`` on this machine;
``udp://0.0.0.0:9870`` from the network). A bare ``usb`` means pyusb or hidapi by platform
(:mod:`imuscope.core.devices.usb.choice`).

Backends register a factory for their scheme; modules are imported lazily so that, for example,
the CLI's ``--help`` never loads pyusb.
"""

from __future__ import annotations

import importlib
from urllib.parse import parse_qs

from imuscope.core.errors import DeviceNotFound

# scheme → "module:factory"; factory(url, query: dict[str, str], target: str) -> Device
_SCHEMES: dict[str, str] = {
    "sim": "imuscope.core.devices.sim:open_sim_url",
    "replay": "imuscope.core.devices.replay:open_replay_url",
    "usb": "imuscope.core.devices.usb:open_usb_url",
    "hid": "imuscope.core.devices.usb:open_hid_url",
    "usbcapture": "imuscope.core.devices.usb.raw_capture:open_capture_url",
    "udp": "imuscope.core.devices.udp:open_udp_url",
}

# scheme → "module:function" returning a list of (url, description) of attached devices
_LISTERS: dict[str, str] = {
    "usb": "imuscope.core.devices.usb:list_usb_devices",
    "hid": "imuscope.core.devices.usb:list_hid_devices",
    # the 1056s through the transport a bare "usb" uses: what the device picker offers
    "1056": "imuscope.core.devices.usb.choice:chosen_devices",
    "sim": "imuscope.core.devices.sim:list_sim_devices",
}


def register_scheme(scheme: str, factory: str, lister: str | None = None) -> None:
    _SCHEMES[scheme] = factory
    if lister:
        _LISTERS[scheme] = lister


def _resolve(spec: str):
    module_name, _, attribute = spec.partition(":")
    return getattr(importlib.import_module(module_name), attribute)


def parse_device_url(url: str) -> tuple[str, str, dict[str, str]]:
    """Split a device URL into (scheme, target, query) with single-valued query parameters."""
    if "://" not in url:
        raise DeviceNotFound(
            f"{url!r} is not a device URL (expected sim://, replay://FILE, usb:// or hid://)"
        )
    scheme, rest = url.split("://", 1)
    target, _, query_text = rest.partition("?")
    query = {
        key: values[-1] for key, values in parse_qs(query_text, keep_blank_values=True).items()
    }
    return scheme, target, query


def open_device(url: str):
    """Create (not yet open) the device for ``url``; use it as a context manager."""
    scheme, target, query = parse_device_url(url)
    if scheme not in _SCHEMES:
        raise DeviceNotFound(
            f"unknown device scheme {scheme!r} in {url!r}; known: {', '.join(sorted(_SCHEMES))}"
        )
    return _resolve(_SCHEMES[scheme])(url, query, target)


def available_devices() -> list[tuple[str, str]]:
    """(url, description) of every device that can be opened now: the attached 1056s (through the
    transport a bare ``usb`` uses: one entry per device), simulators."""
    found = []
    for scheme in ("1056", "sim"):
        try:
            found.extend(_resolve(_LISTERS[scheme])())
        except (ImportError, AttributeError):
            continue
    return found


def query_flag(query: dict[str, str], key: str, default: bool = False) -> bool:
    value = query.get(key)
    if value is None:
        return default
    return value.strip().lower() in ("1", "true", "yes", "on", "")
