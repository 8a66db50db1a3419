"""``imuscope engines [--json]``: the orientation engines ``--engine`` accepts, one a line."""

from __future__ import annotations

import json


def run(args) -> int:
    from core.fusion import engine_descriptions

    rows = engine_descriptions()
    if getattr(args, "json", False):
        print(json.dumps({"engines": rows}))
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        tags = []
        if r["default"]:
            tags.append(f"default {r['default']}")
        if not r["causal"]:
            tags.append("offline only")
        suffix = f"  [{', '.join(tags)}]" if tags else ""
        print(f"{r['name']:<{width}}  {r['description']}{suffix}")
    return 0
