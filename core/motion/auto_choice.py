"""The ``auto`` default for a recorded log: which engine runs when nobody names one, and what
it chose, in words.

With no ``--engine`` (the window's engine "default") and no ``--zupt-preset`` (the window's
"Automatic" detector), a recorded log processed offline with zero-velocity updates runs the INS
engine (``imuscope.core.fusion.registry.DEFAULT_DEAD_RECKONING``) with its ``auto`` detector
(``imuscope.core.ins.auto``): the log is classified and, for a foot-mounted walk, the INS runs with the
detector chosen for it; where the INS does not apply (a hand-held log, a rigid or vehicle log
with no rest, a still or too short one) the engine hands over the attitude of the ``smooth``
engine and the pipeline integrates it as the default did before.

What is asked explicitly wins:

- an ``--engine`` (or the window's engine box set to an engine) runs that engine;
- a literature detector (``shoe``, ``ared``, ``amvd``, ``mbgtd``) exists in the INS only: the INS
  runs with it;
- a threshold preset (``hand``, ``foot``) keeps the attitude pipeline with that detector, exactly
  as before ``auto`` was the default (``--engine ins --zupt-preset foot`` runs the INS with it);
- ``--no-zupt`` or a causal run (``--causal``, the live view) keeps the attitude engines: the
  INS is a smoother over the whole log, and without zero-velocity updates nothing bounds it.

The CLI (``imuscope process``, ``imuscope report``) and the window call the same function, so a
log gives the same trajectory in both.
"""

from __future__ import annotations

AUTO = "auto"


def detector_name(detector: str | None) -> str:
    """ "auto" for no detector named; else the preset's name of a detector spec ("foot" of
    "foot:window_s=0.1")."""
    if not detector:
        return AUTO
    return str(detector).partition(":")[0].strip() or AUTO


def runs_dead_reckoning(
    engine: str | None, detector: str | None, zupt: bool = True, offline: bool = True
) -> bool:
    """True when a log processed with these choices runs the INS by default (module docstring):
    no engine named (None or "default"), offline, ZUPT on, and the detector ``auto`` or one of
    the INS's own."""
    from imuscope.core.motion.zupt import ZUPT_PRESETS

    if engine not in (None, "", "default"):
        return False
    return bool(offline and zupt) and detector_name(detector) not in ZUPT_PRESETS


def log_engine_spec(
    engine: str | None, detector: str | None, zupt: bool = True, offline: bool = True
) -> str | None:
    """The engine spec to run on a recorded log: ``engine`` itself when named, the INS when the
    ``auto`` default applies (:func:`runs_dead_reckoning`), else None (the registry's default for
    ``offline``: ``smooth`` offline, ``tuned`` causal)."""
    from imuscope.core.fusion.registry import DEFAULT_DEAD_RECKONING

    if engine not in (None, "", "default"):
        return engine
    return DEFAULT_DEAD_RECKONING if runs_dead_reckoning(engine, detector, zupt, offline) else None


def mounting_of(engine) -> dict | None:
    """What an engine that chooses its detector itself (the INS) chose for the log it ran:
    ``{"mounting": {"kind", "reason", "detector", "fallback"}, "runs": [...], "warnings": [...]}``
    (``InsEngine.choice_summary``), or None for any other engine or before it ran."""
    summary = getattr(engine, "choice_summary", None)
    if not callable(summary) or not getattr(engine, "choices", True):
        return None
    return summary()


def describe_mounting(choice: dict | None) -> str:
    """One sentence for the banner and the report: what the log was taken for, why, and what
    runs on it ('' without a choice)."""
    if not choice:
        return ""
    mounting = choice.get("mounting") or {}
    kind, reason = mounting.get("kind") or "not classified", mounting.get("reason") or ""
    if mounting.get("fallback"):
        runs = "the INS does not apply, so the smooth engine's attitude and the zero-velocity pipeline's position"
    elif kind == "as asked":
        runs = f"the INS with the {mounting.get('detector')} detector asked for"
    else:
        runs = f"the INS with the {mounting.get('detector')} detector"
    label = KIND_WORDS.get(kind, kind)
    return f"{label}" + (f" ({reason})" if reason else "") + f": {runs}."


KIND_WORDS = {
    "foot-mounted walk": "a foot-mounted walk",
    "still": "still",
    "hand-held with rests": "hand-held with rests",
    "rigid/vehicle, no rests": "rigid or on a vehicle, with no rest",
    "too short": "too short to classify",
    "as asked": "the detector named",
}
"""The classifier's kinds (imuscope.core.ins.auto) as the banner and the report say them."""
