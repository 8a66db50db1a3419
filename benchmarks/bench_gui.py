"""Speed of the real window: frame rate, CPU share, sample-to-screen delay, start to first frame.

Drives the real MainWindow under Xvfb (software OpenGL, Mesa llvmpipe) on the real-time
simulator at 250 Hz with every plot and the 3D view visible:

    xvfb-run -a -s "-screen 0 1600x1000x24 +extension GLX" .venv/bin/python benchmarks/bench_gui.py
    ... benchmarks/bench_gui.py --seconds 30 --json
    ... benchmarks/bench_gui.py --soak 60        # frame rate and RSS every 30 s for an hour
    ... benchmarks/bench_gui.py --components     # each part's cost per frame, measured alone
    ... benchmarks/bench_gui.py --xy 2           # with two XY plot windows open (the map, the compass)
    ... benchmarks/bench_gui.py --peer ../main --rounds 2   # this tree and another, in turns (a ratio)

Delay = host time from a block's arrival in the reader thread to the first swapped GL frame
after the window pulled its results (what the user sees lagging behind the device, minus USB
transfer); the live pipeline runs in the live session's worker thread, its CPU counted here too.
Targets (issue 21): 60 frames/s, ≤ 50 % of one core, ≤ 30 ms p95 delay, < 3 s to the first frame.

The machine may be shared: ``--components`` times each part of a frame on its own, many times
over, as CPU time of this process (``time.process_time``: all threads, llvmpipe's included) and
wall time (``time.perf_counter``), so that what an idle machine would do can be read off even
when other jobs slow the whole-window run down.
"""

from __future__ import annotations

import time

T0_MONOTONIC = time.monotonic()  # before Qt or numpy are imported: "app start"

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

