"""``imuscope calibrate compass|accelerometer|gyro|latency IN|--device D [--seconds S] [--out CAL.json] [--json]``.

With ``--device`` the capture is recorded first (what to do meanwhile is printed; the simulator
performs the motion itself), then calibrated as any log: one command from a 1056 to its profile
with ``--save-profile``.

Reads any supported log, runs the calibration in ``imuscope.core.calibration`` and prints the result
(human-readable, or one JSON object with ``--json`` — also when refused). Exit 0 accepted,
2 unreadable input (raised as ImuscopeError, printed by imuscope.app.cli), 3 valid input that does not
give a good calibration. ``--out`` is written only for an accepted calibration, so a refused one
can never be loaded by mistake.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from imuscope.app.commands import EXIT_NOT_GOOD_ENOUGH, EXIT_OK
from imuscope.core.errors import ImuscopeError
from imuscope.core.files.jsonio import json_safe


def _fmt(values, unit: str, digits: int = 4) -> str:
    if values is None:
        return "—"
    return "[" + ", ".join(f"{v:+.{digits}f}" for v in values) + f"] {unit}"


def _read(path):
    """(header, block) of the log, the block as the sensor measured it: the host-side
    corrections the recording device applied (``calibration.host``) undone."""
    from imuscope.core.calibration.raw_readings import host_corrections, undo_host_corrections
    from imuscope.core.logs import open_log

    from imuscope.core.timebase import steady_interval_s

    reader = open_log(path)
    block = reader.read_all()
    if len(block) > 1:
        steady_interval_s(block.time_s, path)  # frozen time stamps: refused, naming the file
    return reader.header, undo_host_corrections(
        block, host_corrections(reader.header.get("calibration"))
    )


def _provenance(args, header: dict) -> dict:
    # a capture not kept names the device it came from, not a temporary file that is gone
    source = (
        args.input
        if args.device is None or args.keep_log
        else f"{args.device} ({args.kind} capture, not kept)"
    )
    return {
        "serial": str(header.get("serial", "")),
        "source_file": str(source),
        "device": header.get("device"),
    }


def _profile_compass(args, header: dict):
    """The device's compass calibration so far (its profile's, by --save-profile or the log's
    serial), or None: a hard-iron result keeps its soft iron."""
    from imuscope.core.errors import CalibrationError
    from imuscope.core.calibration.profiles import load_profile

    serial = args.save_profile or str(header.get("serial", "") or "")
    if not serial:
        return None, None
    try:
        correction = load_profile(serial).compass_correction()
    except (CalibrationError, OSError, ValueError):
        return None, None
    return correction, serial


def _compass(args) -> tuple[dict, bool]:
    from imuscope.core.calibration.compass import calibrate_compass

    header, block = _read(args.input)
    block = block.slice_time(args.start_s, args.stop_s)
    profile_correction, serial = _profile_compass(args, header)
    result = calibrate_compass(
        block,
        expected_field_gauss=args.field_gauss,
        latitude_deg=args.lat,
        longitude_deg=args.lon,
        profile_correction=profile_correction,
    )
    out = result.as_json(_provenance(args, header))
    if out.get("soft_iron_source") == "profile":
        out["soft_iron_source"] = f"profile {serial}"
    return out, out["accepted"]


def _gyro(args) -> tuple[dict, bool]:
    from imuscope.core.calibration.gyro import calibrate_gyro

    header, block = _read(args.input)
    result = calibrate_gyro(block).as_json()
    result["provenance"] = _provenance(args, header)
    return result, result["accepted"]


def _latency(args) -> tuple[dict, bool]:
    from imuscope.core.calibration.latency import estimate_latency

    header, block = _read(args.input)
    result = estimate_latency(block).as_json()
    result["provenance"] = _provenance(args, header)
    return result, result["accepted"]


def _accelerometer(args) -> tuple[dict, bool]:
    from imuscope.core.calibration.accelerometer import calibrate_accelerometer

    header, block = _read(args.input)
    result = calibrate_accelerometer(block).as_json()
    result["provenance"] = _provenance(args, header)
    return result, result["accepted"]


def _print_accelerometer(out: dict) -> None:
    _print_verdict("accelerometer calibration", out)
    print(f"  still orientations: {len(out['orientations'] or [])} (from {out['holds']} holds)")
    if out.get("offset_g") is not None:
        print(f"  offset:         {_fmt([1e3 * v for v in out['offset_g']], 'mg', 2)}")
        print(f"  gain:           {_fmt(out['gain'], '', 5)}")
        check = (
            f"over {out['redundancy']} orientation{'s' * (out['redundancy'] != 1)} more than the 6 unknowns"
            if out["redundancy"]
            else "6 orientations for 6 unknowns: hold a tilted one too, to check the fit"
        )
        print(f"  residual:       {out['residual_mg']:.2f} mg RMS ({check})")


def _print_verdict(title: str, out: dict) -> None:
    print(f"{title}: {'ACCEPTED' if out['accepted'] else 'REFUSED'}")
    for reason in out.get("reasons") or ([out["reason"]] if out.get("reason") else []):
        print(f"  reason: {reason}")


MODEL_TEXT = {
    "full": "full (hard and soft iron)",
    "hard-iron": "hard-iron (offset only; soft iron: {})",
}


def _print_compass(out: dict) -> None:
    """The verdict, then only the figures that mean something for this capture: a refusal shows
    its reasons and the coverage, never the figures of a fit that is not a calibration."""
    from imuscope.core.calibration.compass import FULL_MAX_GAPS_PCT, HARD_IRON_MAX_GAPS_PCT

    m = out["metrics"]
    accepted = out["accepted"]
    print(f"compass calibration: {'ACCEPTED' if accepted else 'REFUSED'}")
    if accepted:
        print(
            "  model:          "
            + MODEL_TEXT[out["model"]].format(out.get("soft_iron_source") or "identity")
        )
    for reason in out.get("reasons") or []:
        print(f"  reason: {reason}")
    for note in out.get("notes") or []:
        print(f"  note: {note}")
    if m.get("gaps_pct") is not None:
        print(
            f"  coverage:       {out.get('regions_covered', 0)} of 100 regions, gaps {m['gaps_pct']:.1f} % "
            f"(full < {FULL_MAX_GAPS_PCT:g} %, hard-iron < {HARD_IRON_MAX_GAPS_PCT:g} %)"
        )
    if not out.get("fit_plausible"):
        return
    if out.get("fitted_field_gauss") is not None and not accepted:
        print(f"  fitted field:   {out['fitted_field_gauss']:.4f} G")
    variance = f"variance {m['variance_pct']:.2f} % (< 4.5)   "
    fit_error = f"fit error {m['fit_error_pct']:.2f} % (< 5)"
    wobble = f"wobble {m['wobble_pct']:.2f} % (< 4)   " if out.get("model") != "hard-iron" else ""
    print(f"  quality:        {variance}{wobble}{fit_error}")
    if not accepted:
        return
    print(
        f"  fit:            {out['provenance'].get('points_used')} readings, "
        f"{(out.get('outlier_fraction') or 0) * 100:.1f} % trimmed as outliers"
    )
    sigma = out.get("offset_sigma_gauss")
    spread = ""
    if sigma:
        spread = f"  ± [{', '.join(f'{100 * v:.2f}' for v in sigma)}] µT (1 σ"
        spread += (
            " from the readings; soft iron not fitted adds to it)"
            if out.get("model") == "hard-iron"
            else ")"
        )
    print(f"  offset:         {_fmt(out['offset_gauss'], 'G')}{spread}")
    print(
        "  matrix:         " + "\n                  ".join(_fmt(row, "") for row in out["matrix"])
    )
    print(
        f"  field:          {out['field_gauss']:.4f} G (fitted {out['fitted_field_gauss']:.4f} G"
        + (
            f", expected {out['provenance']['expected_field_gauss']:.4f} G from "
            f"{out['provenance']['expected_field_source']})"
            if out["provenance"].get("expected_field_gauss")
            else ")"
        )
    )
    dip = out.get("dip") or {}
    if dip.get("dip_std_deg") is not None:
        print(
            f"  dip angle:      {dip['dip_mean_deg']:.2f}° ± {dip['dip_std_deg']:.2f}° over {dip['n']} readings at rest"
        )
    if out.get("phidget13"):
        print("  Phidget 13:     " + " ".join(f"{v:.6g}" for v in out["phidget13"].values()))


def _print_gyro(out: dict) -> None:
    print(
        f"gyro calibration: {'ACCEPTED' if out['accepted'] else 'REFUSED'} ({out['duration_s']:.1f} s, {out['samples']} samples)"
    )
    if out.get("reason"):
        print(f"  reason: {out['reason']}")
    print(
        f"  offsets:        {_fmt(out['offsets_dps'], '°/s')}  ± {_fmt(out['offsets_sigma_dps'], '°/s')}"
    )
    print(f"  noise:          {_fmt(out['noise_dps'], '°/s')}")
    if out.get("drift_dps_per_s") is not None:
        print(f"  bias drift:     {_fmt(out['drift_dps_per_s'], '°/s per s', 6)}")
        print(f"  angle drift:    {_fmt(out['angle_drift_dps'], '°/s')} at rest without offsets")
    else:
        print("  bias drift:     — (needs a still capture of at least 60 s)")


def _print_latency(out: dict) -> None:
    _print_verdict("compass latency", out)
    if out.get("latency_samples") is not None:
        print(
            f"  latency:        {out['latency_samples']:.2f} samples = {out['latency_ms']:.1f} ms "
            f"(at {out['sample_interval_ms']:.3g} ms per sample)"
        )
    if out.get("crosscheck_samples") is not None:
        print(
            f"  cross-check:    {out['crosscheck_samples']:.2f} samples = {out['crosscheck_ms']:.1f} ms (rate correlation)"
        )
    curve = out.get("residual_by_lag") or []
    if curve:
        print("  residual linear acceleration by lag (m/s²):")
        print(
            "   "
            + "  ".join(f"{int(k)}:{r:.3f}" for k, r in curve[:16])
            + ("  …" if len(curve) > 16 else "")
        )


def _save_profile(args, out: dict):
    """Store an accepted calibration in the device's profile; the serial comes from the option or the log."""
    from imuscope.core.calibration.profiles import load_profile, save_profile

    serial = args.save_profile or out.get("provenance", {}).get("serial") or ""
    if not serial:
        raise ImuscopeError(
            f"{args.input}: the log names no device serial; give one: --save-profile SERIAL"
        )
    profile = load_profile(serial)
    {
        "compass": profile.set_compass,
        "accelerometer": profile.set_accelerometer,
        "gyro": profile.set_gyro,
        "latency": profile.set_latency,
    }[args.kind](out)
    return save_profile(profile)


