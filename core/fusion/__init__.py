"""Orientation engines: one interface (``Engine``), many implementations, one registry.

    from core.fusion import get_engine, ENGINES
    engine = get_engine("vqf", profile=None)          # or a spec: get_engine("vqf:tauMag=15")
    out = engine.process(block)        # EngineOutput: quat (N, 4) sensor→ENU w-first, diagnostics
"""

from core.fusion.base import Engine, EngineOutput
from core.fusion.registry import (DEFAULT_OFFLINE, DEFAULT_ONLINE, ENGINES, engine_descriptions, engine_spec,
                                  get_engine, parse_engine_spec, resolve_engine_name)

__all__ = ["DEFAULT_OFFLINE", "DEFAULT_ONLINE", "ENGINES", "Engine", "EngineOutput", "engine_descriptions",
           "engine_spec", "get_engine", "parse_engine_spec", "resolve_engine_name"]
