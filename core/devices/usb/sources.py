"""Sample sources for the fake 1056: callables ``next_samples(n) -> SampleBlock``.

The fake takes only the values from a source (its timestamps come from its own ms counter), so
any stream at 4 ms will do: the simulator, a decoded log, synthetic arrays.
"""

from __future__ import annotations

from imuscope.core.errors import DeviceError
from imuscope.core.samples import SampleBlock


class SimulatorSource:
    """Serves a :class:`imuscope.core.simulator.Simulator` sample by sample, optionally up to duration_s.

    Samples are generated ``chunk_samples`` at a time (the simulator's cost is per call, and the
    fake asks for 2 samples per 8 ms packet).
    """

    def __init__(self, simulator, duration_s: float | None = None, chunk_samples: int = 250):
        if abs(float(simulator.sample_interval_ms) - 4.0) > 1e-9:
            raise DeviceError(
                f"the USB-level simulator runs at the 1056's 4 ms; got interval_ms={simulator.sample_interval_ms:g}"
            )
        self.simulator = simulator
        self.next_index = 0
        self.chunk_samples = int(chunk_samples)
        self._buffer = SampleBlock.empty()
        self._buffer_start = 0
        self.stop_index = (
            None if duration_s is None else simulator.sample_range(0.0, duration_s + 1e-9)[1]
        )

    @classmethod
    def from_scenario(
        cls, scenario: str = "figure8", seed: int = 0, errors=None, duration_s: float | None = None
    ):
        from imuscope.core.simulator import Simulator

        return cls(Simulator(scenario, seed, 4.0, errors), duration_s)

    @property
    def exhausted(self) -> bool:
        return self.stop_index is not None and self.next_index >= self.stop_index

    def __call__(self, n: int) -> SampleBlock:
        k0 = self.next_index
        k1 = k0 + int(n)
        if self.stop_index is not None:
            k1 = min(k1, self.stop_index)
        if k1 <= k0:
            return SampleBlock.empty()
        buffer_stop = self._buffer_start + len(self._buffer)
        if k1 > buffer_stop or k0 < self._buffer_start:
            stop = max(k1, k0 + self.chunk_samples)
            if self.stop_index is not None:
                stop = min(stop, self.stop_index)
            self._buffer, self._buffer_start = self.simulator.generate_samples(k0, stop), k0
        self.next_index = k1
        return self._buffer.take(slice(k0 - self._buffer_start, k1 - self._buffer_start))
