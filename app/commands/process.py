"""``imuscope process IN --out OUT.csv [--engine NAME] [--no-zupt] [--offline] [--json]``.

Reads any supported log (``core.logs.open_log``), applies the calibration/profile found in its
header (keys ``calibration`` and/or ``profile``, in the layouts ``core.fusion.profile`` reads:
``compass``, ``gyro_offsets_dps``/``gyro``, latency, ``zupt``), runs ``core.pipeline.process_block`` and writes
the results CSV: interfaces.md's fixed columns first, then the diagnostics
(``gyro_bias_x_dps``…, ``mag_disturbed``, ``acc_rejected``, ``rest_detected``, ``gyro_bridged``,
``acc_bridged``). Bad input → exit 2 with ``imuscope process: FILE[:LINE]: problem``.

What the USB driver records under ``calibration`` — ``host`` (corrections it applied on the host)
and ``factory`` (the unit's conversion constants) — is already in the samples and is not applied
again; neither is the simulator's ``simulator`` entry (its error model, i.e. ground truth).
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

from core.results import RESULT_COLUMNS, Results

# decimals per fixed column (multiples of 3, see _format_column): time µs, quaternion 1e-9,
# acceleration / velocity / position 1e-6; stationary 0/1
_FIXED_DECIMALS = (6, 9, 9, 9, 9, 6, 6, 6, 6, 6, 6, 6, 6, 6, 0)
_PAD = 0  # padding byte, removed before writing

# three-digit groups as ASCII: zero-padded ("007"), and for the leading group without zeros
_DIGITS3 = np.array([list(f"{i:03d}".encode()) for i in range(1000)], np.uint8)
_LEAD3 = np.array([[_PAD if c == ord("0") and f"{i:03d}"[:k + 1] == "0" * (k + 1) else c
                    for k, c in enumerate(f"{i:03d}".encode())] for i in range(1000)], np.uint8)
_LEAD3_UNITS = _LEAD3.copy()
_LEAD3_UNITS[0, 2] = ord("0")  # the units group shows "0" for zero


def _diagnostic_columns(results: Results):
    """[(name, (N,) values, decimals)] for the diagnostics, in a stable order."""
    cols = []
    for key in sorted(results.diagnostics):
        value = np.asarray(results.diagnostics[key])
        decimals = 0 if value.dtype == bool else 6
        if value.ndim == 2 and value.shape[1] == 3:
            unit = "_dps" if key.endswith("_dps") else ""
            stem = key[: -len(unit)] if unit else key
            for axis, column in zip("xyz", value.T):
                cols.append((f"{stem}_{axis}{unit}", column.astype(float), decimals))
        elif value.ndim == 1:
            cols.append((key, value.astype(float), decimals))
    return cols


def _column_plan(values: np.ndarray, decimals: int):
    finite = np.isfinite(values)
    v = np.where(finite, values, 0.0)
    scale = 10**decimals
    scaled = np.rint(np.abs(v) * scale).astype(np.int64)
    negative = (v < 0) & (scaled > 0)
    integer, fraction = np.divmod(scaled, scale)
    top = int(integer.max()) if len(values) else 0
    groups = max(1, -(-len(str(top)) // 3))
    width = 1 + 3 * groups + (1 + decimals if decimals else 0)
    return finite, negative, integer, fraction, groups, width


def _fill_column(rows: np.ndarray, plan, decimals: int) -> None:
    """Write one column's ASCII into ``rows`` (width, N) uint8: one contiguous row per character
    position, three-digit lookup tables, padding bytes 0 (stripped before writing); NaN → empty."""
    finite, negative, integer, fraction, groups, _ = plan
    rows[0] = np.where(negative, ord("-"), _PAD)
    leading = np.ones(len(integer), bool)
    r = 1
    for k in range(groups - 1, -1, -1):
        g = (integer // 1000**k) % 1000
        lead_table = _LEAD3_UNITS if k == 0 else _LEAD3
        for j in range(3):
            rows[r + j] = np.where(leading, lead_table[:, j][g], _DIGITS3[:, j][g])
        leading &= g == 0
        r += 3
    if decimals:
        rows[r] = ord(".")
        r += 1
        for k in range(decimals // 3 - 1, -1, -1):
            g = (fraction // 1000**k) % 1000
            for j in range(3):
                rows[r + j] = _DIGITS3[:, j][g]
            r += 3
    if not finite.all():
        rows[:, ~finite] = _PAD


def write_results_csv(results: Results, path, chunk_rows: int = 100_000) -> int:
    """Write the results CSV; returns the number of rows. Vectorised fixed-point formatting."""
    fixed = results.fixed_columns()
    extra = _diagnostic_columns(results)
    names = list(RESULT_COLUMNS) + [name for name, _, _ in extra]
    columns = [(fixed[:, i], d) for i, d in enumerate(_FIXED_DECIMALS)] + [(v, d) for _, v, d in extra]
    n = len(results)
    with open(path, "wb") as out:
        out.write((",".join(names) + "\n").encode())
        for start in range(0, n, chunk_rows):
            stop = min(n, start + chunk_rows)
            plans = [_column_plan(values[start:stop], decimals) for values, decimals in columns]
            total = sum(plan[-1] + 1 for plan in plans)
            buf = np.empty((total, stop - start), np.uint8)
            r = 0
            for (values, decimals), plan in zip(columns, plans):
                width = plan[-1]
                _fill_column(buf[r:r + width], plan, decimals)
                buf[r + width] = ord(",")
                r += width + 1
            buf[r - 1] = ord("\n")
            text = np.ascontiguousarray(buf.T).ravel()
            out.write(text[text != _PAD].tobytes())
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
