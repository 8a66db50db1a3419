"""The ``imuscope`` command table: every command's arguments and help (the arguments several
commands share are in :mod:`imuscope.app.cli_arguments`). Imports nothing heavy, so ``--help`` stays fast."""

from __future__ import annotations

import argparse

from imuscope.app.cli_arguments import (
    DETECTOR_HELP,
    RECEIVE_KEY_HELP,
    SETUP_HELP,
    UDP_DEVICE_HELP,
    add_batch_arguments,
    add_device_arguments,
    add_map_argument,
    add_pipeline_arguments,
    add_stretch_arguments,
    detector_spec_argument,
)
from imuscope.core import __version__

SUBCOMMANDS = (
    "devices",
    "record",
    "stream",
    "process",
    "score",
    "report",
    "info",
    "markers",
    "convert",
    "profile",
    "engines",
    "calibrate",
    "noise",
    "spectrum",
    "bench",
    "gui",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="imuscope",
        description="PhidgetSpatial 1056 viewer: USB driver, calibration, fusion, dead reckoning, replay. "
        "With no command, opens the desktop app (on the simulator when no 1056 is attached); "
        "with a FILE, opens the app replaying it.",
    )
    parser.add_argument("--version", action="version", version=f"imuscope {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    devices = commands.add_parser(
        "devices", help="list attached 1056s and the simulator, one a line"
    )
    devices.add_argument("--json", action="store_true", help="print one JSON object")

    record = commands.add_parser("record", help="record a CSV v1 log headless")
    record.add_argument("out", metavar="OUT.csv", help="log file to write (.csv or .csv.gz)")
    record.add_argument("--seconds", type=float, required=True, help="how long to record, s")
    add_device_arguments(record, "noted in the header — the log keeps every raw 4 ms sample")
    record.add_argument(
        "--raw",
        metavar="OUT.bin",
        default=None,
        help="also save every USB packet with its host arrival time (usb devices)",
    )
    record.add_argument("--realtime", action="store_true", help="pace the simulator in real time")
    record.add_argument(
        "--overwrite",
        action="store_true",
        help="replace OUT.csv (and OUT.bin) if it exists "
        "(without it an existing log is kept: exit 2)",
    )
    record.add_argument("--key-file", metavar="KEY", default=None, help=RECEIVE_KEY_HELP)

    stream = commands.add_parser(
        "stream",
        help="the live device through the pipeline, out over UDP as JSON "
        "(one message per sample, e.g. for PlotJuggler)",
    )
    stream.add_argument(
        "target",
        metavar="HOST:PORT",
        help="where to send the datagrams (port default 9870; "
        "HOST:PORT?key_file=KEY signs them, as --key-file does)",
    )
    stream.add_argument(
        "--seconds",
        type=float,
        default=None,
        help="stop after this much device time, s (default: until Ctrl+C)",
    )
    add_device_arguments(stream, "the vendor's averaged events go out at it")
    stream.add_argument(
        "--fast", action="store_true", help="run the simulator as fast as it can, not in real time"
    )
    stream.add_argument(
        "--record",
        metavar="OUT.csv",
        default=None,
        help="also record every raw sample to this CSV v1 log, as `imuscope record` does",
    )
    stream.add_argument(
        "--overwrite", action="store_true", help="replace the --record log if it exists"
    )
    stream.add_argument(
        "--key-file",
        dest="send_key_file",
        metavar="KEY",
        default=None,
        help="sign every datagram with the shared key in this file (HMAC-SHA256), for a receiver "
        "given the same --key-file; a udp:// --device takes its own key as ?key_file=KEY",
    )
    add_pipeline_arguments(stream)

    process = commands.add_parser(
        "process",
        help="run the pipeline on a log and write the results CSV",
        description="Run the pipeline on a log and write the results CSV. With no --engine and no --zupt-preset "
        "the log is classified (auto): where the INS applies (a foot-mounted walk, a hand-held log with "
        "rests, a still one) it runs, giving the position and its standard deviation (pos_sd_*_m); "
        "elsewhere the smooth engine's attitude with the zero-velocity pipeline; what it chose and why "
        'is printed, and in --json\'s "mounting". The window replays a log the same way.',
    )
    process.add_argument("input", metavar="IN", help="log in any supported format")
    process.add_argument("--out", metavar="OUT.csv", required=True, help="results CSV to write")
    add_pipeline_arguments(process)
    when = (
        process.add_mutually_exclusive_group()
    )  # one default for a log everywhere: offline, as the app's replay
    when.add_argument(
        "--offline",
        dest="offline",
        action="store_true",
        default=True,
        help="non-causal smoothing over the whole log (the default, as the app's replay does)",
    )
    when.add_argument(
        "--causal",
        dest="offline",
        action="store_false",
        help="the live-equivalent run: each sample from the past only, as on a device",
    )
    process.add_argument(
        "--profile",
        metavar="FILE",
        default=None,
        help="device profile or calibration JSON to apply (over what the log header says)",
    )
    process.add_argument("--json", action="store_true", help="print a JSON summary")
    process.add_argument(
        "--strides",
        action="store_true",
        help="for a foot-mounted walk, also write its strides, one a row, beside the results "
        "(OUT-strides.csv: lift-off, landing, swing, period, length)",
    )
    add_stretch_arguments(
        process
    )  # processing starts afresh at --start-s: attitude initialised there
    add_map_argument(process)
    add_batch_arguments(process)

    score = commands.add_parser(
        "score",
        help="every engine on logs, scored against their reference: attitude "
        "RMSE, position error, loop closure, speed",
    )
    score.add_argument(
        "inputs", nargs="+", metavar="IN", help="logs in any supported format, or folders of them"
    )
    score.add_argument(
        "--engines",
        default="all",
        help="NAME[,NAME…] or all (default: all; see `imuscope engines`); a name may set parameters: "
        "vqf:tauMag=15,tauAcc=2",
    )
    score.add_argument("--setup", metavar="SETUP.json", default=None, help=SETUP_HELP)
    score.add_argument(
        "--sweep",
        action="append",
        metavar="NAME=V1,V2…",
        help="score each engine once per value of this parameter (repeat for every combination)",
    )
    score.add_argument(
        "--offline",
        action="store_true",
        help="every engine with the offline zero-velocity correction (smoothers always run offline)",
    )
    score.add_argument(
        "--no-zupt", action="store_true", help="plain integration, no zero-velocity updates"
    )
    score.add_argument(
        "--zupt-preset",
        type=detector_spec_argument,
        default=None,
        metavar="PRESET",
        help=DETECTOR_HELP,
    )
    score.add_argument("--json", action="store_true", help="print one JSON object")
    score.add_argument(
        "--csv", metavar="OUT", default=None, help="also write one row per log and engine"
    )
    add_stretch_arguments(score)  # each log's stretch is scored as a log of its own
    add_map_argument(score)
    score.add_argument(
        "--no-align",
        action="store_true",
        help="score a reference in another frame (motion capture) as it is, without fitting its "
        "world and body rotations to the estimate",
    )
    add_batch_arguments(score)

    report = commands.add_parser(
        "report",
        help="the log as one self-contained HTML page: what it holds, its "
        "trajectory and charts, every engine's scores, its header",
    )
    report.add_argument(
        "input", metavar="IN", help="log in any supported format, or a folder of them"
    )
    report.add_argument(
        "--out",
        metavar="REPORT.html",
        required=True,
        help="the page to write (for a folder: the folder to write NAME-report.html into)",
    )
    add_pipeline_arguments(report)
    report.add_argument(
        "--no-scores", action="store_true", help="leave out the table of every engine's scores"
    )
    add_stretch_arguments(report)
    add_batch_arguments(report)

    info = commands.add_parser(
        "info",
        help="what each log holds: format, length, sample interval, valid "
        "readings, reference, markers, header",
    )
    info.add_argument("inputs", nargs="+", metavar="IN", help="logs in any supported format")
    info.add_argument("--json", action="store_true", help="print one JSON object, headers whole")
    add_map_argument(info)

    markers = commands.add_parser(
        "markers",
        help="a log's markers with their notes, listed, added, noted and "
        "removed (kept beside the log)",
    )
    markers.add_argument("input", metavar="LOG", help="a log in any supported format")
    markers.add_argument(
        "--add",
        action="append",
        metavar="TIME[=NOTE]",
        help="a marker at TIME s on the log's clock, with a note (repeat it)",
    )
    markers.add_argument(
        "--note", action="append", metavar="N=TEXT", help="marker N's note (empty: none)"
    )
    markers.add_argument(
        "--remove",
        action="append",
        metavar="N",
        help="take marker N away (a recorded one is hidden; the log keeps it)",
    )
    markers.add_argument(
        "--import",
        dest="import_csv",
        metavar="CSV",
        help="add a marker for each row of time_s,note (a video's annotation, a stopwatch's laps)",
    )
    markers.add_argument("--json", action="store_true", help="print one JSON object")

    convert = commands.add_parser(
        "convert",
        help="any supported log as a CSV v1 log (a stretch of it with --start-s/--stop-s)",
    )
    convert.add_argument("input", metavar="IN", help="log in any supported format")
    convert.add_argument("out", metavar="OUT.csv", help="CSV v1 log to write (.csv or .csv.gz)")
    add_stretch_arguments(convert)
    add_map_argument(convert)

    profile = commands.add_parser(
        "profile",
        help="what a device's profile holds (calibrations applied on attach); "
        "import a calibration file, forget one",
    )
    profile.add_argument(
        "serial",
        metavar="SERIAL",
        help="the device's serial (`imuscope devices`; the simulator: SIM-1056)",
    )
    profile.add_argument(
        "--import",
        dest="import_files",
        action="append",
        metavar="CAL.json",
        help="put a calibration file into the profile: imuscope calibrate's (compass, gyro, latency), "
        "or a compass correction as the vendor's 13 numbers, x-io Fusion's or Magneto's",
    )
    profile.add_argument(
        "--forget",
        action="append",
        choices=("compass", "accelerometer", "gyro", "latency"),
        help="take that calibration out of the profile",
    )
    profile.add_argument("--json", action="store_true", help="print one JSON object")

    engines = commands.add_parser(
        "engines",
        help="list the orientation engines --engine accepts",
        description="list the orientation engines --engine accepts; with NAME, that "
        "engine's parameters, which --engine NAME:PARAM=VALUE[,PARAM=VALUE…] sets",
    )
    engines.add_argument("name", nargs="?", metavar="NAME", help="show this engine's parameters")
    engines.add_argument("--json", action="store_true")

    calibrate = commands.add_parser(
        "calibrate",
        help="compass, accelerometer, gyro or latency calibration, from "
        "a log or captured from a device",
    )
    kinds = calibrate.add_subparsers(dest="kind", metavar="KIND", required=True)
    about = {
        "compass": "hard/soft-iron fit from a log of turning the device",
        "accelerometer": "offsets and gains from the device held still on each of its six faces",
        "gyro": "gyro offsets (and drift) from a still capture",
        "latency": "compass delay from a pure-rotation capture",
    }
    kind_parsers = {}
    for kind, text in about.items():
        sub = kind_parsers[kind] = kinds.add_parser(kind, help=text)
        sub.add_argument(
            "input", metavar="IN", nargs="?", help="the log to calibrate from (or --device)"
        )
        sub.add_argument(
            "--device",
            default=None,
            help=f"capture from a device first (usb, sim or a device URL; {UDP_DEVICE_HELP}) "
            "instead of reading IN",
        )
        sub.add_argument(
            "--seconds",
            type=float,
            default=None,
            help="with --device: how long to capture, s "
            "(gyro 10, compass 60, accelerometer 49, "
            "latency 20)",
        )
        sub.add_argument(
            "--keep-log",
            metavar="LOG.csv",
            default=None,
            help="with --device: keep the capture there",
        )
        sub.add_argument(
            "--overwrite", action="store_true", help="replace the --keep-log file if it exists"
        )
        sub.add_argument("--key-file", metavar="KEY", default=None, help=RECEIVE_KEY_HELP)
        sub.add_argument(
            "--scenario", default=None, help=argparse.SUPPRESS
        )  # with --device sim: another motion
        sub.add_argument("--seed", type=int, default=None, help=argparse.SUPPRESS)
        sub.add_argument("--out", metavar="CAL.json", default=None)
        sub.add_argument("--json", action="store_true")
        sub.add_argument(
            "--save-profile",
            metavar="SERIAL",
            nargs="?",
            const="",
            default=None,
            help="store an accepted result in the device's profile (serial from the log header if omitted)",
        )
    compass = kind_parsers["compass"]
    compass.add_argument(
        "--field-gauss", type=float, default=None, help="expected local field strength, G"
    )
    compass.add_argument(
        "--lat", type=float, default=None, help="latitude, degrees (world magnetic model)"
    )
    compass.add_argument(
        "--lon", type=float, default=None, help="longitude, degrees (world magnetic model)"
    )
    add_stretch_arguments(compass)

    noise = commands.add_parser(
        "noise",
        help="sensor noise (Allan deviation) from a still log: random walk, bias instability",
    )
    noise.add_argument("input", metavar="IN")
    add_stretch_arguments(noise)
    noise.add_argument(
        "--json", action="store_true", help="print one JSON object (curves included)"
    )

    spectrum = commands.add_parser(
        "spectrum",
        help="amplitude spectral density of the sensors: noise floor and vibration lines",
    )
    spectrum.add_argument("input", metavar="IN")
    add_stretch_arguments(spectrum)
    spectrum.add_argument(
        "--json", action="store_true", help="print one JSON object (spectra included)"
    )
    spectrum.add_argument(
        "--csv",
        metavar="OUT",
        default=None,
        help="also write the spectra: freq_hz and one column per sensor axis (unit/√Hz)",
    )

    bench = commands.add_parser("bench", help="speed benchmark against the peers, one run")
    bench.add_argument("--json", action="store_true")
    bench.add_argument(
        "--seconds", type=float, default=3600.0, help="length of the synthetic log, s"
    )

    gui = commands.add_parser("gui", help="open the desktop app (the default with no command)")
    gui.add_argument("files", nargs="*", metavar="FILE", help="logs to replay")
    gui.add_argument(
        "--device",
        default=None,
        help="device URL to start on, or usb (pyusb or hidapi by platform) "
        f"(default: a 1056, else the simulator; {UDP_DEVICE_HELP})",
    )
    gui.add_argument("--key-file", metavar="KEY", default=None, help=RECEIVE_KEY_HELP)
    return parser
