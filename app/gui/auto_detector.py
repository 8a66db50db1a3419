"""The automatic detector in the window: what it chose for the log on screen, said in the banner.

With the ZUPT menu on "Automatic detector" (the default) a loaded log is classified
(``imuscope.core.ins.auto``: foot-mounted walk, hand-held with rests, rigid/vehicle, still) and runs the
INS or the attitude pipeline accordingly (``imuscope.core.motion.auto_choice``), as ``imuscope process`` does
with no flags. The banner says what the log was taken for, why, and what runs; the classifier's
warnings (a log too short to classify, no rest anywhere) make it a warning.
"""

from __future__ import annotations

from imuscope.core.motion.auto_choice import describe_mounting

TOPIC = "mounting"


def mounting_message(name: str, mounting: dict | None) -> tuple[str, str] | None:
    """(text, kind) of the banner for the log ``name`` and the choice ``mounting``
    (``LoadedLog.mounting``), or None when nothing was chosen automatically."""
    if not mounting:
        return None
    text = f"{name}: automatic detector — {describe_mounting(mounting)}"
    warnings = list(mounting.get("warnings") or [])
    if warnings:
        text += " " + " ".join(f"Warning: {w}." for w in warnings)
    return text, "warning" if warnings else "info"


def say_mounting(banner, name: str, mounting: dict | None) -> None:
    """Show the choice in ``banner`` (imuscope.app.gui.banner.Banner), unless another message of
    its own is showing (an error, an advice with a button); take it back when there is none."""
    message = mounting_message(name, mounting)
    if message is None:
        banner.retract(TOPIC)
        return
    if (
        banner.isVisible()
        and banner.topic not in ("", TOPIC)
        or banner.isVisible()
        and banner.kind == "error"
    ):
        return
    banner.show_message(*message, topic=TOPIC)
