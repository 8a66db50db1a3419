"""The engine registry: names ``--engine`` accepts, one-line descriptions, construction."""

from __future__ import annotations

from imuscope.core.fusion.base import Engine
from imuscope.core.fusion.imufusion_engine import ImufusionEngine
from imuscope.core.fusion.imuscope_engines import SmoothEngine, TunedEngine
from imuscope.core.params import (
    SPEC_SEPARATOR,
    parse_settings,
    settings_of,
    spec_text,
    split_spec,
    sweep_combinations,
    usable_values,
)
from imuscope.core.fusion.seed import SeedCompassEngine, SeedEngine
from imuscope.core.fusion.vqf_engines import OfflineVqfEngine, VqfEngine
from imuscope.core.ins.engine import InsEngine

ENGINES: dict[str, type[Engine]] = {
    cls.name: cls
    for cls in (
        TunedEngine,
        SmoothEngine,
        VqfEngine,
        OfflineVqfEngine,
        ImufusionEngine,
        SeedEngine,
        SeedCompassEngine,
        InsEngine,
    )
}
"""name → engine class. Causal engines run live; the others need the whole recording."""

DEFAULT_ONLINE = "tuned"
DEFAULT_OFFLINE = "smooth"
DEFAULT_DEAD_RECKONING = "ins"
"""The engine for a recorded log's trajectory (``imuscope process LOG`` run offline with no
``--engine``): the INS with its ``auto`` detector; DEFAULT_OFFLINE stays the attitude smoother
(``score --offline``, the window's attitude)."""
ALIASES = {
    "default": DEFAULT_ONLINE,
    "default-offline": DEFAULT_OFFLINE,
    "imufusion": "fusion",
    "offline": DEFAULT_OFFLINE,
}


def resolve_engine_name(name: str | None, offline: bool = False) -> str:
    """Engine name after defaults and aliases; ``offline`` picks the smoother for default/None."""
    if name is None or name == "default":
        return DEFAULT_OFFLINE if offline else DEFAULT_ONLINE
    name = ALIASES.get(name, name)
    if name not in ENGINES:
        raise KeyError(name)
    return name


def parse_engine_spec(spec: str | None, offline: bool = False) -> tuple[str, dict]:
    """(engine name, parameter values) of a spec such as ``"vqf:tauMag=15,tauAcc=2"``
    (imuscope.core.params); "default" resolves as in :func:`resolve_engine_name`. An unknown
    engine, an unknown parameter or a value out of range → ValueError saying which."""
    name, settings = split_spec(spec) if spec is not None else (None, "")
    try:
        resolved = resolve_engine_name(name, offline)
    except KeyError:
        valid = ", ".join(sorted(ENGINES))
        raise ValueError(f"unknown engine {name!r}; valid: {valid}") from None
    return resolved, parse_settings(ENGINES[resolved].parameters, settings, f"engine {resolved!r}")


def engine_spec(name: str, values: dict | None = None) -> str:
    """The canonical spec of engine ``name`` with ``values``: the changed ones only, in the order
    the engine declares them ("vqf" when nothing differs from the defaults)."""
    return spec_text(name, ENGINES[name].parameters, values or {})


def split_spec_list(text: str) -> list[str]:
    """``"tuned,vqf:tauMag=15,tauAcc=2,fusion"`` → ["tuned", "vqf:tauMag=15,tauAcc=2", "fusion"]: a
    comma starts a new engine unless what follows it sets a parameter (engine names hold no "=")."""
    specs: list[str] = []
    for piece in (part.strip() for part in text.split(",")):
        if not piece:
            continue
        if "=" in piece and SPEC_SEPARATOR not in piece and specs:
            specs[-1] += "," + piece
        else:
            specs.append(piece)
    return specs


def sweep_specs(specs: list[str], sweeps: list[str], offline: bool = False) -> list[str]:
    """Every engine of ``specs`` with every combination of the ``sweeps`` ("tauMag=5,10,20" each;
    a sweep's value replaces the spec's own), as canonical specs, each once, in order."""
    out: list[str] = []
    for spec in specs:
        name, values = parse_engine_spec(spec, offline)
        for combo in sweep_combinations(values, sweeps):
            _, checked = parse_engine_spec(f"{name}{SPEC_SEPARATOR}{settings_of(combo)}", offline)
            canonical = engine_spec(name, checked)
            if canonical not in out:
                out.append(canonical)
    return out


def usable_engine_values(name: str, params_by_engine: dict | None) -> dict:
    """The values ``params_by_engine`` (engine name → {parameter: value}, e.g. from settings or a
    setup file) holds for engine ``name`` that still fit its parameters ({} for none)."""
    return usable_values(ENGINES[name].parameters, (params_by_engine or {}).get(name) or {})


def get_engine(
    spec: str | None = "default", profile=None, offline: bool = False, **params
) -> Engine:
    """A new engine from a name or a spec (see ``ENGINES``, :func:`parse_engine_spec`); ``params``
    (the program's own, e.g. ``sample_interval_s``) come on top. Bad spec → ValueError."""
    name, values = parse_engine_spec(spec, offline)
    return ENGINES[name](profile=profile, **values, **params)


def engine_descriptions() -> list[dict]:
    """[{name, description, causal, default, parameters}] for ``imuscope engines``."""
    rows = []
    for name, cls in ENGINES.items():
        default = (
            "online" if name == DEFAULT_ONLINE else "offline" if name == DEFAULT_OFFLINE else None
        )
        parameters = [
            {
                "name": p.name,
                "default": p.default,
                "unit": p.unit,
                "minimum": p.minimum,
                "maximum": p.maximum,
                "description": p.description,
            }
            for p in cls.parameters
        ]
        rows.append(
            {
                "name": name,
                "description": cls.description,
                "causal": cls.causal,
                "default": default,
                "parameters": parameters,
            }
        )
    return rows
