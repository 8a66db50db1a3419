"""``imuscope process IN --out OUT.csv [--engine NAME] [--no-zupt] [--offline] [--json]``.

Reads any supported log (``core.logs.open_log``), applies the calibration/profile found in its
header (keys ``calibration`` and/or ``profile``), runs ``core.pipeline.process_block`` and writes
the results CSV: interfaces.md's fixed columns first, then the diagnostics
(``gyro_bias_x_dps``…, ``mag_disturbed``, ``acc_rejected``, ``rest_detected``, ``gyro_bridged``,
``acc_bridged``). Bad input → exit 2 with ``imuscope process: FILE[:LINE]: problem``.
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

from core.results import RESULT_COLUMNS, Results

# decimals per fixed column: time µs, quaternion 1e-8, acceleration/velocity/position 1e-6
_FIXED_DECIMALS = (6, 8, 8, 8, 8, 6, 6, 6, 6, 6, 6, 6, 6, 6, 0)
_PAD = 0


def _diagnostic_columns(results: Results):
    """[(name, (N,) values, decimals)] for the diagnostics, in a stable order."""
    cols = []
    for key in sorted(results.diagnostics):
        value = np.asarray(results.diagnostics[key])
        decimals = 0 if value.dtype == bool else 5
        if value.ndim == 2 and value.shape[1] == 3:
            unit = "_dps" if key.endswith("_dps") else ""
            stem = key[: -len(unit)] if unit else key
            for axis, column in zip("xyz", value.T):
                cols.append((f"{stem}_{axis}{unit}", column.astype(float), decimals))
        elif value.ndim == 1:
            cols.append((key, value.astype(float), decimals))
    return cols


def _format_column(values: np.ndarray, decimals: int) -> np.ndarray:
    """(N, width) uint8 ASCII of fixed-point numbers, padding bytes = 0 (stripped later); NaN → empty."""
    finite = np.isfinite(values)
    v = np.where(finite, values, 0.0)
    scaled = np.rint(np.abs(v) * 10.0**decimals).astype(np.int64)
    negative = (v < 0) & (scaled > 0)
    scale = 10**decimals
    integer = scaled // scale
    fraction = scaled % scale
    int_digits = max(1, len(str(int(integer.max()))) if len(integer) else 1)
    width = 1 + int_digits + (1 + decimals if decimals else 0)
    out = np.zeros((len(values), width), np.uint8)
    out[:, 0] = np.where(negative, ord("-"), _PAD)
    remaining = integer.copy()
    for k in range(int_digits - 1, -1, -1):
        digit = remaining % 10
        remaining //= 10
        # leading zeros become padding, except the units digit
        significant = (integer >= 10 ** (int_digits - 1 - k)) | (k == int_digits - 1)
        out[:, 1 + k] = np.where(significant, ord("0") + digit, _PAD)
    if decimals:
        out[:, 1 + int_digits] = ord(".")
        remaining = fraction.copy()
        for k in range(decimals - 1, -1, -1):
            out[:, 2 + int_digits + k] = ord("0") + remaining % 10
            remaining //= 10
    out[~finite] = _PAD
    return out


def write_results_csv(results: Results, path, chunk_rows: int = 200_000) -> int:
    """Write the results CSV; returns the number of rows. Vectorised fixed-point formatting."""
    fixed = results.fixed_columns()
    extra = _diagnostic_columns(results)
    names = list(RESULT_COLUMNS) + [name for name, _, _ in extra]
    columns = [(fixed[:, i], d) for i, d in enumerate(_FIXED_DECIMALS)] + [(v, d) for _, v, d in extra]
    n = len(results)
    comma = np.full((0, 1), ord(","), np.uint8)
    with open(path, "wb") as out:
        out.write((",".join(names) + "\n").encode())
        for start in range(0, n, chunk_rows):
            stop = min(n, start + chunk_rows)
            parts = []
            for i, (values, decimals) in enumerate(columns):
                parts.append(_format_column(values[start:stop], decimals))
                sep = ord("\n") if i == len(columns) - 1 else ord(",")
                parts.append(np.full((stop - start, 1), sep, np.uint8))
            text = np.concatenate(parts, axis=1).ravel()
            out.write(text[text != _PAD].tobytes())
    del comma
    return n


def profile_from_header(header: dict):
    """The calibration/profile a log's header carries (``calibration`` and ``profile`` keys), or None."""
    found = {}
    for key in ("profile", "calibration"):
        value = header.get(key)
        if isinstance(value, str):
            try:
                value = json.loads(value)
            except ValueError:
                continue
        if isinstance(value, dict):
            found[key] = value
    if "data_interval_ms" in header:
        found["data_interval_ms"] = header["data_interval_ms"]
    return found or None


def run(args) -> int:
    from core.errors import LogFormatError
    from core.fusion import get_engine
    from core.logs import open_log
    from core.pipeline import process_block

    started = time.perf_counter()
    try:
        engine = get_engine(args.engine, offline=args.offline) if args.engine else None
    except ValueError as exc:
        print(f"imuscope process: {exc}", file=sys.stderr)
        return 2
    try:
        reader = open_log(args.input)
        block = reader.read_all()
    except LogFormatError as exc:
        print(f"imuscope process: {exc}", file=sys.stderr)
        return 2
    if len(block) == 0:
        print(f"imuscope process: {args.input}: no samples", file=sys.stderr)
        return 2
    if not (block.has_sensor("gyro") and block.has_sensor("acc")):
        print(f"imuscope process: {args.input}: needs gyroscope and accelerometer columns", file=sys.stderr)
        return 2
    profile = profile_from_header(getattr(reader, "header", {}) or {})
    name = args.engine or ("default-offline" if args.offline else "default")
    engine = get_engine(name, profile=profile, offline=args.offline)
    results = process_block(block, engine=engine, offline=args.offline, zupt=not args.no_zupt, profile=profile)
    try:
        rows = write_results_csv(results, args.out)
    except OSError as exc:
        print(f"imuscope process: {args.out}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    elapsed = time.perf_counter() - started
    summary = {"input": os.fspath(args.input), "format": getattr(reader, "format", None), "output": os.fspath(args.out),
               "engine": engine.name, "offline": bool(args.offline), "zupt": not args.no_zupt, "rows": rows,
               "profile_applied": bool(profile) and any(k in profile for k in ("profile", "calibration")), "final_position_m": results.pos_m[-1].tolist(),
               "stationary_fraction": float(np.mean(results.stationary)), "seconds": elapsed}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{args.out}: {rows} rows, engine {engine.name}{' (offline)' if args.offline else ''}, "
              f"{'no ' if args.no_zupt else ''}ZUPT, {elapsed:.2f} s", file=sys.stderr)
    return 0
