"""``imuscope engines [NAME] [--json]``: the orientation engines ``--engine`` accepts, one a line;
with NAME, that engine's parameters (default, range, meaning), which ``--engine NAME:PARAM=VALUE``
sets."""

from __future__ import annotations

import json
import sys


def run(args) -> int:
    from imuscope.core.fusion import engine_descriptions, resolve_engine_name

    rows = engine_descriptions()
    if getattr(args, "name", None):
        try:
            name = resolve_engine_name(args.name)
        except KeyError:
            valid = ", ".join(sorted(r["name"] for r in rows))
            print(
                f"imuscope engines: unknown engine {args.name!r}; valid: {valid}", file=sys.stderr
            )
            return 2
        row = next(r for r in rows if r["name"] == name)
        if getattr(args, "json", False):
            print(json.dumps(row))
            return 0
        print(_parameter_table(row))
        return 0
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


def _parameter_table(row: dict) -> str:
    from imuscope.core.fusion import ENGINES

    lines = [f"{row['name']}: {row['description']}"]
    parameters = ENGINES[row["name"]].parameters
    if not parameters:
        lines.append("  no parameters to set")
        return "\n".join(lines)
    width = max(len(p.name) for p in parameters)
    defaults = [f"{p.value_text(p.default)}{' ' + p.unit if p.unit else ''}" for p in parameters]
    default_width = max(len("default"), *(len(text) for text in defaults))
    ranges = [p.range_text() for p in parameters]
    range_width = max(len("range"), *(len(text) for text in ranges))
    lines.append(
        f"  {'parameter':<{width}}  {'default':<{default_width}}  {'range':<{range_width}}  meaning"
    )
    for p, default, allowed in zip(parameters, defaults, ranges):
        lines.append(
            f"  {p.name:<{width}}  {default:<{default_width}}  {allowed:<{range_width}}  {p.description}"
        )
    example = parameters[0]
    lines.append(
        f"set them as --engine {row['name']}:{example.name}={example.value_text(example.default)}[,NAME=VALUE…]"
    )
    return "\n".join(lines)
