"""The PhidgetSpatial 1056 backends: ``usb://`` (pyusb) and ``hid://`` (hidapi), and their fakes.

URLs: ``usb://`` / ``hid://`` (the first 1056 the transport finds) or ``usb://SERIAL`` /
``hid://SERIAL``, with query parameters

- ``interval_ms``: data interval, 4 or 8…1000 in steps of 8 (default 8; host-side averaging for
  ``read_averaged``; ``read`` always returns every 4 ms sample);
- ``reconnect``: 1 (default) waits for a replug after an unplug and continues; 0 ends the stream;
- ``raw``: path of a raw capture to write (see :mod:`imuscope.core.devices.usb.raw_capture`).

The pyusb backend: ``IMUSCOPE_USB_BACKEND=module:factory`` when set (the fake 1056 for tests),
else the system's libusb, then libusb-package's bundled copy, then pyusb's default. The hid
module: ``IMUSCOPE_HID_MODULE=module[:factory]`` when set (the fake hid module for tests), else
cython-hidapi's ``hidraw`` on Linux, then its ``hid``. Only the environment names either: a URL
is data (a setup file, a recent-devices list, a link), and one that named a module would import
and call it. ``?backend=`` is refused on both schemes.

Entry points: :func:`open_usb_url`, :func:`open_hid_url` (registry factories),
:func:`list_usb_devices`, :func:`list_hid_devices` (registry listers; never raise),
:func:`open_sim_via_usb` (the simulator through encoder → fake USB → the driver),
:func:`open_capture` (replay a raw capture as a device). Which transport a bare ``usb`` means:
:mod:`imuscope.core.devices.usb.choice`.
"""

from __future__ import annotations

import importlib
import os

from imuscope.core.errors import DeviceError

BACKEND_ENV = "IMUSCOPE_USB_BACKEND"


def _load_factory(spec: str):
    module_name, _, attribute = spec.partition(":")
    if not module_name or not attribute:
        raise DeviceError(f"USB backend {spec!r} must be written module:factory")
    try:
        return getattr(importlib.import_module(module_name), attribute)
    except (ImportError, AttributeError) as exc:
        raise DeviceError(f"USB backend {spec!r} cannot be loaded: {exc}") from exc


def resolve_backend():
    """The pyusb backend: $IMUSCOPE_USB_BACKEND (module:factory), else the system's libusb-1.0
    when one is installed, else the copy libusb-package ships (so a fresh machine needs no
    system libusb), else None (pyusb's own search)."""
    spec = os.environ.get(BACKEND_ENV) or None
    if spec:
        backend = _load_factory(spec)()
        if backend is None:
            raise DeviceError(f"USB backend {spec!r} returned no backend")
        return backend
    for find in (_system_libusb1, _packaged_libusb1):
        try:
            backend = find()
        except Exception:  # noqa: BLE001 - a broken libusb must not stop the next one being tried
            backend = None
        if backend is not None:
            return backend
    return None


def _system_libusb1():
    import usb.backend.libusb1

    return usb.backend.libusb1.get_backend()


def _packaged_libusb1():
    import libusb_package

    return libusb_package.get_libusb1_backend()


def _flag(query: dict, key: str, default: bool) -> bool:
    from imuscope.core.devices.registry import query_flag

    return query_flag(query, key, default)


def open_usb_url(url: str, query: dict, target: str):
    """Registry factory for ``usb://[SERIAL]?interval_ms=8&reconnect=1&raw=PATH``."""
    from imuscope.core.devices.usb.driver import Phidget1056Device

    _refuse_backend_in(url, query, BACKEND_ENV)
    return Phidget1056Device(url, backend=resolve_backend(), **_device_kwargs(query, target))


def _refuse_backend_in(url: str, query: dict, variable: str) -> None:
    if "backend" in query:
        raise DeviceError(
            f"{url!r}: a URL cannot choose the USB backend (it would import the module it names); "
            f"set {variable}=module:factory in the environment instead"
        )


def _device_kwargs(query: dict, target: str) -> dict:
    return dict(
        serial=target.strip("/") or None,
        interval_ms=float(query.get("interval_ms", 8)),
        reconnect=_flag(query, "reconnect", True),
        raw_path=query.get("raw") or None,
    )


def open_hid_url(url: str, query: dict, target: str):
    """Registry factory for ``hid://[SERIAL]?interval_ms=8&reconnect=1&raw=PATH``."""
    from imuscope.core.devices.usb.driver import Phidget1056Device
    from imuscope.core.devices.usb.hidapi_transport import (
        HID_MODULE_ENV,
        HidapiTransport,
        load_hid_module,
    )

    _refuse_backend_in(url, query, HID_MODULE_ENV)
    transport = HidapiTransport(load_hid_module())
    return Phidget1056Device(url, transport=transport, **_device_kwargs(query, target))


