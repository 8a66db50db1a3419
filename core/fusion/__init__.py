"""Orientation engines: one interface (``Engine``), many implementations, one registry.

from imuscope.core.fusion import get_engine, ENGINES
engine = get_engine("vqf", profile=None)          # or a spec: get_engine("vqf:tauMag=15")
out = engine.process(block)        # EngineOutput: quat (N, 4) sensor→ENU w-first, diagnostics
"""

from imuscope.core.fusion.base import Engine, EngineOutput

# The registry's names load on first use (PEP 562): the registry imports the INS engine, which
# imports imuscope.core.fusion.base, so importing imuscope.core.ins.engine first must not pull in the registry.
_REGISTRY_NAMES = (
    "DEFAULT_OFFLINE",
    "DEFAULT_ONLINE",
    "ENGINES",
    "engine_descriptions",
    "engine_spec",
    "get_engine",
    "parse_engine_spec",
    "resolve_engine_name",
)

__all__ = ["Engine", "EngineOutput", *_REGISTRY_NAMES]


def __getattr__(name: str):
    if name in _REGISTRY_NAMES:
        from imuscope.core.fusion import registry

        return getattr(registry, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
