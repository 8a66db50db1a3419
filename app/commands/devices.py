"""``imuscope devices``: attached 1056s and the simulator's scenarios, one a line."""

from __future__ import annotations

import json

from core.devices import available_devices


def run(args) -> int:
    devices = available_devices()
    if args.json:
        print(json.dumps({"devices": [{"url": url, "description": text} for url, text in devices]}))
        return 0
    width = max((len(url) for url, _ in devices), default=0)
    for url, text in devices:
        print(f"{url:<{width}}  {text}")
    return 0
