"""Save the README screenshots of the main window (run under Xvfb):

    xvfb-run -a -s "-screen 0 1600x1000x24 +extension GLX" .venv/bin/python benchmarks/screenshots.py

Writes assets/screenshots/main-window-live.png (simulator, walk scenario) and
main-window-replay.png (a simulated figure-8 log, paused mid-way) and main-window-range.png (the
same with a time range selected and its statistics), score-dialog.png (every engine scored on that
log), main-window-compare.png (the seed engine beside it: its trajectory, its attitude dashed),
main-window-markers.png and markers-dialog.png (markers added on replay, with notes), xy-map.png
(an XY plot: the trajectory's map, the reference dashed),
noise-dialog.png (the Allan deviation of a simulated 15-minute still recording) and the
spectrum dialog's two pages, and the import dialog of a CSV in no known format:
import-dialog.png (as guessed, then mapped), import-dialog-error.png (a mapping that fails on
the file: its line and problem) and main-window-imported.png (the CSV loaded, the banner naming
the mapping), and main-window-warnings.png (a log whose accelerometer holds m/s²: what reading
and processing it found, in the banner). ``--only import`` takes the last four alone. Uses a temporary config folder.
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

    if sys.argv[1:] == ["--only", "import"]:
        import_pictures(out, pump)
        return 0

    window = MainWindow(device_url="sim://?scenario=walk&realtime=1&seed=2")
    window.resize(1600, 960)
    window.show()
    pump(12.0)
    window.grab_image().save(str(out / "main-window-live.png"))
    window.close()

    log = Path(os.environ["IMUSCOPE_CONFIG_DIR"]) / "figure8-demo.csv"
    writer = CsvV1Writer(
        log, {"device": "PhidgetSpatial 3/3/3 1056", "serial": "SIM-1056", "data_interval_ms": 4}
    )
    writer.write(simulate("figure8", duration_s=40.0, seed=4))
    writer.close()
    window = MainWindow(files=[str(log)])
    window.resize(1600, 960)
    window.show()
    end = time.monotonic() + 60
    while window.loaded is None and time.monotonic() < end:
        pump(0.1)
    window.replay.seek(window.clock.start_s + 14.0)
    window.plots.set_x_window(window.clock.start_s + 4.0, window.clock.start_s + 18.0)
    window.replay.seek(window.clock.start_s + 14.0)
    pump(1.0)
    window.grab_image().save(str(out / "main-window-replay.png"))
    window.range.select_range(window.clock.start_s + 8.0, window.clock.start_s + 12.5)
    pump(1.0)
    window.grab_image().save(str(out / "main-window-range.png"))
    key = window.plot_choice.add_custom_plot(
        "Yaw and its rate", ["yaw_deg", "gyro_dps_z"]
    )  # a plot of one's own
    pump(1.0)
    window.grab_image().save(str(out / "main-window-own-plot.png"))
    window.plot_choice.remove_custom_plot(key)
    window.range.clear_range()
    dialogs = []
    window.scores.scores_shown.connect(dialogs.append)
    window.scores.score_engines()
    while not dialogs:
        pump(0.1)
    pump(0.5)
    dialogs[0].grab().save(str(out / "score-dialog.png"))
    dialogs[0].close()
    tune = (
        window.scores.tune_engine()
    )  # Replay → Tune an engine…: tauMag of the loaded log's smoother
    tune.choose("smooth", "tauMag")
    tune.accept()
    while len(dialogs) < 2:
        pump(0.1)
    pump(0.5)
    dialogs[1].grab().save(str(out / "tune-result.png"))
    dialogs[1].close()
    index = window.compare_choice.findData(
        "seed"
    )  # the report's method beside the default: dashed attitude
    window.compare_choice.setCurrentIndex(index)
    window._on_compare_engine(index)
    while "seed" not in window.loaded.compare_results:
        pump(0.1)
    pump(1.0)
    window.grab_image().save(str(out / "main-window-compare.png"))
    tuning = (
        window.tuning.edit_engine_parameters()
    )  # the smoother of the loaded log, one value changed
    tuning.set_text("tauMag", "30")
    pump(0.5)
    tuning.grab().save(str(out / "engine-parameters.png"))
    tuning.reject()
    window.compare_choice.setCurrentIndex(0)
    window._on_compare_engine(0)
    for at_s, note in (
        (6.2, "first loop starts"),
        (10.5, "crossing"),
        (15.0, ""),
    ):  # markers added on replay
        window.replay.seek(window.clock.start_s + at_s)
        window.markers.add_replay_marker(note)
    window.replay.seek(window.clock.start_s + 12.0)
    markers = window.markers.show_markers()
    markers.move(window.geometry().center() - markers.rect().center())
    pump(1.0)
    window.grab_image().save(str(out / "main-window-markers.png"))
    markers.grab().save(str(out / "markers-dialog.png"))
    markers.close()
    window.plots.set_x_window(window.clock.start_s, window.clock.start_s + 30.0)
    window.replay.seek(window.clock.start_s + 21.0)
    xy = window.xy.open_xy_plot("pos_m_x", "pos_m_y", True)  # the map, the reference dashed
    pump(1.0)
    xy.grab().save(str(out / "xy-map.png"))
    window.close()

    logs = Path(os.environ["IMUSCOPE_CONFIG_DIR"])
    header = {"device": "PhidgetSpatial 3/3/3 1056", "serial": "SIM-1056", "data_interval_ms": 4}
    still = logs / "still-15min.csv"
    with CsvV1Writer(still, header) as writer:
        writer.write(simulate("rest", duration_s=900.0, seed=14))
    analysis_picture(still, "noise", out / "noise-dialog.png", pump)
    walk = logs / "walk-40s.csv"
    with CsvV1Writer(walk, header) as writer:
        writer.write(simulate("walk", duration_s=40.0, seed=3))
    analysis_picture(
        walk,
        "spectrum",
        out / "spectrum-dialog.png",
        pump,
        margin_s=5.0,
        other_pages={1: out / "spectrogram-dialog.png"},
    )
    import_pictures(out, pump)
    names = (
        "main-window-live",
        "main-window-replay",
        "main-window-range",
        "main-window-own-plot",
        "score-dialog",
        "tune-result",
        "main-window-compare",
        "engine-parameters",
        "main-window-markers",
        "markers-dialog",
        "xy-map",
        "noise-dialog",
        "spectrum-dialog",
        "spectrogram-dialog",
        "import-dialog",
        "import-dialog-error",
        "main-window-imported",
        "main-window-warnings",
    )
    print("saved " + ", ".join(str(out / f"{name}.png") for name in names))
    return 0


def analysis_picture(
    log: Path,
    analysis: str,
    picture: Path,
    pump,
    margin_s: float = 0.0,
    other_pages: dict | None = None,
) -> None:
    """Open ``log``, select all of it but ``margin_s`` at each end, run the range panel's
    ``analysis`` ("noise" or "spectrum") and save its dialog as ``picture`` (and its tab page
    ``i`` as ``other_pages[i]``)."""
    from imuscope.app.gui.main_window import MainWindow

    window = MainWindow(files=[str(log)])
    window.resize(1600, 960)
    window.show()
    while window.loaded is None:
        pump(0.1)
    window.range.select_range(window.clock.start_s + margin_s, window.clock.stop_s - margin_s)
    dialogs = []
    getattr(window.range, f"{analysis}_shown").connect(dialogs.append)
    getattr(window.range, f"show_range_{analysis}")()
    while not dialogs:
        pump(0.1)
    pump(1.0)
    dialogs[0].grab().save(str(picture))
    for index, page_picture in (other_pages or {}).items():
        dialogs[0].tabs.setCurrentIndex(index)
        pump(0.5)
        dialogs[0].grab().save(str(page_picture))
    window.close()


def logger_csv(path: Path) -> Path:
    """A CSV as some logger writes it (no format imuscope knows): two comment lines, ';', a
    units row, time in ms, m/s², rad/s, µT, the columns in the logger's own order."""
    import numpy as np

    from imuscope.core.samples import GRAVITY_MPS2
    from imuscope.core.simulator import simulate

    block = simulate("figure8", duration_s=40.0, seed=4)
    lines = [
        "# my-logger 2.1",
        "# board: rev C",
        "time;acc_x;acc_y;acc_z;gyr_x;gyr_y;gyr_z;mag_x;mag_y;mag_z;temp",
        "ms;m/s2;m/s2;m/s2;rad/s;rad/s;rad/s;uT;uT;uT;C",
    ]
    rows = np.column_stack(
        [
            block.time_s * 1e3,
            block.acc_g * GRAVITY_MPS2,
            np.radians(block.gyro_dps),
            block.mag_gauss * 100.0,
            np.full(len(block), 24.5),
        ]
    )
    lines += [";".join(f"{v:.6g}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def import_pictures(out: Path, pump) -> None:
    """The import dialog on a logger's CSV: as it opens (guessed), with a mapping that fails, and
    the window once it is loaded."""
    from pyqtgraph.Qt import QtCore

    from imuscope.app.gui.main_window import MainWindow

    log = logger_csv(Path(os.environ["IMUSCOPE_CONFIG_DIR"]) / "my-logger.csv")
    window = MainWindow(start_live=False)
    window.resize(1600, 960)
    window.show()
    pump(2.0)

    def shoot(dialog):
        dialog.header_rows_box.setValue(1)  # the units row read as data: the error OK shows
        dialog.accept()
        dialog.grab().save(str(out / "import-dialog-error.png"))
        dialog.header_rows_box.setValue(2)
        dialog.grab().save(str(out / "import-dialog.png"))
        dialog.accept()

    window.drops.dialog_opened.connect(
        lambda dialog: QtCore.QTimer.singleShot(800, lambda: shoot(dialog))
    )
    window.open_paths([str(log)])
    end = time.monotonic() + 60
    while window.loaded is None and time.monotonic() < end:
        pump(0.1)
    window.replay.seek(window.clock.start_s + 14.0)
    pump(1.5)
    window.grab_image().save(str(out / "main-window-imported.png"))
    window.close()
    # the same motion as a CSV v1 log whose accelerometer column holds m/s²: the banner's warnings
    from dataclasses import replace

    from imuscope.core.logs import CsvV1Writer
    from imuscope.core.samples import GRAVITY_MPS2
    from imuscope.core.simulator import simulate

    wrong = Path(os.environ["IMUSCOPE_CONFIG_DIR"]) / "acc-in-mps2.csv"
    block = simulate("figure8", duration_s=20.0, seed=3)
    with CsvV1Writer(wrong, {"device": "someone's IMU", "data_interval_ms": 4}) as writer:
        writer.write(replace(block, acc_g=block.acc_g * GRAVITY_MPS2))
    window = MainWindow(files=[str(wrong)], start_live=False)
    window.resize(1600, 960)
    window.show()
    end = time.monotonic() + 60
    while window.loaded is None and time.monotonic() < end:
        pump(0.1)
    pump(1.5)
    window.grab_image().save(str(out / "main-window-warnings.png"))
    window.close()


if __name__ == "__main__":
    sys.exit(main())
