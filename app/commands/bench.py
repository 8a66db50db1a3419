"""``imuscope bench [--json] [--seconds S]``: speed of ``process`` per engine, peers in the same run.

The log: S seconds (default one hour) of the simulator's ``mixed`` scenario at 250 Hz (4 ms, the
1056's native rate), generated once; if the simulator is missing, a synthetic 250 Hz block.
For each engine, in samples per CPU second: the engine alone (``engine.process``), the pipeline
around it (gravity removal, integration, zero-velocity updates), and writing the results CSV; next to
bare ``vqf.offlineVQF`` and ``imufusion.Ahrs`` (a plain per-sample loop) on the same arrays.
The pipeline overhead is reported as a share of the engine's own time.

Then each engine that wraps a library against that library called bare on the same samples, in
turns (best of five each), as the ratio engine time / library time (``measure_wrappers``):
``fusion`` against a loop making exactly the imufusion calls the engine needs for its outputs,
``vqf`` against ``vqf.VQF.updateBatch``, ``vqf-offline`` against ``vqf.offlineVQF``.

Then what ``imuscope process`` does, in wall-clock seconds as a user waits for it: the whole
pipeline with the results CSV written on a second core meanwhile (``stream_block`` into a
``ResultsCsvWriter``), against the engine alone timed the same way, in turns. Its overhead is the
pipeline's and the file's together. CPU time cannot show that figure: the writer's thread spends
CPU seconds of its own, on the other core.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time

import numpy as np


def make_log(seconds: float, interval_ms: float = 4.0):
    """A ``seconds``-long 250 Hz SampleBlock (simulator 'mixed', else synthetic motion)."""
    try:
        from imuscope.core.simulator import simulate

        return simulate("mixed", duration_s=seconds, seed=0, sample_interval_ms=interval_ms)
    except Exception:  # pragma: no cover - only without the simulator
        from imuscope.core.samples import SampleBlock

        n = int(seconds * 1000 / interval_ms)
        t = np.arange(n) * interval_ms / 1000
        rng = np.random.default_rng(0)
        gyro = 30 * np.sin(np.outer(t, [0.3, 0.5, 0.7])) + rng.normal(0, 0.1, (n, 3))
        acc = np.tile([0.0, 0.0, 1.0], (n, 1)) + rng.normal(0, 3e-4, (n, 3))
        mag = np.tile([0.2, 0.0, -0.45], (n, 1)) + rng.normal(0, 1e-3, (n, 3))
        return SampleBlock(time_s=t, acc_g=acc, gyro_dps=gyro, mag_gauss=mag)


TURNS = 5  # three were not enough on a noisy day: seed alone read 1.75 M/s in one run, 3.0 M/s timed apart


def _timed(fn, repeats: int = 2):
    """(value, CPU seconds of this process, best of ``repeats``): CPU time, so that other work on
    a shared machine does not count against the engine (all engines here are single-threaded);
    the best of two, so that first-touch page faults of the big arrays do not either."""
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        value = fn()
        best = min(best, time.process_time() - start)
    return value, max(best, 1e-9)


def _wall(fn):
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start


def _streamed_to_csv(block, name: str, folder: str, turn: int):
    """``imuscope process``'s own way: the pipeline streamed into a writer on another thread,
    which also keeps the rows. A new file each turn: replacing the last one would add the
    file system's work of freeing it (~0.1 s for 180 MB here), which is not the pipeline's."""
    from imuscope.core.fusion import ENGINES
    from imuscope.core.motion.pipeline import stream_block
    from imuscope.core.logs.results_csv import ResultsCsvWriter

    with ResultsCsvWriter(os.path.join(folder, f"out{turn}.csv"), keep_rows=len(block)) as writer:
        stream_block(block, writer.put, engine=name, offline=not ENGINES[name].causal)
    return writer.results


WALL_TURNS = (
    9  # wall-clock time on a shared machine: one turn in three or four ran 30–100 % slow here
)


def measure_process_wall(block, name: str, turns: int = WALL_TURNS) -> dict:
    """Wall-clock seconds, best of ``turns`` each, in turns: the engine alone, and the whole of
    ``imuscope process`` (pipeline and results CSV) as it runs it."""
    from imuscope.core.fusion import get_engine

    engine_s = process_s = float("inf")
    with tempfile.TemporaryDirectory() as folder:
        for turn in range(turns):
            engine_s = min(engine_s, _wall(lambda: get_engine(name).process(block))[1])
            process_s = min(
                process_s, _wall(lambda: _streamed_to_csv(block, name, folder, turn))[1]
            )
            os.remove(os.path.join(folder, f"out{turn}.csv"))
    n = len(block)
    return {
        "engine_wall_samples_per_s": n / engine_s,
        "process_wall_samples_per_s": n / process_s,
        "process_wall_overhead_pct": 100.0 * (process_s - engine_s) / engine_s,
    }


def measure(
    block,
    engines=None,
    csv: bool = True,
    peers: bool = True,
    imufusion_seconds: float | None = None,
    progress=None,
) -> dict:
    """Samples/s per engine (alone, with pipeline, with CSV) and of the bare peers.

    progress(text), when given, hears what is being measured as each part starts."""
    from imuscope.core.logs.results_csv import write_results_csv
    from imuscope.core.fusion import ENGINES, get_engine
    from imuscope.core.motion.pipeline import process_block

    say = progress or (lambda text: None)
    n = len(block)
    names = list(engines or ENGINES)
    rows = []
    for number, name in enumerate(names, 1):
        say(f"engine {number} of {len(names)}: {name}")
        sub = block
        if name == "fusion" and imufusion_seconds is not None:
            sub = block.slice_time(
                block.time_s[0], block.time_s[0] + imufusion_seconds
            )  # per-sample loop: slow
        m = len(sub)
        # engine and pipeline measured in turns, best of TURNS each: a slow moment of the shared
        # machine or the first touch of fresh memory then cannot favour either side
        engine_s = pipeline_s = float("inf")
        for _ in range(TURNS):
            engine_s = min(engine_s, _timed(lambda: get_engine(name).process(sub), repeats=1)[1])
            results, seconds = _timed(
                lambda: process_block(sub, engine=name, offline=not ENGINES[name].causal), repeats=1
            )
            pipeline_s = min(pipeline_s, seconds)
        row = {
            "engine": name,
            "samples": m,
            "engine_samples_per_s": m / engine_s,
            "pipeline_samples_per_s": m / pipeline_s,
            "pipeline_overhead_pct": 100.0 * (pipeline_s - engine_s) / engine_s,
        }
        if csv:
            say(
                f"engine {number} of {len(names)}: {name}: results CSV, then wall-clock ({WALL_TURNS} turns)"
            )
            with tempfile.TemporaryDirectory() as tmp:
                _, csv_s = _timed(
                    lambda: write_results_csv(results, os.path.join(tmp, "out.csv")), repeats=1
                )
            row["csv_samples_per_s"] = m / csv_s
            row["process_samples_per_s"] = m / (pipeline_s + csv_s)
            row.update(measure_process_wall(sub, name))
        rows.append(row)
    out = {
        "log": {
            "samples": n,
            "seconds": float(block.duration_s),
            "interval_ms": 1000 * float(np.median(np.diff(block.time_s))),
        },
        "engines": rows,
        "peers": [],
    }
    if peers:
        from vqf import offlineVQF
        import imufusion

        say("peers: vqf.offlineVQF, imufusion.Ahrs")

        gyr = np.ascontiguousarray(block.gyro_radps())
        acc = np.ascontiguousarray(block.acc_mps2())
        mag = np.ascontiguousarray(np.nan_to_num(block.mag_microtesla()))
        ts = float(np.median(np.diff(block.time_s)))
        _, s = _timed(lambda: offlineVQF(gyr, acc, mag, ts, {}))
        out["peers"].append({"peer": "vqf.offlineVQF (bare)", "samples": n, "samples_per_s": n / s})
        m = n if imufusion_seconds is None else min(n, int(imufusion_seconds / ts))
        g_dps, a_g, mg = block.gyro_dps[:m], block.acc_g[:m], np.nan_to_num(block.mag_gauss[:m])

        def loop():
            ahrs = imufusion.Ahrs()
            ahrs.set_sample_period(ts)
            for i in range(m):
                ahrs.update(g_dps[i], a_g[i], mg[i])
                ahrs.get_quaternion()

        _, s = _timed(loop, repeats=1)
        out["peers"].append(
            {"peer": "imufusion.Ahrs loop (bare)", "samples": m, "samples_per_s": m / s}
        )
    return out


def _imufusion_engine_calls(gyro32, acc32, mag32, dt_s: list, ahrs, bias) -> None:
    """The bare loop the ``fusion`` engine is measured against: exactly the imufusion calls the
    engine makes for its outputs and nothing else. Per sample: ``Bias.update`` (the run-time gyro
    offset), ``Ahrs.update`` with its result, ``get_quaternion`` (the attitude), ``get_offset``
    (the offset diagnostic), ``get_internal_states`` and its two flags (acceleration and compass
    rejected); ``set_sample_period`` when Δt changes. The rows are float32 (the library's own
    type, its fastest input; given float64 it casts every argument) and iterated, the methods
    looked up once, what they return kept in lists."""
    update, correct, get_quat = ahrs.update, bias.update, ahrs.get_quaternion
    get_offset, get_states, set_period = (
        bias.get_offset,
        ahrs.get_internal_states,
        ahrs.set_sample_period,
    )
    quats, offsets, acc_ignored, mag_ignored = [], [], [], []
    last_dt = None
    for gyro, acc, mag, dt in zip(gyro32, acc32, mag32, dt_s):
        if dt != last_dt:
            set_period(dt)
            last_dt = dt
        update(correct(gyro), acc, mag)
        quats.append(get_quat())
        offsets.append(get_offset())
        states = get_states()
        acc_ignored.append(states.accelerometer_ignored)
        mag_ignored.append(states.magnetometer_ignored)


def _imufusion_plain(gyro_dps, acc_g, mag_gauss, ts: float) -> None:
    """x-io's example's way, the minimum: ``Ahrs.update`` with float64 rows indexed one by one and
    ``get_quaternion``; no gyro offset, no diagnostics, one sample period."""
    import imufusion

    ahrs = imufusion.Ahrs()
    ahrs.set_sample_period(ts)
    for i in range(len(gyro_dps)):
        ahrs.update(gyro_dps[i], acc_g[i], mag_gauss[i])
        ahrs.get_quaternion()


def measure_wrappers(
    block, imufusion_seconds: float | None = None, turns: int = TURNS
) -> list[dict]:
    """Each library-wrapping engine against its library called bare on the same samples (the
    engine's own cleaned inputs, in the units the library takes), in turns, best of ``turns``
    CPU times each: rows of engine, library, samples, and ratio engine time / library time."""
    from vqf import VQF, offlineVQF

    from imuscope.core.fusion import get_engine
    from imuscope.core.fusion.imufusion_engine import make_ahrs_and_bias
    from imuscope.core.fusion.inputs import InputState, nominal_interval_s
    from imuscope.core.fusion.vqf_engines import _vqf_arrays

    ts = nominal_interval_s(block.time_s)
    inputs = InputState(ts).prepare(block)
    gyr, acc, mag = _vqf_arrays(inputs, ts)
    sub = block
    if imufusion_seconds is not None:
        sub = block.slice_time(block.time_s[0], block.time_s[0] + imufusion_seconds)
    m = len(sub)
    fusion_params = get_engine("fusion").params
    mag_g = np.nan_to_num(inputs.mag_gauss[:m])
    f32 = [
        np.ascontiguousarray(a, dtype=np.float32)
        for a in (inputs.gyro_dps[:m], inputs.acc_g[:m], mag_g)
    ]
    dt_list = inputs.dt_s[:m].tolist()
    cases = [
        (
            "fusion",
            sub,
            "imufusion, the engine's calls (bare loop)",
            lambda: _imufusion_engine_calls(
                *f32, dt_list, *make_ahrs_and_bias(fusion_params, 1.0 / ts)
            ),
        ),
        (
            "fusion",
            sub,
            "imufusion.Ahrs update + get_quaternion (bare loop)",
            lambda: _imufusion_plain(inputs.gyro_dps[:m], inputs.acc_g[:m], mag_g, ts),
        ),
        ("vqf", block, "vqf.VQF.updateBatch (bare)", lambda: VQF(ts).updateBatch(gyr, acc, mag)),
        ("vqf-offline", block, "vqf.offlineVQF (bare)", lambda: offlineVQF(gyr, acc, mag, ts, {})),
    ]
    rows = []
    for engine, data, library, call in cases:
        engine_s = library_s = float("inf")
        for _ in range(turns):
            engine_s = min(engine_s, _timed(lambda: get_engine(engine).process(data), repeats=1)[1])
            library_s = min(library_s, _timed(call, repeats=1)[1])
        rows.append(
            {
                "engine": engine,
                "library": library,
                "samples": len(data),
                "engine_samples_per_s": len(data) / engine_s,
                "library_samples_per_s": len(data) / library_s,
                "ratio": engine_s / library_s,
            }
        )
    return rows


def format_table(result: dict) -> str:
    nan = float("nan")
    lines = [
        f"log: {result['log']['samples']} samples, {result['log']['seconds']:.0f} s at {result['log']['interval_ms']:.1f} ms",
        "samples per CPU second (engine, pipeline, CSV one after the other), then wall-clock (process: CSV on a second core)",
        f"{'engine':<14}{'samples':>10}{'engine/s':>12}{'pipeline/s':>12}{'overhead':>10}{'+CSV/s':>12}{'CSV/s':>12}"
        f"{'wall engine/s':>15}{'wall process/s':>16}{'overhead':>10}",
    ]
    for r in result["engines"]:
        lines.append(
            f"{r['engine']:<14}{r['samples']:>10}{r['engine_samples_per_s']:>12,.0f}{r['pipeline_samples_per_s']:>12,.0f}"
            f"{r['pipeline_overhead_pct']:>9.0f}%{r.get('process_samples_per_s', nan):>12,.0f}"
            f"{r.get('csv_samples_per_s', nan):>12,.0f}{r.get('engine_wall_samples_per_s', nan):>15,.0f}"
            f"{r.get('process_wall_samples_per_s', nan):>16,.0f}{r.get('process_wall_overhead_pct', nan):>9.0f}%"
        )
    for p in result["peers"]:
        lines.append(f"{p['peer']:<30}{p['samples']:>10}{p['samples_per_s']:>14,.0f} samples/s")
    if result.get("wrappers"):
        lines.append(
            "engines against their library called bare on the same samples, in turns (CPU, best of each):"
        )
        lines.append(
            f"{'engine':<14}{'library':<54}{'samples':>10}{'engine/s':>12}{'library/s':>12}{'engine/library':>16}"
        )
        for w in result["wrappers"]:
            lines.append(
                f"{w['engine']:<14}{w['library']:<54}{w['samples']:>10}{w['engine_samples_per_s']:>12,.0f}"
                f"{w['library_samples_per_s']:>12,.0f}{w['ratio']:>15.2f}×"
            )
    return "\n".join(lines)


class Progress:
    """What the bench is doing, with the seconds since it started, one line each on stderr (the
    table or the JSON on stdout stays clean)."""

    def __init__(self, stream=None):
        self.stream = stream
        self.started = time.perf_counter()

    def __call__(self, text: str) -> None:
        stream = self.stream or sys.stderr
        print(
            f"imuscope bench: {time.perf_counter() - self.started:6.1f} s  {text}",
            file=stream,
            flush=True,
        )


def run(args) -> int:
    seconds = float(getattr(args, "seconds", 3600.0))
    if seconds <= 0:
        print("imuscope bench: --seconds must be positive", file=sys.stderr)
        return 2
    progress = Progress()
    progress(f"making the {seconds:g} s log (simulator, 250 Hz)")
    block = make_log(seconds)
    # imufusion runs sample by sample in Python; cap it to 10 minutes of data so the bench stays short
    result = measure(block, imufusion_seconds=min(seconds, 600.0), progress=progress)
    progress("engines against their libraries called bare, in turns")
    result["wrappers"] = measure_wrappers(block, imufusion_seconds=min(seconds, 600.0))
    progress("done")
    if getattr(args, "json", False):
        print(json.dumps(result))
    else:
        print(format_table(result))
    return 0