RUNNERS = {
    "compass": (_compass, _print_compass),
    "accelerometer": (_accelerometer, _print_accelerometer),
    "gyro": (_gyro, _print_gyro),
    "latency": (_latency, _print_latency),
}


CAPTURE = {  # kind → (seconds, what to do meanwhile, the simulator's scenario for it)
    "gyro": (10.0, "hold the 1056 still", "rest"),
    "compass": (
        60.0,
        "turn the 1056 slowly through every orientation (roll it over, stand it on each edge)",
        "calibration-tumble",
    ),
    "latency": (
        20.0,
        "turn the 1056 back and forth about each axis in turn, without moving it along",
        "rotate",
    ),
    "accelerometer": (
        49.0,
        "hold the 1056 still for 3 s on each of its six faces in turn, and at a tilt or two",
        "six-faces",
    ),
}


def _capture(args, path: Path) -> None:
    """``--device``: record the capture into ``path``, then calibrate from it as from any log."""
    import argparse

    from imuscope.app.commands import record

    seconds, what, scenario = CAPTURE[args.kind]
    seconds = args.seconds or seconds
    if not args.device.startswith("sim"):
        print(f"imuscope calibrate: capturing {seconds:g} s: {what}", file=sys.stderr)
    capture = argparse.Namespace(
        command="calibrate",
        out=str(path),
        seconds=seconds,
        device=args.device,
        interval_ms=None,
        scenario=args.scenario or scenario,
        seed=args.seed,
        raw=None,
        realtime=False,
        key_file=getattr(args, "key_file", None),
        quiet=True,
    )
    if record.run(capture) != EXIT_OK:
        raise ImuscopeError(f"{args.device}: the capture failed (see above)")
    args.input = str(path)
    if args.keep_log:
        print(f"imuscope calibrate: capture kept in {path}", file=sys.stderr)


