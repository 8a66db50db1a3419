"""Speed of ``process`` per engine on a one-hour 250 Hz log, peers in the same run.

    .venv/bin/python benchmarks/bench_speed.py [--seconds 3600] [--json]

The same measurement as ``imuscope bench`` (app/commands/bench.py), which this script calls.
CPU time per stage (engine alone; pipeline = engine + gravity removal + integration + ZUPT;
CSV writing) is reported as samples per second; the pipeline overhead as a share of the engine's
own time. Bare peers on the same arrays: ``vqf.offlineVQF`` and an ``imufusion.Ahrs`` loop (capped
at 10 minutes of data: it runs sample by sample in Python).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from imuscope.app.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
