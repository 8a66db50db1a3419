"""``imuscope spectrum IN [--start-s S] [--stop-s S] [--json] [--csv OUT]``: where in frequency
the sensors' signal is.

The amplitude spectral density of the accelerometer, the gyroscope and the compass
(``imuscope.core.analysis.spectrum``): each axis's noise floor and its strongest lines (a vibration, a cadence).
``--csv`` also writes the spectra, one row per frequency. Exit 0; 2 for an unreadable log, a
stretch that cannot give a spectrum (too short, a gap in time) or an unwritable ``--csv``; 3 when
no sensor has enough readings for one (``--json`` then says why, with ``"accepted": false``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from imuscope.app.commands import EXIT_NOT_GOOD_ENOUGH, EXIT_OK, analyse_stretch, print_json_verdict
from imuscope.core.files.outputs import replace_when_complete
from imuscope.core.errors import ImuscopeError


def run(args) -> int:
    from imuscope.core.analysis.spectrum import report_json, report_lines, spectrum_report

    report = analyse_stretch(args, spectrum_report)
    reason = (
        None
        if report.sensors
        else "no sensor gave a spectrum: "
        + "; ".join(f"{sensor}: {why}" for sensor, why in report.left_out.items())
    )
    if args.csv and reason is None:
        write_spectra_csv(args.csv, report)
    if args.json:
        return print_json_verdict(report_json(report), reason, args)
    else:
        print(
            f"spectrum: {report.duration_s:.1f} s, {report.samples} samples at {1e3 * report.sample_interval_s:.3g} ms, "
            f"resolution {report.resolution_hz:.3g} Hz"
        )
        print("\n".join("  " + line for line in report_lines(report)))
    return EXIT_OK if reason is None else EXIT_NOT_GOOD_ENOUGH


UNIT_SLUGS = {"g": "g", "°/s": "dps", "G": "gauss"}  # as in the log's column names


def write_spectra_csv(path, report) -> None:
    """``freq_hz`` and one column per sensor axis, named with its unit as the log's columns are:
    ``acc_g_per_sqrt_hz_x``, ``gyro_dps_per_sqrt_hz_x``, ``mag_gauss_per_sqrt_hz_x``, …"""
    path = Path(path)
    names, columns = [], []
    for sensor, spectrum in report.sensors.items():
        for i, axis in enumerate("xyz"):
            names.append(f"{sensor}_{UNIT_SLUGS[spectrum.unit]}_per_sqrt_hz_{axis}")
            columns.append(spectrum.asd[:, i])
    if not columns:
        raise ImuscopeError(f"{path}: no sensor gave a spectrum, nothing to write")
    freq = next(iter(report.sensors.values())).freq_hz
    try:
        path.parent.mkdir(parents=True, exist_ok=True)

        def write(partial):
            with open(partial, "w", encoding="utf-8", newline="\n") as out:
                np.savetxt(
                    out,
                    np.column_stack([freq, *columns]),
                    delimiter=",",
                    fmt="%.6g",
                    header=",".join(["freq_hz", *names]),
                    comments="",
                )

        replace_when_complete(path, write)
    except OSError as exc:
        raise ImuscopeError(f"{path}: cannot write: {exc.strerror or exc}") from exc
