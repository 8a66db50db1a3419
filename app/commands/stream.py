"""``imuscope stream HOST:PORT[?key_file=KEY] [--key-file KEY]``: the live device through the
pipeline, out over UDP as JSON (signed with the shared key when one is given: imuscope.core.udp.auth).

One datagram per sample (``imuscope.core.udp.stream``): raw readings, attitude, linear acceleration,
velocity and position, for PlotJuggler's UDP server (JSON, timestamp field ``timestamp``), a
game engine or a script; with ``--record OUT.csv`` every raw sample goes into a log too (a headless
capture watched live elsewhere). Runs until ``--seconds`` of device time have gone out, the
device ends, or Ctrl+C; then prints what was sent.
"""

from __future__ import annotations

import sys
from urllib.parse import urlencode

from imuscope.app.commands.record import (
    WALL_GRACE_S,
    attach_with_profile,
    device_url,
    open_recorder,
    report_device,
)
from imuscope.core.devices import open_device
from imuscope.core.devices.interval import FASTEST_INTERVAL_MS, AveragingListener
from imuscope.core.motion.pipeline import LivePipeline, ReleasedSamples
from imuscope.core.session.reader import DeviceTimeLimit, Fanout, run_for
from imuscope.core.samples import SampleBlock
from imuscope.core.udp.stream import UdpStreamer
from imuscope.core.motion.zupt import with_zupt_preset


class PipelineToUdp:
    """Reader-thread listener: each block through the live pipeline, each sample with its result
    out to the streamer."""

    def __init__(self, pipeline: LivePipeline, streamer: UdpStreamer):
        self.pipeline = pipeline
        self.streamer = streamer
        self._released = ReleasedSamples()

    def on_block(self, block) -> None:
        results = self.pipeline.process(block)
        self.streamer.send(self._released.pair(block, results), results)

    def on_stop(self) -> None:
        results = self.pipeline.flush()
        if len(results):  # an engine with look-ahead: its last samples
            self.streamer.send(self._released.pair(SampleBlock.empty(), results), results)


def run(args) -> int:
    try:
        if args.engine:
            from imuscope.core.fusion import parse_engine_spec

            parse_engine_spec(
                args.engine
            )  # a wrong engine or parameter is said before the device opens
        target = args.target
        if getattr(args, "send_key_file", None):
            if "key_file=" in target:
                raise ValueError(f"{target!r} names a key file already: give it once")
            target += ("&" if "?" in target else "?") + urlencode({"key_file": args.send_key_file})
        streamer = UdpStreamer.for_target(target)
    except ValueError as exc:  # KeyFileError too
        print(f"imuscope stream: {exc}", file=sys.stderr)
        return 2
    for warning in streamer.key_warnings:
        print(f"imuscope stream: warning: {warning}", file=sys.stderr)
    if args.seconds is not None and args.seconds <= 0:
        print("imuscope stream: --seconds must be positive", file=sys.stderr)
        return 2
    args.realtime = not args.fast  # a stream is watched as it happens
    device = open_device(device_url(args))
    try:
        with streamer:
            return _stream(args, device, streamer)
    finally:
        device.close()


def _stream(args, device, streamer: UdpStreamer) -> int:
    profile_header, first = attach_with_profile(device, "stream")
    profile = (
        with_zupt_preset(profile_header, args.zupt_preset) if args.zupt_preset else profile_header
    )
    averaged = (
        device.info.kind == "usb"
        and (args.interval_ms or FASTEST_INTERVAL_MS) > FASTEST_INTERVAL_MS
    )
    interval_s = args.interval_ms / 1000.0 if averaged else None
    pipeline = LivePipeline(
        args.engine or "default", not args.no_zupt, profile, interval_s=interval_s
    )
    listener = PipelineToUdp(pipeline, streamer)
    if averaged:  # the 1056 samples every 4 ms; its data interval groups them into events host-side
        listener = AveragingListener(listener, args.interval_ms)
    recorder = None
    if args.record:  # every raw sample into a log as well, as `imuscope record` writes it
        recorder = open_recorder(device, profile_header, args.record, "stream")
        if recorder is None:
            return 2
        listener = Fanout([listener, recorder])
    limit = DeviceTimeLimit(listener, args.seconds) if args.seconds is not None else None
    head = limit or listener
    if first is not None:
        head.on_block(first)
    signed = ", signed" if streamer.key is not None else ""
    print(
        f"imuscope stream: {device.info.kind} device → udp://{streamer.target} "
        f"(engine {pipeline.engine.spec}{signed}; Ctrl+C stops)",
        file=sys.stderr,
    )
    wall_s = None
    if args.seconds is not None and device.info.kind != "sim":
        wall_s = args.seconds + WALL_GRACE_S
    interrupted = False
    try:
        reader = run_for(device, wall_s, [head], until=limit.done if limit else None)
    except KeyboardInterrupt:  # run_for has stopped the reader on its way out
        reader, interrupted = None, True
    device.close()
    report_device(device, "stream")
    if recorder is not None:
        recorder.close()
        if recorder.error:
            print(f"imuscope stream: {recorder.error}", file=sys.stderr)
            return 2
        print(f"{args.record}: {recorder.samples_written} samples", file=sys.stderr)
    if reader is not None and reader.error is not None:
        print(f"imuscope stream: {reader.error}", file=sys.stderr)
        return 2
    lost = f", {streamer.dropped} not sent ({streamer.last_error})" if streamer.dropped else ""
    print(
        f"udp://{streamer.target}: {streamer.sent} messages{lost}"
        + (" (interrupted)" if interrupted else ""),
        file=sys.stderr,
    )
    return 0