SIM_URL = "sim://?scenario=mixed&realtime=1&interval_ms=4"
XY_PAIRS = (
    ("pos_m_x", "pos_m_y"),
    ("mag_gauss_x", "mag_gauss_y"),
    ("acc_g_x", "acc_g_y"),
    ("vel_mps_x", "vel_mps_y"),
)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds", type=float, default=20.0, help="measurement length after warm-up, s"
    )
    parser.add_argument("--warmup", type=float, default=3.0, help="seconds ignored at the start")
    parser.add_argument(
        "--soak", type=float, default=None, metavar="MINUTES", help="long run: print fps and RSS"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--components", action="store_true", help="time each part of a frame alone")
    parser.add_argument(
        "--compare",
        default=None,
        metavar="ENGINE",
        help="run this engine live beside the default one (the compare box), to see its cost",
    )
    parser.add_argument(
        "--xy",
        type=int,
        default=0,
        metavar="N",
        help="open N XY plot windows (the map, the compass x–y, …), to see their cost",
    )
    parser.add_argument("--url", default=SIM_URL, help=f"the device shown (default {SIM_URL})")
    parser.add_argument(
        "--peer",
        default=None,
        metavar="TREE",
        help="also run this benchmark from another checkout (e.g. main), in turns with this one",
    )
    parser.add_argument("--rounds", type=int, default=2, help="with --peer: how many turns each")
    args = parser.parse_args(argv)
    os.environ.setdefault("IMUSCOPE_CONFIG_DIR", tempfile.mkdtemp(prefix="imuscope-bench-"))
    if args.peer:
        return peer_rounds(args)
    if args.components:
        return components(args.json)

    import numpy as np
    import psutil
    from pyqtgraph.Qt import QtCore, QtWidgets

    QtCore.QCoreApplication.setAttribute(QtCore.Qt.ApplicationAttribute.AA_ShareOpenGLContexts)
    app = QtWidgets.QApplication(sys.argv[:1])
    from imuscope.app.gui.main_window import MainWindow

    window = MainWindow(device_url=args.url)
    window.resize(1600, 960)
    window.show()
    process = psutil.Process()

    def pump(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            app.processEvents(QtCore.QEventLoop.ProcessEventsFlag.AllEvents, 5)
            time.sleep(0.001)

    while window.stats.first_frame_at is None and time.monotonic() - T0_MONOTONIC < 60:
        pump(0.01)
    start_to_first_frame_s = (window.stats.first_frame_at or time.monotonic()) - T0_MONOTONIC
    if args.compare:
        while not window.started_up:
            pump(0.05)
        window.live_compare.set_choice(args.compare)
        if window.live_compare.comparison is None:
            print(f"bench_gui: cannot compare {args.compare!r} live", file=sys.stderr)
            return 2
    for x_column, y_column in XY_PAIRS[: args.xy]:
        while not window.started_up:
            pump(0.05)
        window.xy.open_xy_plot(x_column, y_column)
    pump(args.warmup)

    def measure(seconds: float) -> dict:
        frames0 = window.stats.frames
        window.stats.delays_s.clear()
        cpu0, wall0 = process.cpu_times(), time.monotonic()
        samples0 = window.live.ring.total_samples if window.live else 0
        live_session = getattr(window, "live_session", None)  # None on a tree without one (a peer)
        worker0 = live_session.worker_cpu_s if live_session is not None else None
        pump(seconds)
        cpu1, wall1 = process.cpu_times(), time.monotonic()
        wall = wall1 - wall0
        delays = np.array(window.stats.delays_s) * 1000.0
        samples = (window.live.ring.total_samples if window.live else 0) - samples0
        return {
            "frames_per_s": (window.stats.frames - frames0) / wall,
            "cpu_percent_of_one_core": 100.0
            * ((cpu1.user - cpu0.user) + (cpu1.system - cpu0.system))
            / wall,
            "delay_ms_median": float(np.median(delays)) if delays.size else None,
            "delay_ms_p95": float(np.percentile(delays, 95)) if delays.size else None,
            "samples_per_s": samples / wall,
            "worker_cpu_percent_of_one_core": None
            if worker0 is None
            else 100.0 * (live_session.worker_cpu_s - worker0) / wall,
            "rss_mb": process.memory_info().rss / 1e6,
        }

    result = {
        "start_to_first_frame_s": start_to_first_frame_s,
        "seconds": args.seconds,
        "compare": args.compare,
        "xy_plots": args.xy,
        "cpus": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
    }
    if args.soak:
        end = time.monotonic() + args.soak * 60.0
        print(
            f"soak: {args.soak:g} min; start to first frame {start_to_first_frame_s:.2f} s",
            flush=True,
        )
        while time.monotonic() < end:
            m = measure(min(30.0, max(end - time.monotonic(), 1.0)))
            print(
                f"t={time.monotonic() - T0_MONOTONIC:7.0f} s  {m['frames_per_s']:5.1f} fps  "
                f"cpu {m['cpu_percent_of_one_core']:5.1f} %  rss {m['rss_mb']:7.1f} MB",
                flush=True,
            )
        window.close()
        return 0
    result.update(measure(args.seconds))
    window.close()
    if args.json:
        print(json.dumps(result))
    else:
        print(f"start to first frame   {result['start_to_first_frame_s']:.2f} s   (target < 3 s)")
        print(f"frame rate             {result['frames_per_s']:.1f} frames/s   (target 60)")
        print(
            f"CPU                    {result['cpu_percent_of_one_core']:.0f} % of one core   (target <= 50 %)"
        )
        if result["delay_ms_median"] is not None:
            print(
                f"sample-to-screen delay {result['delay_ms_median']:.0f} ms median, "
                f"{result['delay_ms_p95']:.0f} ms p95   (target p95 <= 30 ms)"
            )
        if result["worker_cpu_percent_of_one_core"] is not None:
            print(
                f"  of which the live session's worker {result['worker_cpu_percent_of_one_core']:.1f} % of one core"
            )
        print(f"samples received       {result['samples_per_s']:.0f} /s (nominal 250)")
        print(f"memory                 {result['rss_mb']:.0f} MB RSS")
        print(
            f"machine                {result['cpus']} CPUs, load average {result['load_average_1min']:.1f} at the start, "
            f"{os.getloadavg()[0]:.1f} at the end"
        )
    return 0


def peer_rounds(args) -> int:
    """This tree and ``args.peer`` in turns (peer first), each a fresh process measuring the same
    way; prints each run, the machine's load then, and the median of each with their ratio."""
    import statistics
    import subprocess

    here = Path(__file__).resolve().parents[1]
    trees = {"peer": Path(args.peer).resolve(), "this": here}
    runs: dict[str, list[dict]] = {name: [] for name in trees}
    options = ["--seconds", str(args.seconds), "--warmup", str(args.warmup), "--json"]
    if args.url != SIM_URL:
        options += ["--url", args.url]
    for round_number in range(args.rounds):
        for name, tree in trees.items():
            env = {**os.environ, "PYTHONPATH": str(tree)}
            done = subprocess.run(
                [sys.executable, str(tree / "benchmarks" / "bench_gui.py"), *options],
                cwd=tree,
                env=env,
                capture_output=True,
                text=True,
                timeout=600,
            )
            lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
            if done.returncode or not lines:
                print(f"bench_gui: {tree} failed:\n{done.stderr[-2000:]}", file=sys.stderr)
                return 1
            result = json.loads(lines[-1])
            result["load_after"] = os.getloadavg()[0]
            runs[name].append(result)
            print(
                f"round {round_number + 1} {name:4s} {result['frames_per_s']:5.1f} frames/s  "
                f"{result['cpu_percent_of_one_core']:4.0f} % of a core  delay {result['delay_ms_median'] or 0:4.0f} ms "
                f"median {result['delay_ms_p95'] or 0:4.0f} ms p95  load {result['load_average_1min']:.1f}→"
                f"{result['load_after']:.1f}  ({tree})",
                flush=True,
            )
    print("medians:")
    keys = ("frames_per_s", "cpu_percent_of_one_core", "delay_ms_median", "delay_ms_p95")
    medians = {
        name: {key: statistics.median(r[key] or 0.0 for r in results) for key in keys}
        for name, results in runs.items()
    }
    for key in keys:
        peer, this = medians["peer"][key], medians["this"][key]
        ratio = f"{this / peer:.2f}×" if peer else "—"
        print(f"  {key:26s} peer {peer:6.1f}   this {this:6.1f}   this/peer {ratio}")
    if args.json:
        print(json.dumps({"runs": runs, "medians": medians, "cpus": os.cpu_count()}))
    return 0


def _timed(function, repeats: int) -> dict:
    """Median-free plain means over ``repeats`` calls, after 3 warm-up calls (ms per call)."""
    for i in range(3):
        function(i)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for i in range(repeats):
        function(i)
    return {
        "wall_ms": 1000.0 * (time.perf_counter() - wall0) / repeats,
        "cpu_ms": 1000.0 * (time.process_time() - cpu0) / repeats,
    }


def components(as_json: bool) -> int:
    """Each part of a live frame, alone, at the sizes the window gives it (1600×960 window)."""
    import numpy as np
    from pyqtgraph.Qt import QtCore, QtWidgets

    QtCore.QCoreApplication.setAttribute(QtCore.Qt.ApplicationAttribute.AA_ShareOpenGLContexts)
    app = QtWidgets.QApplication(sys.argv[:1])
    from imuscope.core.session import backend
    from imuscope.core.session.buffers import RollingColumns
    from imuscope.core.session.display_frame import display_columns
    from imuscope.app.gui.main_window import PLOTS_PER_FRAME
    from imuscope.core.session.plot_table import all_columns
    from imuscope.app.gui.plots import PlotPanel
    from imuscope.app.gui.gl_window import embed_scene
    from imuscope.app.gui.scene3d import Scene3D
    from imuscope.core.frames import quat_from_axis_angle
    from imuscope.core.simulator import simulate

    samples_per_frame = 4  # 250 Hz shown at ~60 frames/s
    block = simulate("mixed", duration_s=60.0, seed=0)
    costs = {}

    # Data: the live pipeline on one frame's new samples, display columns, rolling buffers.
    pipeline = backend.make_live_pipeline("default", True)
    buffer = RollingColumns(2800, all_columns())

    def data_frame(i):
        new = block.take(slice(i * samples_per_frame, (i + 1) * samples_per_frame))
        results = pipeline.process(new)
        buffer.append(display_columns(new.take(slice(0, len(results))), results))

    costs["data (the live session's worker): pipeline + display columns + buffers"] = _timed(
        data_frame, 400
    )

    # Plots: the panel at its size in the window, redrawing PLOTS_PER_FRAME plots per frame.
    panel = PlotPanel()
    panel.resize(820, 880)
    panel.show()
    for _ in range(20):
        app.processEvents()
    panel.begin_live(10.0)
    panel.update_live(buffer)
    window_end = float(buffer.time()[-1])
    panel.fit_y_ranges(buffer.time(), buffer.column, window_end - 10.0, window_end)

    def plots_frame(i):
        data_frame(600 + i)
        panel.update_live(buffer, PLOTS_PER_FRAME)
        panel.viewport().repaint()  # synchronous paint of the whole panel (an upper bound)

    costs[f"plots: {PLOTS_PER_FRAME} plots updated + whole panel repainted"] = _timed(
        plots_frame, 120
    )
    costs["plots: whole panel repainted, nothing new"] = _timed(
        lambda i: panel.viewport().repaint(), 120
    )
    panel.close()

    # 3D: the scene in its native GL window at the window's size, drawn and swapped directly.
    scene = Scene3D()
    holder = QtWidgets.QWidget()
    layout = QtWidgets.QVBoxLayout(holder)
    layout.setContentsMargins(0, 0, 0, 0)
    layout.addWidget(embed_scene(scene, holder))
    holder.resize(780, 800)
    holder.show()
    deadline = time.monotonic() + 10.0
    while not scene.isValid() and time.monotonic() < deadline:
        app.processEvents(QtCore.QEventLoop.ProcessEventsFlag.AllEvents, 20)
    trail = np.cumsum(np.random.default_rng(0).normal(0.0, 0.01, (2500, 3)), axis=0)
    trail_time = np.arange(2500) * 0.004

    def scene_frame(i):
        scene.set_pose(quat_from_axis_angle(np.array([0.3, 0.2, 1.0]), 0.05 * i), trail[-1])
        scene.set_vectors(
            np.array([0.0, 0.0, 1.0]), np.array([0.2, 0.0, -0.4]), np.array([0.3, 0.1, 0.0])
        )
        scene.set_trail(trail_time, trail, 10.0)
        scene.makeCurrent()
        scene.paintGL()
        scene.context().swapBuffers(scene)

    costs["3D: scene update + draw + swap (780×800)"] = _timed(scene_frame, 150)
    holder.close()

    if as_json:
        print(
            json.dumps(
                {
                    "components_ms_per_frame": costs,
                    "cpus": os.cpu_count(),
                    "load_average_1min": os.getloadavg()[0],
                }
            )
        )
    else:
        for name, cost in costs.items():
            print(
                f"{name:55s} {cost['cpu_ms']:6.1f} ms CPU  {cost['wall_ms']:6.1f} ms wall per frame"
            )
        print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
