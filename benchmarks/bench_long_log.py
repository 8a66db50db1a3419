"""A long log in the real window: time to replay it, memory, seeking and a range over all of it.

Writes a simulated recording (default one hour at 250 Hz, 900 000 samples, ~150 MB of CSV v1),
opens it in the real MainWindow under Xvfb as a dropped file is opened, and prints:

- the load: read, processed by the default engine and shown, in seconds, next to the CSV reader
  alone on the same file (the rest is processing and the display frame);
- resident memory of the empty window, after the load, and at the peak, in MB;
- a seek (cursor moved, every view redrawn), the plots showing the whole log, and the range
  statistics over all of it, in ms.

    xvfb-run -a -s "-screen 0 1600x1000x24 +extension GLX" .venv/bin/python benchmarks/bench_long_log.py
    ... benchmarks/bench_long_log.py --minutes 10 --json
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0, help="length of the recording")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    os.environ.setdefault("IMUSCOPE_CONFIG_DIR", tempfile.mkdtemp(prefix="imuscope-bench-"))

    import psutil
    from pyqtgraph.Qt import QtWidgets

    from imuscope.app.gui.main_window import MainWindow
    from imuscope.app.settings import load_settings
    from imuscope.core.logs import open_log

    log = Path(os.environ["IMUSCOPE_CONFIG_DIR"]) / "long.csv"
    # recorded as a user would, from the simulated 1056 (which runs faster than real time)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "app",
            "record",
            str(log),
            "--seconds",
            str(args.minutes * 60),
            "--device",
            "sim://?scenario=mixed&seed=3",
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([])
    process = psutil.Process()

    def pump(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            app.processEvents()
            time.sleep(0.005)

    def timed_ms(action) -> float:
        began = time.perf_counter()
        action()
        app.processEvents()
        return 1e3 * (time.perf_counter() - began)

    window = MainWindow(load_settings(), start_live=False)
    window.resize(1600, 960)
    window.show()
    pump(1.0)
    empty_mb = process.memory_info().rss / 1e6
    loaded = []
    window.replay.log_loaded.connect(lambda *_: loaded.append(time.perf_counter()))
    started = time.perf_counter()
    window.replay.open_files([str(log)])
    while not loaded:
        pump(0.02)
    load_s = loaded[0] - started
    pump(0.5)
    loaded_mb = process.memory_info().rss / 1e6
    span = window.clock.stop_s - window.clock.start_s
    seeks = [
        timed_ms(lambda f=f: window.replay.seek(window.clock.start_s + f * span))
        for f in (0.1, 0.5, 0.9)
    ]
    whole_ms = timed_ms(
        lambda: window.plots.set_x_window(window.clock.start_s, window.clock.stop_s)
    )
    window.range.select_range(window.clock.start_s, window.clock.stop_s)
    range_ms = timed_ms(window.range.show_stats)  # what each move of a dragged range recomputes
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    window.close()
    started = time.perf_counter()
    samples = len(open_log(log).read_all())
    reader_s = time.perf_counter() - started
    figures = {
        "samples": samples,
        "file_mb": log.stat().st_size / 1e6,
        "reader_s": reader_s,
        "load_s": load_s,
        "empty_window_rss_mb": empty_mb,
        "loaded_rss_mb": loaded_mb,
        "peak_rss_mb": peak_mb,
        "seek_ms": sorted(seeks)[1],
        "whole_log_in_plots_ms": whole_ms,
        "range_stats_all_ms": range_ms,
    }
    if args.json:
        print(json.dumps(figures))
    else:
        print(f"{samples:,} samples, {figures['file_mb']:.0f} MB of CSV v1")
        print(
            f"load: {load_s:.2f} s to replay (read, processed, shown); the CSV reader alone {reader_s:.2f} s "
            f"({load_s / reader_s:.1f}×)"
        )
        print(
            f"memory: empty window {empty_mb:.0f} MB, loaded {loaded_mb:.0f} MB "
            f"(+{loaded_mb - empty_mb:.0f} MB, {(loaded_mb - empty_mb) / figures['file_mb']:.1f}× the file), "
            f"peak {figures['peak_rss_mb']:.0f} MB"
        )
        print(
            f"seek {figures['seek_ms']:.0f} ms (median of 3), whole log in the plots {whole_ms:.0f} ms, "
            f"statistics of a range over all of it {range_ms:.0f} ms"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
