"""core._motionkernel: the pipeline's motion step in one compiled pass gives the numpy path's
numbers bit for bit, streamed or batch, with or without zero-velocity updates."""

from __future__ import annotations

import json

import numpy as np
import pytest

import core.motion_kernel
from core.pipeline import LivePipeline, process_block
from core.results import Results
from core.simulator import simulate
from tests.test_gait import need

FIELDS = ("time_s", "quat", "lin_acc_mps2", "vel_mps", "pos_m", "stationary")


@pytest.fixture(scope="module")
def walk_with_a_silence():
    block = simulate("walk", duration_s=45, seed=11)
    return block.take(np.flatnonzero((block.time_s < 20.0) | (block.time_s > 21.5)))


def test_the_kernel_is_built():
    assert core.motion_kernel.kernel_available(), "core._motionkernel is not built: `pip install -e .` builds it (it needs a C compiler)"


def both_ways(monkeypatch, run):
    compiled = run()
    with monkeypatch.context() as patch:
        patch.setattr(core.motion_kernel, "_motionkernel", None)
        reference = run()
    return compiled, reference


def assert_identical(compiled: Results, reference: Results, what: str):
    assert len(compiled) == len(reference), what
    for name in FIELDS:
        assert np.array_equal(getattr(compiled, name), getattr(reference, name)), f"{what}: {name}"


@pytest.mark.parametrize("engine", ["seed", "seed-compass", "vqf", "tuned", "fusion"])
@pytest.mark.parametrize("zupt", [True, False])
def test_streamed_motion_is_the_numpy_motion_bit_for_bit(monkeypatch, walk_with_a_silence, engine, zupt):
    block = walk_with_a_silence

    def run():
        live = LivePipeline(engine, zupt=zupt)
        parts = [live.process(block[start:start + 611]) for start in range(0, len(block), 611)]
        return Results.concat(parts + [live.flush()])

    assert_identical(*both_ways(monkeypatch, run), f"{engine} zupt={zupt}")


@pytest.mark.parametrize("engine, offline", [("seed", False), ("vqf", False), ("fusion", False), ("smooth", True),
                                             ("vqf-offline", True), ("vqf", True)])
def test_batch_motion_is_the_numpy_motion_bit_for_bit(monkeypatch, walk_with_a_silence, engine, offline):
    compiled, reference = both_ways(monkeypatch, lambda: process_block(walk_with_a_silence, engine=engine, offline=offline))
    assert_identical(compiled, reference, engine)
    assert reference.stationary.any() and (~reference.stationary).any()  # the detector had work to do
    compiled, reference = both_ways(monkeypatch, lambda: process_block(walk_with_a_silence, engine=engine,
                                                                       offline=offline, zupt=False))
    assert_identical(compiled, reference, f"{engine} without ZUPT")


def test_a_walk_with_repeated_timestamps_too(monkeypatch):
    from core.logs import open_log

    block = open_log(need("xio-gait/short_walk.csv")).read_all()
    assert (np.diff(block.time_s) == 0).any()  # x-io's log repeats timestamps: Δt = 0 rows
    for offline in (False, True):
        compiled, reference = both_ways(monkeypatch, lambda: process_block(block, engine="vqf", offline=offline))
        assert_identical(compiled, reference, f"x-io walk, offline={offline}")


def test_the_state_carries_across_a_resume(walk_with_a_silence):
    block = walk_with_a_silence
    whole = LivePipeline("vqf")
    expected = Results.concat([whole.process(block), whole.flush()])
    first = LivePipeline("vqf")
    parts = [first.process(block[:5000])]
    resumed = LivePipeline("vqf")
    resumed.set_state(json.loads(json.dumps(first.get_state())))
    parts += [resumed.process(block[5000:]), resumed.flush()]
    np.testing.assert_allclose(Results.concat(parts).pos_m, expected.pos_m, atol=1e-9)


def test_bad_arrays_are_named():
    from core import _motionkernel

    n = 10
    with pytest.raises(ValueError, match="acc_g"):
        _motionkernel.causal_motion(None, np.zeros((n, 3)), np.zeros((n, 2)), np.zeros((n, 3)), np.zeros(n), True,
                                    np.zeros(5), np.zeros(15), np.empty((n, 3)), np.empty(n, bool),
                                    np.empty((n, 3)), np.empty((n, 3)))
