"""``imuscope record OUT.csv --seconds S [--device usb|sim|URL] [--interval-ms N]``: a headless log."""

from __future__ import annotations

import sys
from pathlib import Path
from urllib.parse import urlencode

from imuscope.app.terminal import interrupted_status
from imuscope.core.devices import open_device
from imuscope.core.errors import DeviceError
from imuscope.core.calibration.profiles import apply_to_device, load_profile
from imuscope.core.session.reader import DeviceTimeLimit, run_for
from imuscope.core.session.recorder import Recorder, log_header

WALL_GRACE_S = 5.0
"""Wall time, beyond --seconds, a real device may take to deliver its last samples."""


def device_url(args) -> str:
    """The device URL for the command's options (the simulator paced in real time only with
    ``args.realtime``; ``args.key_file``, when the command has it, into a udp:// URL)."""
    return with_key_file(_device_url(args), getattr(args, "key_file", None))


def with_key_file(url: str, key_file: str | None) -> str:
    """``url`` with ``key_file=`` for a udp:// device (``--key-file``); DeviceError for another kind."""
    if not key_file:
        return url
    if not url.startswith("udp://"):
        raise DeviceError(
            f"--key-file is for a udp:// device (datagrams signed with the key), not {url!r}"
        )
    if "key_file=" in url:
        raise DeviceError(f"{url!r} names a key file already: give it once")
    return url + ("&" if "?" in url else "?") + urlencode({"key_file": key_file})


def report_device(device, command: str) -> None:
    """What the device refused (a UDP stream's dropped datagrams), on stderr; nothing when all was well."""
    summary = getattr(device, "dropped_summary", None)
    line = summary() if summary is not None else None
    if line:
        print(f"imuscope {command}: {device.info.name}: {line}", file=sys.stderr)


def warn_about_key(device, command: str) -> None:
    for warning in getattr(getattr(device, "key", None), "warnings", ()):
        print(f"imuscope {command}: warning: {warning}", file=sys.stderr)


def _device_url(args) -> str:
    if "://" in args.device:
        return args.device
    if args.device == "sim":
        query = {
            "scenario": args.scenario or "mixed",
            "seed": 0 if args.seed is None else args.seed,
            "realtime": int(bool(args.realtime)),
            # big blocks when running as fast as possible: generation costs per call
            "block_ms": 20 if args.realtime else 1000,
        }
        if args.seconds is not None:
            query["duration_s"] = args.seconds
        if args.interval_ms is not None:
            query["interval_ms"] = args.interval_ms
        return "sim://?" + urlencode(query)
    if args.device in ("usb", "hid"):
        from imuscope.core.devices.usb.choice import bare_usb_url

        query = {}
        if args.interval_ms is not None:
            query["interval_ms"] = args.interval_ms
        if getattr(args, "raw", None):
            query["raw"] = args.raw
        if args.device == "hid":
            return "hid://" + ("?" + urlencode(query) if query else "")
        return bare_usb_url(query)  # pyusb or hidapi, by platform and by which one sees a 1056
    raise SystemExit(
        f"imuscope {args.command}: unknown --device {args.device!r} (usb, hid, sim or a device URL)"
    )


def run(args) -> int:
    if args.seconds <= 0:
        print("imuscope record: --seconds must be positive", file=sys.stderr)
        return 2
    # the output first: a path that cannot be written must not wait for a device
    out = Path(args.out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(
            f"imuscope record: {out}: cannot create the folder {out.parent}: {exc.strerror or exc}",
            file=sys.stderr,
        )
        return 2
    device = open_device(device_url(args))
    try:
        return _record(args, device)
    finally:
        device.close()


def attach_with_profile(device, command: str):
    """Open ``device``, apply its profile and read once (settings take effect with the next
    read, so what follows is under the calibration in force). Returns (the profile's header: what
    processing must still apply, the first block read or None)."""
    warn_about_key(device, command)
    device.open()  # serial, firmware and calibration are known only once attached
    if device.info.kind == "udp":  # where it listens, and for whom
        print(f"imuscope {command}: {device.info.name}", file=sys.stderr)
    profile = load_profile(device.info.serial)
    applied = apply_to_device(
        profile, device
    )  # re-applied on every attach: the 1056 stores nothing
    for problem in profile.problems:
        print(f"imuscope {command}: {problem}", file=sys.stderr)
    return profile.as_header(applied), device.read(0.5)


def open_recorder(device, profile_header: dict, path, command: str):
    """A Recorder of ``device``'s samples into ``path`` under the header a recording of it
    carries; None, with the reason printed, when the file cannot be written."""
    header = log_header(device.info.header(), {"profile": profile_header})
    try:
        # the simulator knows its ground truth: keep it in the log for scoring
        return Recorder(path, header, truth=device.info.kind == "sim")
    except OSError as exc:
        print(f"imuscope {command}: {path}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return None


def _record(args, device) -> int:
    profile_header, first = attach_with_profile(device, "record")
    recorder = open_recorder(device, profile_header, args.out, "record")
    if recorder is None:
        return 2
    interrupted = None
    try:
        # --seconds is device time, whatever the pace: a simulator (also one given as a URL, e.g. from
        # `imuscope devices`) delivers it faster than real time; a 1056 that stops sending samples is
        # given up on after WALL_GRACE_S more of wall time
        limit = DeviceTimeLimit(recorder, args.seconds)
        if first is not None:
            limit.on_block(first)
        wall_s = None if device.info.kind == "sim" else args.seconds + WALL_GRACE_S
        reader = run_for(device, wall_s, [limit], until=limit.done)
    except (
        KeyboardInterrupt
    ) as exc:  # Ctrl+C or SIGTERM: run_for has stopped the reader; keep what came
        reader, interrupted = None, exc
    finally:
        recorder.close()
    device.close()  # a UDP stream counts what was still waiting for confirmation
    report_device(device, "record")
    if reader is not None and reader.error is not None:
        print(f"imuscope record: {reader.error}", file=sys.stderr)
        return 2
    if recorder.error:
        print(f"imuscope record: {recorder.error}", file=sys.stderr)
        return 2
    for event in reader.events if reader is not None else ():
        if event.kind == "disconnected":
            print(f"imuscope record: {event.message}", file=sys.stderr)
    if not getattr(args, "quiet", False):  # a capture `calibrate --device` names itself, or deletes
        print(
            f"{args.out}: {recorder.samples_written} samples, {recorder.bytes_written} bytes"
            + (" (interrupted)" if interrupted else ""),
            file=sys.stderr,
        )
    return interrupted_status(interrupted) if interrupted else 0
