"""Screenshots of the position uncertainty the INS gives (run under Xvfb):

    xvfb-run -a -s "-screen 0 1600x1000x24 +extension GLX" .venv/bin/python benchmarks/screenshots_uncertainty.py

A simulated 40 s foot-mounted walk, dropped on the window with no settings: the automatic detector
takes it for a walk and runs the INS, the banner says so. Writes, in assets/screenshots/,
uncertainty-replay.png (the window paused mid-walk: the 2σ ellipse and vertical bar at the board,
the ±2σ bands around the position curves), uncertainty-3d.png (the 3D view alone, from
another side) uncertainty-xy.png (the map: the 2σ band along the path, the ellipse at the dot), and
uncertainty-live.png (the simulated walk live: the classifier took it for a walk after 10 s, the
causal INS runs, its ellipse at the board).
Prints the σ drawn at the cursor. Uses a temporary config folder.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ["IMUSCOPE_CONFIG_DIR"] = tempfile.mkdtemp(prefix="imuscope-shots-")


def main() -> int:
    from pyqtgraph.Qt import QtCore, QtWidgets

    QtCore.QCoreApplication.setAttribute(QtCore.Qt.ApplicationAttribute.AA_ShareOpenGLContexts)
    app = QtWidgets.QApplication(sys.argv[:1])
    from imuscope.app.gui.main_window import MainWindow
    from imuscope.core.logs import CsvV1Writer
    from imuscope.core.simulator import simulate

    out = ROOT / "assets" / "screenshots"
    out.mkdir(parents=True, exist_ok=True)

    def pump(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            app.processEvents()
            time.sleep(0.002)

    log = Path(os.environ["IMUSCOPE_CONFIG_DIR"]) / "walk-demo.csv"
    writer = CsvV1Writer(
        log, {"device": "PhidgetSpatial 3/3/3 1056", "serial": "SIM-1056", "data_interval_ms": 4}
    )
    writer.write(simulate("walk", duration_s=40.0, seed=3))
    writer.close()
    window = MainWindow(files=[str(log)])
    window.resize(1600, 960)
    window.show()
    end = time.monotonic() + 180
    while window.loaded is None and time.monotonic() < end:
        pump(0.1)
    if window.loaded is None:
        print("the log was not processed in time", file=sys.stderr)
        return 1
    start = window.clock.start_s
    window.plots.set_x_window(start, start + 40.0)
    window.replay.seek(start + 26.0)
    pump(1.0)
    window.grab_image().save(str(out / "uncertainty-replay.png"))
    sd = window.scene.uncertainty.sd_enu_m
    print(f"engine {window.loaded.engine}; banner: {window.banner_text()}")
    print(
        f"σ at the cursor (m): E {sd[0]:.3f}, N {sd[1]:.3f}, U {sd[2]:.3f}"
        if sd is not None
        else "no σ drawn"
    )
    window.scene.opts.update(distance=4.5, elevation=22.0, azimuth=-60.0)
    pump(1.0)
    window.scene.render_image().save(str(out / "uncertainty-3d.png"))
    xy = window.xy.open_xy_plot("pos_m_x", "pos_m_y", True, whole=True)
    pump(1.0)
    xy.grab().save(str(out / "uncertainty-xy.png"))
    window.close()

    window = MainWindow(
        device_url="sim://?scenario=walk&realtime=1&seed=2"
    )  # live: the classifier changes the engine
    window.resize(1600, 960)
    window.show()
    end = time.monotonic() + 60
    while window.session.live_kind != "foot-mounted walk" and time.monotonic() < end:
        pump(0.2)
    pump(8.0)
    window.grab_image().save(str(out / "uncertainty-live.png"))
    print(
        f"live: {window.session.live_kind}; banner: {window.banner_text()}; {window.pipeline_label.text()}"
    )
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
