"""Which transport a bare ``usb`` (``--device usb``, the app's device picker) means.

hidapi (``hid://``) first on Windows and macOS, where the system's HID driver owns the 1056;
pyusb (``usb://``) first on Linux, where the udev rule opens it to libusb. When the first sees
no 1056 (nor a 1042/1044 to refuse by name), the other is used if it sees one.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from urllib.parse import urlencode

TRANSPORT_NAMES = {"usb": "pyusb", "hid": "hidapi"}


def preferred_schemes(platform: str | None = None) -> tuple[str, str]:
    """("hid", "usb") on Windows and macOS, ("usb", "hid") elsewhere."""
    platform = sys.platform if platform is None else platform
    if platform.startswith("win") or platform == "darwin":
        return "hid", "usb"
    return "usb", "hid"


def transport_problem(scheme: str) -> str:
    """Why a transport cannot work here ("" when its library loads): no libusb, no hidapi."""
    try:
        if scheme == "usb":
            from imuscope.core.devices.usb import resolve_backend

            if resolve_backend() is None:
                return "no libusb found (pip install libusb-package, or install the system's libusb-1.0)"
        else:
            from imuscope.core.devices.usb.hidapi_transport import load_hid_module

            module = load_hid_module()
            return "" if module is not None else "hidapi not found"
    except Exception as exc:
        return str(exc)
    return ""


def list_scheme(scheme: str, include_unsupported: bool = True) -> list[tuple[str, str]]:
    """What one transport sees now (never raises)."""
    from imuscope.core.devices.usb import list_hid_devices, list_usb_devices

    lister = list_usb_devices if scheme == "usb" else list_hid_devices
    return lister(include_unsupported=include_unsupported)


@dataclass
class Choice:
    """scheme: the transport a bare ``usb`` uses now; reason: why, in words; seen: per scheme,
    the (url, description) pairs it lists (1042/1044s included, marked)."""

    scheme: str
    reason: str
    seen: dict[str, list[tuple[str, str]]]


def choose(platform: str | None = None, seen: dict | None = None) -> Choice:
    """The transport for a bare ``usb``; ``seen`` (per scheme listings) is looked up when None."""
    first, second = preferred_schemes(platform)
    seen = dict(seen) if seen is not None else {}
    for scheme in (first, second):
        if scheme not in seen:
            seen[scheme] = list_scheme(scheme)
    system = "Linux" if first == "usb" else "Windows and macOS"
    if seen[first] or not seen[second]:
        found = (
            ""
            if seen[first]
            else " (it sees no 1056 now, nor does " + TRANSPORT_NAMES[second] + ")"
        )
        reason = f"{TRANSPORT_NAMES[first]}, the first choice on {system}{found}"
        return Choice(first, reason, seen)
    return Choice(
        second,
        f"{TRANSPORT_NAMES[second]}: {TRANSPORT_NAMES[first]}, the first choice on {system}, "
        "sees no 1056",
        seen,
    )


def bare_usb_url(query: dict | None = None, platform: str | None = None) -> str:
    """The device URL a bare ``usb`` stands for now: ``usb://?…`` or ``hid://?…``."""
    query = {key: value for key, value in (query or {}).items() if value is not None}
    scheme = choose(platform).scheme
    return f"{scheme}://" + ("?" + urlencode(query) if query else "")


def chosen_devices() -> list[tuple[str, str]]:
    """The supported 1056s through the transport a bare ``usb`` uses (the device picker's list)."""
    return list_scheme(choose().scheme, include_unsupported=False)


def is_1056_url(url: str) -> bool:
    """A URL of a real 1056 on either transport (``usb://…``, ``hid://…``)."""
    return url.startswith(("usb://", "hid://"))
