"""The simulated 1056 as a device: ``sim://?scenario=mixed&seed=0&interval_ms=4&realtime=1``.

Query parameters: scenario, seed, interval_ms (sample interval), realtime (pace as a live device;
default on for the app, off for recording), duration_s (end of stream; default endless), errors
(``ideal`` for a perfect sensor), block_ms (size of the blocks handed out), usb (1: run through
the packet encoder → fake USB backend → the real driver).

Timestamps go through the same 16-bit counter timeline as the real device, so a long run
exercises the wrap. Gyro zeroing, gyro offsets and the compass correction are applied host-side
by the same code as the USB driver's, so the simulator takes a profile, a "Zero gyro" and a
calibration wizard's result exactly like an attached 1056.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from imuscope.core.devices.base import HOST_SIDE_1056, Device
from imuscope.core.devices.interval import validate_interval_ms
from imuscope.core.devices.registry import query_flag
from imuscope.core.devices.host_corrections import HostCorrections
from imuscope.core.samples import SampleBlock
from imuscope.core.simulator import SCENARIOS, ErrorModel, Simulator
from imuscope.core.timebase import CounterTimeline, wrap_counter_ms

SIM_SERIAL = "SIM-1056"


def list_sim_devices() -> list[tuple[str, str]]:
    return [
        (f"sim://?scenario={name}", f"simulated 1056 — {name}: {about}")
        for name, (_, about) in SCENARIOS.items()
    ]


def open_sim_url(url: str, query: dict, target: str) -> Device:
    errors = ErrorModel.ideal() if query.get("errors") == "ideal" else ErrorModel()
    options = dict(
        scenario=query.get("scenario", "mixed"),
        seed=int(query.get("seed", 0)),
        sample_interval_ms=float(query.get("interval_ms", 4.0)),
        errors=errors,
    )
    realtime = query_flag(query, "realtime", default=False)
    duration = float(query["duration_s"]) if "duration_s" in query else None
    block_ms = float(query.get("block_ms", 20.0))
    if query_flag(query, "usb"):
        from imuscope.core.devices.usb import open_sim_via_usb

        return open_sim_via_usb(
            url,
            Simulator(**options),
            realtime=realtime,
            duration_s=duration,
            raw_path=query.get("raw"),
        )
    return SimDevice(
        url, Simulator(**options), realtime=realtime, duration_s=duration, block_ms=block_ms
    )


class SimDevice(Device):
    """Serves a :class:`Simulator`'s samples as a device, as fast as possible or in real time."""

    capabilities = replace(HOST_SIDE_1056, ground_truth=True)

    def __init__(
        self,
        url: str,
        simulator: Simulator,
        realtime: bool = False,
        duration_s: float | None = None,
        block_ms: float = 20.0,
    ):
        super().__init__(url)
        self.simulator = simulator
        self.realtime = realtime
        self.duration_s = duration_s
        self.block_s = max(block_ms, simulator.sample_interval_ms) / 1000.0
        self._next_sample = 0
        self._timeline = CounterTimeline()
        self._start_wall: float | None = None
        self._ahead: SampleBlock | None = None
        self._ahead_start = 0
        self._first_time = simulator.sample_times(0, 1)[0]
        self._pending_scenario: str | None = None
        self.info.serial = SIM_SERIAL
        self.info.firmware = "sim"
        self.info.sample_interval_ms = simulator.sample_interval_ms
        self.info.data_interval_ms = simulator.sample_interval_ms
        self._simulation = {
            "scenario": simulator.scenario,
            "seed": simulator.seed,
            "errors": simulator.errors.as_dict(),
        }
        self.corrections = HostCorrections(
            on_zero_finished=self._zero_finished,
            on_setting=lambda kind, value: self._update_calibration_info(),
        )
        self._update_calibration_info()

    # --- host-side settings, as on the 1056 ----------------------------------------------------
    def zero_gyro(self) -> None:
        self.corrections.request_zero_gyro()

    def set_gyro_offsets(self, offsets_dps) -> None:
        self.corrections.request_gyro_offsets(offsets_dps)

    def set_compass_correction(self, params) -> None:
        self.corrections.request_compass_correction(params)

    def wait_for_settings(self, timeout_s: float = 1.0) -> bool:
        return self.corrections.wait_settled(timeout_s)

    @property
    def scenario(self) -> str:
        return self._pending_scenario or self.simulator.scenario

    def set_scenario(self, scenario: str) -> str:
        """Play ``scenario`` from the next block on (what a wizard asks of a simulator: "put it
        down" is switching to ``rest``); the clock runs on. Returns the scenario it replaces."""
        if scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {scenario!r}; known: {', '.join(SCENARIOS)}")
        previous = self.scenario
        self._pending_scenario = scenario  # taken up by the reader thread, between two blocks
        return previous

    def _switch_scenario(self) -> None:
        from imuscope.core.simulator import build_trajectory

        scenario, self._pending_scenario = self._pending_scenario, None
        self.simulator.scenario = scenario
        self.simulator.trajectory = build_trajectory(scenario)
        self._ahead = None  # samples made ahead belong to the old scenario
        self._simulation["scenario"] = scenario
        self._update_calibration_info()

    def set_data_interval_ms(self, interval_ms: float) -> None:
        """As on the 1056: 4, or 8…1000 ms in steps of 8 (DataIntervalError otherwise); the
        samples stay raw, consumers group them (imuscope.core.devices.interval)."""
        self.info.data_interval_ms = float(validate_interval_ms(interval_ms))

    @property
    def gyro_zero_status(self) -> tuple[str, str]:
        """('idle' | 'zeroing' | 'done' | 'refused', reason)."""
        return self.corrections.zero_status()

    def _zero_finished(self, accepted: bool, message: str) -> None:
        self._update_calibration_info()
        if not accepted:
            self.emit("error", message, self._timeline.now_s)

    def _update_calibration_info(self) -> None:
        # "host": already in the samples (processing does not apply it again); "simulator": truth
        self._publish_calibration(
            {"host": self.corrections.as_dict(), "simulator": self._simulation},
            self._timeline.now_s,
        )

    def _open(self) -> None:
        self._start_wall = time.monotonic()

    def _close(self) -> None:
        pass

    # Generating costs ~3 ms a call whatever its size, so samples are made in chunks of this many
    # seconds and handed out in block_ms pieces as their time comes.
    GENERATE_AHEAD_S = 0.5

    def _read(self, timeout_s: float) -> SampleBlock | None:
        if self.exhausted:
            return None
        interval_s = self.simulator.sample_interval_ms / 1000.0
        k0 = self._next_sample
        k1 = k0 + max(1, int(round(self.block_s / interval_s)))
        if self.duration_s is not None:
            k1 = min(k1, self._last_sample)
            if k1 <= k0:
                self.exhausted = True
                self.emit("end", "simulation finished", self._timeline.now_s)
                return None
        if self.realtime:
            due = self._start_wall + self.simulator.sample_times(k1 - 1, k1)[0]
            wait = due - time.monotonic()
            if wait > timeout_s:
                time.sleep(max(0.0, timeout_s))
                return None
            if wait > 0:
                time.sleep(wait)
        self.corrections.apply_pending()
        if self._pending_scenario is not None:
            self._switch_scenario()
        block = self._take(k0, k1)
        self._next_sample = k1
        # The device clock is the 16-bit counter: rebuild the times from it, as the driver does.
        block.time_s = self._first_time + self._timeline.advance_many(wrap_counter_ms(block.time_s))
        self.counters.packets += int(np.ceil(len(block) / 2))
        self.counters.compass_dropouts += int(np.count_nonzero(~block.mag_valid))
        return self.corrections.apply(block)

    @property
    def _last_sample(self) -> int:
        return self.simulator.sample_range(0.0, self.duration_s + 1e-9)[1]

    def _take(self, k0: int, k1: int) -> SampleBlock:
        """Samples k0..k1 from the chunk made ahead (making the next chunk when needed)."""
        if self._ahead is None or not (
            self._ahead_start <= k0 and k1 <= self._ahead_start + len(self._ahead)
        ):
            ahead = max(
                k1 - k0, int(self.GENERATE_AHEAD_S / (self.simulator.sample_interval_ms / 1000.0))
            )
            stop = k0 + ahead if self.duration_s is None else min(k0 + ahead, self._last_sample)
            self._ahead = self.simulator.generate_samples(k0, max(stop, k1))
            self._ahead_start = k0
        return self._ahead.take(slice(k0 - self._ahead_start, k1 - self._ahead_start))
