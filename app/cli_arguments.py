"""Argument groups several ``imuscope`` commands share (device, pipeline, stretch, column map,
batch), their help texts and the checks of their values (a bad value is a usage error)."""

from __future__ import annotations

import argparse


UDP_DEVICE_HELP = (
    "udp://:9870 receives `imuscope stream` from this machine only; "
    "udp://0.0.0.0:9870 listens to the network"
)
RECEIVE_KEY_HELP = (
    "with a udp:// --device: take only datagrams signed with the shared key in this file "
    "(HMAC-SHA256; the sender's `imuscope stream --key-file`); the others are dropped and counted"
)


def add_device_arguments(parser: argparse.ArgumentParser, usb_interval: str) -> None:
    parser.add_argument(
        "--device",
        default="sim",
        help="usb (pyusb or hidapi by platform), hid, sim, or a device URL "
        f"(default: sim; {UDP_DEVICE_HELP})",
    )
    parser.add_argument(
        "--interval-ms",
        type=float,
        default=None,
        help=f"data interval in ms (usb: 4 or 8..1000 in steps of 8, {usb_interval}; "
        "sim: the sample interval)",
    )
    parser.add_argument("--scenario", default=None, help="simulator scenario (sim only)")
    parser.add_argument("--seed", type=int, default=None, help="simulator seed (sim only)")


DETECTOR_HELP = (
    "zero-velocity detector: auto (the default: the log is classified; where the INS applies (a "
    "foot-mounted walk, a hand-held log with rests, a still one) it runs with a detector chosen for "
    "the log, elsewhere the attitude pipeline with the hand thresholds; the choice is in --json's "
    '"mounting"), the threshold presets hand (hand-held) or foot (foot-mounted), which keep the '
    "attitude pipeline unless --engine ins, or the INS's detectors shoe, ared, amvd, mbgtd; with "
    "thresholds of its own if wanted: foot:gyro_threshold_dps=40,window_s=0.08 (window_s, "
    "acc_tolerance_g, gyro_threshold_dps), shoe:shoe_threshold=3e5"
)


def detector_spec_argument(text: str) -> str:
    """``--zupt-preset``'s value as a canonical detector spec; a wrong one is a usage error."""
    from imuscope.core.motion.zupt import detector_spec, parse_detector_spec

    try:
        return detector_spec(*parse_detector_spec(text))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


SETUP_HELP = (
    "an imuscope setup (the app's File → Export setup…): its engine, the engines' parameters and "
    "the detector, where the command line leaves them unsaid"
)


def add_pipeline_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--setup", metavar="SETUP.json", default=None, help=SETUP_HELP)
    parser.add_argument(
        "--engine",
        default=None,
        metavar="ENGINE",
        help="orientation engine (see `imuscope engines`), with parameters if wanted: "
        "vqf:tauMag=15,tauAcc=2 (`imuscope engines NAME` lists them)",
    )
    parser.add_argument(
        "--no-zupt", action="store_true", help="plain integration, no zero-velocity updates"
    )
    parser.add_argument(
        "--zupt-preset",
        type=detector_spec_argument,
        default=None,
        metavar="PRESET",
        help=DETECTOR_HELP,
    )


def add_map_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--map",
        metavar="MAP.json",
        default=None,
        help="read CSVs with this column map (time, each sensor's columns and units: docs/formats.md)",
    )


def add_stretch_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--start-s", type=float, default=None, help="use samples from this time on")
    parser.add_argument("--stop-s", type=float, default=None, help="use samples before this time")


def jobs_argument(text: str) -> int:
    from imuscope.core.batch import parse_jobs

    try:
        return parse_jobs(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_batch_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--jobs",
        type=jobs_argument,
        default=None,
        metavar="N",
        help="logs processed at once, one process each (default: every core; 1: one after "
        "another in this process); the results are the same bit for bit",
    )
    parser.add_argument(
        "--cluster",
        default=None,
        metavar="tcp://HOST:8786",
        help="send the logs to this Dask scheduler instead (pip install 'imuscope[cluster]'; "
        "its workers need imuscope and read the logs by the same path)",
    )
