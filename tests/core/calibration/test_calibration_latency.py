"""Compass latency on simulated pure rotations with known compass delays."""

from __future__ import annotations

import numpy as np
import pytest

from imuscope.core.calibration.latency import estimate_latency
from imuscope.core.simulator import ErrorModel, simulate


@pytest.mark.parametrize("delay_ms", [0, 8, 12, 16, 28])
def test_latency_recovered_within_one_sample(delay_ms):
    block = simulate(
        "rotate",
        20.0,
        seed=delay_ms,
        sample_interval_ms=4.0,
        errors=ErrorModel(compass_delay_ms=delay_ms),
    )  # default hard/soft iron, noise, dropouts
    result = estimate_latency(block)
    assert result.accepted, result.reason
    assert abs(result.latency_samples - delay_ms / 4.0) <= 1.0
    assert abs(result.crosscheck_samples - delay_ms / 4.0) <= 1.0
    assert result.latency_ms == pytest.approx(result.latency_samples * 4.0, rel=1e-3)
    lags = [lag for lag, _ in result.residual_by_lag]
    assert lags == list(range(41))
    residual = np.array([r for _, r in result.residual_by_lag])
    assert residual[-1] > 3 * residual.min()  # a clear minimum, not a flat curve


def test_still_capture_is_refused():
    result = estimate_latency(simulate("rest", 10.0, seed=1))
    assert not result.accepted and "hardly turned" in result.reason
