"""``imuscope devices``: attached 1056s through each transport and the simulator's scenarios, one a line.

Each 1056 is listed once per transport that sees it (``usb://`` pyusb, ``hid://`` hidapi; on
Linux the same device can show through both), then ``#`` lines: what each transport sees, and
which one a bare ``usb`` (``--device usb``, the app's device picker) would use now.
"""

from __future__ import annotations

import json

from imuscope.core.devices.sim import list_sim_devices
from imuscope.core.devices.usb.choice import (
    TRANSPORT_NAMES,
    choose,
    list_scheme,
    preferred_schemes,
    transport_problem,
)


def _serials(devices) -> str:
    return ", ".join(url.split("://", 1)[1] or "?" for url, _ in devices) or "no 1056"


def run(args) -> int:
    schemes = preferred_schemes()
    seen = {scheme: list_scheme(scheme, include_unsupported=False) for scheme in schemes}
    choice = choose(seen=seen)
    problems = {scheme: transport_problem(scheme) for scheme in schemes}
    others = list_sim_devices()
    if args.json:
        listed = [
            {"url": url, "description": text, "transport": TRANSPORT_NAMES[scheme]}
            for scheme in schemes
            for url, text in seen[scheme]
        ]
        listed += [{"url": url, "description": text} for url, text in others]
        print(
            json.dumps(
                {
                    "devices": listed,
                    "transports": {
                        scheme: {
                            "name": TRANSPORT_NAMES[scheme],
                            "serials": [url.split("://", 1)[1] for url, _ in seen[scheme]],
                            "problem": problems[scheme],
                        }
                        for scheme in schemes
                    },
                    "bare_usb": {
                        "scheme": choice.scheme,
                        "transport": TRANSPORT_NAMES[choice.scheme],
                        "reason": choice.reason,
                    },
                }
            )
        )
        return 0
    rows = [
        (url, f"{text} ({TRANSPORT_NAMES[scheme]})")
        for scheme in schemes
        for url, text in seen[scheme]
    ]
    rows += others
    width = max((len(url) for url, _ in rows), default=0)
    for url, text in rows:
        print(f"{url:<{width}}  {text}")
    for scheme in schemes:
        problem = f" (unavailable: {problems[scheme]})" if problems[scheme] else ""
        print(f"# {TRANSPORT_NAMES[scheme]} sees {_serials(seen[scheme])}{problem}")
    print(f"# a bare usb (--device usb, the app's device picker) uses {choice.reason}")
    return 0