def list_transport_devices(transport, include_unsupported: bool = False) -> list[tuple[str, str]]:
    """(url, description) of each 1056 ``transport`` sees (1042/1044s too, marked, with
    include_unsupported). Raises what the transport raises (no library, enumeration failed)."""
    from imuscope.core.devices.usb.driver import is_supported_version, model_for_version
    from imuscope.core.errors import DeviceError

    found = []
    for candidate in transport.candidates():
        supported = is_supported_version(candidate.version)
        if not supported and not include_unsupported:
            continue
        problem = ""
        try:
            serial = candidate.serial or transport.read_serial(candidate)
        except DeviceError as exc:
            serial, problem = "", f" — cannot read it: {exc}"
        finally:
            transport.release(candidate)
        serial = "" if serial == "?" else serial
        note = "" if supported else " — not supported yet"
        found.append(
            (
                f"{transport.scheme}://{serial}",
                f"PhidgetSpatial 3/3/3 {model_for_version(candidate.version)}, serial {serial or '?'}, "
                f"version {candidate.version}{note}{problem}",
            )
        )
    return found


def list_usb_devices(include_unsupported: bool = False, backend=None) -> list[tuple[str, str]]:
    """(url, description) of each 1056 pyusb sees; [] quickly and quietly without libusb or devices.

    With include_unsupported, 1042/1044s on the same product id are listed too, marked as such.
    """
    try:
        from imuscope.core.devices.usb.pyusb_transport import PyUsbTransport

        backend = backend if backend is not None else resolve_backend()
        return list_transport_devices(PyUsbTransport(backend), include_unsupported)
    except Exception:  # noqa: BLE001 - no libusb, a broken backend: nothing to list
        return []


def list_hid_devices(include_unsupported: bool = False, module=None) -> list[tuple[str, str]]:
    """(url, description) of each 1056 hidapi sees; [] quietly without hidapi or devices."""
    try:
        from imuscope.core.devices.usb.hidapi_transport import HidapiTransport, load_hid_module

        return list_transport_devices(
            HidapiTransport(module if module is not None else load_hid_module()),
            include_unsupported,
        )
    except Exception:  # noqa: BLE001 - no hidapi, a broken module: nothing to list
        return []


def open_sim_via_usb(
    url: str,
    simulator=None,
    *,
    realtime: bool = False,
    duration_s: float | None = None,
    interval_ms: float = 8,
    reconnect: bool = True,
    version: int = 100,
    serial: str = "SIM-1056",
    raw_path=None,
    scenario: str = "figure8",
    seed: int = 0,
    errors=None,
    transport: str = "pyusb",
    clock=None,
):
    """The simulator through the fake 1056's USB bytes and the real driver (``sim://…&usb=1``).

    simulator: a imuscope.core.simulator.Simulator at 4 ms (None: one is built from scenario, seed, errors).
    realtime: pace packets every 8 ms like the hardware. duration_s: end the stream (an 'end'
    event) after that much simulated time. interval_ms: the data interval for read_averaged.
    version: the fake's device version (200–299: NEG_GAIN firmware). transport: "pyusb" (the fake
    pyusb backend) or "hidapi" (the fake hid module). clock: the fake's and the driver's clock (a
    fake_device.SimulatedClock runs a realtime stream in simulated time). Returns a (not yet
    open) Phidget1056Device whose ``fake`` attribute is the FakeUsbDevice (for fault injection).
    """
    import time
    from dataclasses import replace

    from imuscope.core.devices.usb.driver import Phidget1056Device
    from imuscope.core.devices.usb.fake_backend import Fake1056Backend
    from imuscope.core.devices.usb.fake_device import FakeUsbDevice
    from imuscope.core.devices.usb.sources import SimulatorSource

    if simulator is None:
        from imuscope.core.simulator import Simulator

        simulator = Simulator(scenario, seed, 4.0, errors)
    source = SimulatorSource(simulator, duration_s)
    clock = clock or time
    fake = FakeUsbDevice(
        source,
        serial=serial,
        version=version,
        realtime=realtime,
        seed=getattr(simulator, "seed", 0),
        keep_served=False,
        clock=clock,
    )

    class SimulatedUsb1056(Phidget1056Device):
        capabilities = replace(Phidget1056Device.capabilities, ground_truth=True)

        def _read(self, timeout_s):
            block = super()._read(timeout_s)
            if block is None and source.exhausted and not self.exhausted:
                self.exhausted = True
                self.emit(
                    "end", "simulation finished", self.decoder.last_time_s if self.decoder else None
                )
            return block

    if transport == "hidapi":
        from imuscope.core.devices.usb.fake_hid import FakeHidModule
        from imuscope.core.devices.usb.hidapi_transport import HidapiTransport

        route = {"transport": HidapiTransport(FakeHidModule([fake]))}
    elif transport == "pyusb":
        route = {"backend": Fake1056Backend([fake])}
    else:
        raise ValueError(f"transport must be 'pyusb' or 'hidapi', not {transport!r}")
    device = SimulatedUsb1056(
        url, interval_ms=interval_ms, reconnect=reconnect, raw_path=raw_path, clock=clock, **route
    )
    device.fake = fake
    device.simulator = simulator
    return device


def open_capture(path, url: str | None = None):
    """A (not yet open) device replaying a raw capture exactly (``usbcapture://PATH``)."""
    from imuscope.core.devices.usb.raw_capture import open_capture as _open_capture

    return _open_capture(path, url)


__all__ = [
    "open_usb_url",
    "open_hid_url",
    "list_usb_devices",
    "list_hid_devices",
    "list_transport_devices",
    "open_sim_via_usb",
    "open_capture",
    "resolve_backend",
    "BACKEND_ENV",
]
