"""``imuscope record OUT.csv --seconds S [--device usb|sim|URL] [--interval-ms N]``: a headless log."""

from __future__ import annotations

import sys
from pathlib import Path
from urllib.parse import urlencode

from core.devices import open_device
from core.profiles import apply_to_device, load_profile
from core.reader import DeviceTimeLimit, run_for
from core.recorder import Recorder, log_header

WALL_GRACE_S = 5.0
"""Wall time, beyond --seconds, a real device may take to deliver its last samples."""


def device_url(args) -> str:
    """The device URL for the command's options; the simulator runs as fast as possible."""
    if "://" in args.device:
        return args.device
    if args.device == "sim":
        query = {"scenario": args.scenario or "mixed", "seed": 0 if args.seed is None else args.seed,
                 "duration_s": args.seconds, "realtime": int(bool(args.realtime)),
                 # big blocks when running as fast as possible: generation costs per call
                 "block_ms": 20 if args.realtime else 1000}
        if args.interval_ms is not None:
            query["interval_ms"] = args.interval_ms
        return "sim://?" + urlencode(query)
    if args.device == "usb":
        query = {}
        if args.interval_ms is not None:
            query["interval_ms"] = args.interval_ms
        if args.raw:
            query["raw"] = args.raw
        return "usb://" + ("?" + urlencode(query) if query else "")
    raise SystemExit(f"imuscope record: unknown --device {args.device!r} (usb, sim or a device URL)")


def run(args) -> int:
    if args.seconds <= 0:
        print("imuscope record: --seconds must be positive", file=sys.stderr)
        return 2
    # the output first: a path that cannot be written must not wait for a device
    out = Path(args.out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"imuscope record: {out}: cannot create the folder {out.parent}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    device = open_device(device_url(args))
    try:
        return _record(args, device)
    finally:
        device.close()


def _record(args, device) -> int:
    device.open()  # serial, firmware and calibration are known only once attached
    profile = load_profile(device.info.serial)
    applied = apply_to_device(profile, device)  # re-applied on every attach: the 1056 stores nothing
    for problem in profile.problems:
        print(f"imuscope record: {problem}", file=sys.stderr)
    # settings take effect with the next read: read once so the header shows the calibration in force
    first = device.read(0.5)
    header = log_header(device.info.header(), {"profile": profile.as_header(applied)})
    try:
        # the simulator knows its ground truth: keep it in the log for scoring
        recorder = Recorder(args.out, header, truth=device.info.kind == "sim")
    except OSError as exc:
        print(f"imuscope record: {args.out}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    # --seconds is device time, whatever the pace: a simulator (also one given as a URL, e.g. from
    # `imuscope devices`) delivers it faster than real time; a 1056 that stops sending samples is
    # given up on after WALL_GRACE_S more of wall time
    limit = DeviceTimeLimit(recorder, args.seconds)
    if first is not None:
        limit.on_block(first)
    wall_s = None if device.info.kind == "sim" else args.seconds + WALL_GRACE_S
    reader = run_for(device, wall_s, [limit], until=limit.done)
    recorder.close()
    if reader.error is not None:
        print(f"imuscope record: {reader.error}", file=sys.stderr)
        return 2
    if recorder.error:
        print(f"imuscope record: {recorder.error}", file=sys.stderr)
        return 2
    for event in reader.events:
        if event.kind == "disconnected":
            print(f"imuscope record: {event.message}", file=sys.stderr)
    print(f"{args.out}: {recorder.samples_written} samples, {recorder.bytes_written} bytes", file=sys.stderr)
    return 0