def run(args) -> int:
    if (args.input is None) == (args.device is None):
        print(
            "imuscope calibrate: give a log to calibrate from, or --device to capture one",
            file=sys.stderr,
        )
        return 2
    if args.device is None:
        return _calibrate(args)
    if args.keep_log:
        _capture(args, Path(args.keep_log))
        return _calibrate(args)
    import tempfile

    with tempfile.TemporaryDirectory(prefix="imuscope-capture-") as folder:  # gone afterwards
        _capture(args, Path(folder) / f"{args.kind}-capture.csv")
        return _calibrate(args)


def _calibrate(args) -> int:
    compute, show = RUNNERS[args.kind]
    out, accepted = compute(args)
    if args.out and accepted:
        from imuscope.core.calibration.compass_formats import save_calibration

        try:
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            save_calibration(args.out, out)
        except OSError as exc:
            raise ImuscopeError(f"{args.out}: cannot write: {exc.strerror or exc}") from exc
    saved_to = _save_profile(args, out) if accepted and args.save_profile is not None else None
    out["saved_to"] = {
        "out": str(args.out) if args.out and accepted else None,
        "profile": str(saved_to) if saved_to else None,
    }
    if args.json:
        json.dump(json_safe(out), sys.stdout, allow_nan=False, default=float)
        sys.stdout.write("\n")
    else:
        show(out)
        for line in _saved_lines(args, accepted, saved_to):
            print(line)
    return EXIT_OK if accepted else EXIT_NOT_GOOD_ENOUGH


def _saved_lines(args, accepted: bool, saved_to) -> list[str]:
    """Where the result went, or that it went nowhere."""
    lines = []
    if args.out:
        lines.append(
            f"  saved to {args.out}" if accepted else f"  not saved to {args.out} (refused)"
        )
    if args.save_profile is not None:
        lines.append(
            f"  saved in the profile {saved_to}"
            if saved_to
            else "  not saved in the profile (refused)"
        )
    if not args.out and args.save_profile is None:
        lines.append(
            "  not saved (give --out CAL.json or --save-profile to keep it)"
            if accepted
            else "  nothing saved (refused)"
        )
    if args.device is not None and not args.keep_log:
        lines.append("  the capture was not kept (give --keep-log LOG.csv to keep it)")
    return lines
