"""The status line's texts and the frame statistics (fps, sample-to-screen delay).

Pure functions of what is on screen (no widgets), so the window sets its labels from them and a
test reads them without a window.
"""

from __future__ import annotations

import collections
import time

from imuscope.core.session import backend


def zupt_text(zupt: bool, preset: str) -> str:
    """Status-bar suffix: nothing for the default (ZUPT on, the automatic detector)."""
    if not zupt:
        return ", no ZUPT"
    return "" if preset == "auto" else f", ZUPT {preset}"


def calibration_text(loaded) -> str:
    """The status line's "calibration: …" of a replay: what processing applies from the log's
    profile, and what the device had already corrected on the host while recording."""
    applied = backend.describe_profile(loaded.profile)
    recorded = backend.describe_host_calibration(loaded.header)
    parts = ([f"{applied} applied"] if applied else []) + (
        [f"{recorded} corrected while recording"] if recorded else []
    )
    return "; ".join(parts) or "none in the log"


class FrameStats:
    """Frame times and sample-to-screen delays, for the status bar and the benchmark."""

    def __init__(self):
        self.frame_times = collections.deque(maxlen=600)  # host monotonic s of each swapped frame
        self.delays_s = collections.deque(maxlen=600)
        self.first_frame_at: float | None = None
        self.frames = 0

    def frame(self, now: float) -> None:
        self.frames += 1
        self.frame_times.append(now)
        if self.first_frame_at is None:
            self.first_frame_at = now

    def fps(self, over_s: float = 2.0, now: float | None = None) -> float:
        """3D frames drawn per second over the last ``over_s`` seconds up to now (0 when idle:
        the view only redraws when something changed)."""
        now = time.monotonic() if now is None else now
        recent = [t for t in self.frame_times if t >= now - over_s]
        if len(recent) < 2:
            return 0.0
        return (len(recent) - 1) / max(now - recent[0], 1e-9)


def source_texts(session) -> tuple[str, str, str]:
    """(device, rate, counters) texts of the status line for what is on screen."""
    live, loaded = session.live, session.loaded
    if session.mode == "live" and live is not None:
        info, counters = live.device.info, live.device.counters
        return (
            f"{info.name} · serial {info.serial or '?'}",
            f"{live.update_rate():.0f} / {live.nominal_rate_hz:.0f} Hz",
            f"lost {counters.lost_samples} · late {counters.late_packets} · bad {counters.bad_packets}",
        )
    if session.mode == "replay" and loaded is not None:
        header = loaded.header
        engine = backend.engine_in_use(loaded.engine, offline=True)
        mounting = (getattr(loaded, "mounting", None) or {}).get("mounting") or {}
        if mounting:  # what the automatic detector made of the log
            ran = "smooth, " if mounting.get("fallback") else ""
            engine = f"{engine} ({ran}auto: {mounting.get('kind')})"
        return (
            f"replay: {loaded.path.name} · {header.get('device', 'unknown device')} · serial {header.get('serial', '?')}",
            f"{len(loaded.block):,} samples",
            f"engine {engine}{zupt_text(loaded.zupt, loaded.zupt_preset)} · calibration: {calibration_text(loaded)}",
        )
    return "no device", "", ""


def pipeline_text(session, compared_spec: str | None) -> str:
    """The status line's "fusion: …" (live and idle; a replay's label names its own engine).
    ``compared_spec``: the live compared engine's spec, or None."""
    settings = session.settings
    if not backend.pipeline_available():
        return "fusion: stand-in (tilt+heading, no position)"
    runs_live = (
        settings.engine.partition(":")[0] == "ins" and settings.zupt
    )  # causally: imuscope.core.ins.live
    if session.mode == "live" and not backend.engine_is_causal(settings.engine) and not runs_live:
        live = session.engine_spec(offline=False)
        return (
            f"fusion: {settings.engine} needs the whole log; live uses "
            f"{backend.engine_in_use('default' if not backend.engine_is_causal(live) else live, offline=False)}"
        )
    if session.mode == "replay":
        return ""
    engine = backend.engine_in_use(session.engine_spec(offline=False), offline=False)
    if engine.partition(":")[0] == "ins":
        engine += " (causal" + (f", automatic: {session.live_kind})" if session.live_kind else ")")
    text = f"fusion: {engine}{zupt_text(settings.zupt, session.zupt_spec())}"
    return text + (f" · compare: {compared_spec}" if compared_spec else "")
