"""``imuscope profile SERIAL [--import CAL.json]… [--forget compass|accelerometer|gyro|latency]… [--json]``: what a
device's profile holds, and changing it by hand (``imuscope.core.calibration.profile_changes``). The profile is what
the app and ``imuscope record`` apply to that 1056 on every attach."""

from __future__ import annotations

import json
import sys

from imuscope.app.fact_text import one_line
from imuscope.core.errors import LogFormatError
from imuscope.core.calibration.profile_changes import (
    forget_calibration,
    import_calibration,
    profile_facts,
)
from imuscope.core.calibration.profiles import load_profile, save_profile


def _lines(facts: dict, indent: str = "  ") -> list[str]:
    lines = []
    for key, value in facts.items():
        if isinstance(value, dict):
            lines.append(f"{indent}{key}:")
            lines += _lines(value, indent + "  ")
        else:
            lines.append(f"{indent}{key}: {one_line(value)}")
    return lines


def run(args) -> int:
    profile = load_profile(args.serial)
    for problem in profile.problems:
        print(f"imuscope profile: {problem}", file=sys.stderr)
    changes = []
    try:
        for path in args.import_files or ():
            changes.append(f"{import_calibration(profile, path)} calibration imported from {path}")
    except LogFormatError as exc:
        print(f"imuscope profile: {exc}", file=sys.stderr)
        return 2  # nothing saved: the profile stays as it was
    for kind in args.forget or ():
        changes.append(
            f"{kind} calibration forgotten"
            if forget_calibration(profile, kind)
            else f"no {kind} calibration to forget"
        )
    if changes:
        try:
            save_profile(profile)
        except OSError as exc:
            print(
                f"imuscope profile: {profile.path}: cannot write: {exc.strerror or exc}",
                file=sys.stderr,
            )
            return 2
    facts = profile_facts(profile)
    if args.json:
        print(json.dumps({**facts, "changes": changes}, allow_nan=False, default=str))
    else:
        for change in changes:
            print(f"imuscope profile: {change}", file=sys.stderr)
        print(f"profile of {args.serial}", *_lines(facts), sep="\n")
    return 0
