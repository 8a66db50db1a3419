"""Advice a live device's newest data gives, in the banner: the foot-mounted detector, a compass to calibrate.

Each is given once per connection at most, looked at every ``LIVE_ADVICE_EVERY_S``, and gives way
to a warning or an error already in view. Owned by the live view (``live_view.LivePart.advice``).
"""

from __future__ import annotations

import time

import numpy as np

from imuscope.core.session import backend

LIVE_ADVICE_WINDOW_S = 30.0  # live, the foot-preset advice looks at this much of the newest data
COMPASS_ADVICE_WINDOW_S = 10.0  # live, the compass advice looks at this much of the newest data …
COMPASS_ADVICE_SPREAD = 0.015  # … and speaks when |B| varies more than this (sd / mean) …
COMPASS_ADVICE_TURN_DEG = 180.0  # … while the board turned at least this much (simulated: 0.2 % calibrated, 1.8–4.8 % not)
LIVE_ADVICE_EVERY_S = 5.0  # … this often, until it has been given once for the device


def offer_foot_preset(banner, why: str, use) -> None:
    """The banner that offers the foot-mounted detector, with a button (``use()``) that switches to it."""
    banner.show_message(
        f"{why}. Zero-velocity updates need the foot-mounted detector for it.",
        "info",
        topic="zupt-advice",
        action=("Use foot-mounted ZUPT", use),
    )


class LiveAdvice:
    """The live advice for one session: when each is next due, and the buttons it offers."""

    def __init__(self, session, use_foot_preset):
        """``use_foot_preset()``: the foot advice's button (switch the detector to the foot preset)."""
        self.session = session
        self._use_foot_preset = use_foot_preset
        self.compass_wizard = (
            None  # a callable opening the compass wizard (the compass advice's button)
        )
        self._zupt_due_s: float | None = (
            None  # monotonic s of the next foot-preset check (None: given)
        )
        self._compass_due_s: float | None = None

    def restart(self) -> None:
        """A new connection: each advice may be given again, the first check in LIVE_ADVICE_EVERY_S."""
        self._zupt_due_s = time.monotonic() + LIVE_ADVICE_EVERY_S
        self._compass_due_s = time.monotonic() + LIVE_ADVICE_EVERY_S

    def check(self) -> None:
        """The status timer's look at the newest data (while live)."""
        self._check_zupt()
        self._check_compass()

    def _check_zupt(self) -> None:
        """Offer the foot preset (once per device) when the newest data is a foot-mounted walk
        whose stances the detector in use misses."""
        settings, banner, live = self.session.settings, self.session.banner, self.session.live
        due = self._zupt_due_s
        # the automatic detector finds a walk itself (imuscope.app.gui.live_auto): the advice is the hand detector's
        if (
            due is None
            or time.monotonic() < due
            or not settings.zupt
            or settings.zupt_preset in ("foot", "auto")
        ):
            return
        self._zupt_due_s = time.monotonic() + LIVE_ADVICE_EVERY_S
        if banner.isVisible() and banner.kind != "info":
            return  # a warning or an error stays in view
        advice = backend.foot_preset_advice(
            live.ring.latest(LIVE_ADVICE_WINDOW_S), live.attach.profile_header
        )
        if advice:
            self._zupt_due_s = None
            offer_foot_preset(
                banner,
                f"{live.device.info.name}: {advice} over the last {LIVE_ADVICE_WINDOW_S:g} s",
                self._use_foot_preset,
            )

    def _check_compass(self) -> None:
        """When the device has no compass calibration and the field strength changes as the
        board turns (hard and soft iron do that; a calibrated compass reads the same |B| in every
        orientation), say so once per connection, with a button to the compass wizard."""
        session, live = self.session, self.session.live
        due = self._compass_due_s
        header = live.attach.profile_header or {}
        if header.get("compass") or "compass correction" in header.get("applied_on_device", ()):
            session.banner.retract("compass-advice")  # calibrated meanwhile
            return
        if due is None or time.monotonic() < due:
            return
        self._compass_due_s = time.monotonic() + LIVE_ADVICE_EVERY_S
        buffer = session.plot_buffer
        time_s = buffer.time()
        window_s = min(
            COMPASS_ADVICE_WINDOW_S, 0.9 * session.settings.plot_window_s
        )  # what the plot buffer holds
        busy = (
            session.banner.isVisible() and session.banner.topic != "live-mounting"
        )  # news (imuscope.app.gui.live_auto) gives way
        if busy or not len(time_s) or time_s[-1] - time_s[0] < window_s:
            return  # another message stays in view; or too little data yet
        recent = time_s >= time_s[-1] - window_s
        strength = buffer.column("mag_norm_gauss")[recent]
        strength = strength[np.isfinite(strength)]
        rates = np.column_stack([buffer.column(f"gyro_dps_{axis}")[recent] for axis in "xyz"])
        turned_deg = float(np.nansum(np.linalg.norm(rates, axis=1) * np.gradient(time_s[recent])))
        if len(strength) < 10 or turned_deg < COMPASS_ADVICE_TURN_DEG:
            return  # no compass, or the board has not turned enough to tell
        spread = float(np.std(strength) / np.mean(strength))
        if spread > COMPASS_ADVICE_SPREAD:
            self._compass_due_s = None
            session.banner.show_message(
                f"{live.device.info.name}: the field strength changes by ±{100 * spread:.1f} % as the board "
                "turns, and the compass has no calibration (hard and soft iron do this), so heading will be off. "
                "Calibrate it once for this device.",
                "info",
                topic="compass-advice",
                action=(
                    "Calibrate the compass",
                    lambda: self.compass_wizard and self.compass_wizard(),
                ),
            )
