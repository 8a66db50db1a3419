"""The engine registry: names ``--engine`` accepts, one-line descriptions, construction."""

from __future__ import annotations

from core.fusion.base import Engine
from core.fusion.imufusion_engine import ImufusionEngine
from core.fusion.imuscope_engines import SmoothEngine, TunedEngine
from core.fusion.seed import SeedCompassEngine, SeedEngine
from core.fusion.vqf_engines import OfflineVqfEngine, VqfEngine

ENGINES: dict[str, type[Engine]] = {
    cls.name: cls
    for cls in (TunedEngine, SmoothEngine, VqfEngine, OfflineVqfEngine, ImufusionEngine, SeedEngine, SeedCompassEngine)
}
"""name → engine class. Causal engines run live; the others need the whole recording."""

DEFAULT_ONLINE = "tuned"
DEFAULT_OFFLINE = "smooth"
ALIASES = {"default": DEFAULT_ONLINE, "default-offline": DEFAULT_OFFLINE, "imufusion": "fusion", "offline": DEFAULT_OFFLINE}


def resolve_engine_name(name: str | None, offline: bool = False) -> str:
    """Engine name after defaults and aliases; ``offline`` picks the smoother for default/None."""
    if name is None or name == "default":
        return DEFAULT_OFFLINE if offline else DEFAULT_ONLINE
    name = ALIASES.get(name, name)
    if name not in ENGINES:
        raise KeyError(name)
    return name


def get_engine(name: str | None = "default", profile=None, offline: bool = False, **params) -> Engine:
    """A new engine by name (see ``ENGINES``). Unknown name → ValueError listing the valid ones."""
    try:
        resolved = resolve_engine_name(name, offline)
    except KeyError:
        valid = ", ".join(sorted(ENGINES))
        raise ValueError(f"unknown engine {name!r}; valid: {valid}") from None
    return ENGINES[resolved](profile=profile, **params)


def engine_descriptions() -> list[dict]:
    """[{name, description, causal, default}] for ``imuscope engines``."""
    rows = []
    for name, cls in ENGINES.items():
        default = "online" if name == DEFAULT_ONLINE else "offline" if name == DEFAULT_OFFLINE else None
        rows.append({"name": name, "description": cls.description, "causal": cls.causal, "default": default})
    return rows
