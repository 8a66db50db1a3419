"""Device → Information: what the live device says about itself (serial, firmware, intervals,
the corrections in force, the profile, its counters, refreshed twice a second) or, on a replay,
the log's header, as an expandable tree. Copy gives it as JSON, for a bug report or a notebook.

The window supplies the facts (:func:`live_information`, :func:`log_information`: no Qt in
them); the dialog only shows them.
"""

from __future__ import annotations

import json

from pyqtgraph.Qt import QtCore, QtWidgets

from imuscope.app.fact_text import one_line

REFRESH_MS = 500


def live_information(live, pipeline=None, compared=None) -> dict:
    """The live source's device: its info, corrections, profile and counters (JSON types), and
    how its samples are processed (``pipeline``, and the engine ``compared`` beside it)."""
    from imuscope.core.calibration.profiles import profile_path

    info = live.device.info
    header = info.header()
    calibration = header.pop("calibration", {})
    return {
        "device": header,
        "state": live.attach.state,
        "rate_hz": {
            "nominal": round(live.nominal_rate_hz, 3),
            "achieved": round(live.achieved_rate_hz, 1),
        },
        "corrections in force": calibration,
        "profile": {
            "file": str(profile_path(live.attach.profile_serial)),
            "processing applies": live.attach.current_profile_header(),
            "problems": list(live.attach.profile_problems),
        },
        "counters": live.device.counters.as_dict(),
        "recording": _recording_information(live.recorder),
        **(
            {"processing": _pipeline_information(pipeline, compared)}
            if pipeline is not None
            else {}
        ),
    }


def _pipeline_information(pipeline, compared=None) -> dict | str:
    """The live pipeline's engine with every parameter in force and its detector's thresholds."""
    engine = getattr(pipeline, "engine", None)
    if engine is None:
        return getattr(pipeline, "name", "stand-in")
    facts = {
        "engine": engine.spec,
        "engine_parameters": engine.parameter_values(),
        "zupt": pipeline.zupt,
        "zupt_thresholds": pipeline.params.to_dict(),
    }
    compared_engine = getattr(getattr(compared, "pipeline", None), "engine", None)
    if compared_engine is not None:
        facts["compared engine"] = {
            "engine": compared_engine.spec,
            "engine_parameters": compared_engine.parameter_values(),
        }
    return facts


def _recording_information(recorder) -> dict | str:
    if recorder is None:
        return "not recording"
    return {
        "file": str(recorder.paths[-1]),
        "parts": len(recorder.paths),
        "samples_written": recorder.samples_written,
        "on_disk_bytes": recorder.size_on_disk,
        "markers": recorder.markers_added,
        "error": recorder.error,
    }


def log_information(loaded) -> dict:
    """A loaded log: its file, length, how it was processed, and its header as written
    (``imuscope.core.logs.facts``, as ``imuscope info`` prints them)."""
    from imuscope.core.logs.facts import log_facts

    facts = log_facts(loaded.path, loaded.header, loaded.block)
    header = facts.pop("header")
    if (
        "marker list" in facts
    ):  # a row each in the tree: "marker 3" → "12.500 s · turn left (added)"
        facts["marker list"] = {
            f"marker {m['number']}": f"{m['time_s']:.3f} s"
            + (f" · {m['note']}" if m["note"] else "")
            + (" (added)" if m["from"] == "added" else "")
            for m in facts["marker list"]
        }
    return {**facts, "processed with": _log_processing(loaded), "header": header}


def _log_processing(loaded) -> dict:
    """The engine a loaded log was processed with, every parameter in force, the detector's thresholds."""
    processed = {"engine": loaded.engine, "zupt": loaded.zupt, "zupt_preset": loaded.zupt_preset}
    try:
        from imuscope.core.session.backend import zupt_profile
        from imuscope.core.fusion import get_engine
        from imuscope.core.motion.zupt import ZuptParams
    except ImportError:  # no fusion package: the stand-in ran
        return processed
    ran = loaded.engine
    mounting = (getattr(loaded, "mounting", None) or {}).get("mounting") or {}
    if mounting:  # what the automatic detector made of the log
        from imuscope.core.motion.auto_choice import describe_mounting

        processed["automatic detector"] = describe_mounting(loaded.mounting)
        if mounting.get("fallback") and ran.partition(":")[0] == "ins":
            ran = "default"  # the INS did not apply: the attitude engine on its defaults ran
    engine = get_engine(ran, offline=True)
    processed.update(
        {"engine in use": engine.spec, "engine_parameters": engine.parameter_values()},
        zupt_thresholds=ZuptParams.from_profile(
            zupt_profile(loaded.profile, loaded.zupt_preset)
        ).to_dict(),
    )
    return processed


class InfoDialog(QtWidgets.QDialog):
    """``facts()`` as a tree; refreshed every REFRESH_MS when ``live``. Non-modal."""

    def __init__(self, title: str, facts, live: bool, parent=None):
        super().__init__(parent)
        self.setWindowTitle(title)
        self.facts = facts
        self.tree = QtWidgets.QTreeWidget()
        self.tree.setHeaderLabels(["", "value"])
        self.tree.setAlternatingRowColors(True)
        self.buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Close, parent=self
        )
        self.buttons.rejected.connect(self.close)
        copy = self.buttons.addButton(
            "Copy as JSON", QtWidgets.QDialogButtonBox.ButtonRole.ActionRole
        )
        copy.clicked.connect(self.copy)
        layout = QtWidgets.QVBoxLayout(self)
        layout.addWidget(self.tree, 1)
        layout.addWidget(self.buttons)
        self.resize(720, 560)
        self.shown: dict = {}
        self.refresh()
        self.tree.expandToDepth(0)
        self.tree.resizeColumnToContents(0)
        self._timer = QtCore.QTimer(self, interval=REFRESH_MS)
        self._timer.timeout.connect(self.refresh)
        if live:
            self._timer.start()

    def refresh(self) -> None:
        """Read the facts again; the rows keep their place and their expanded state."""
        try:
            self.shown = self.facts()
        except Exception as exc:  # the device went away under us: say so, keep the last facts
            self.setWindowTitle(f"{self.windowTitle().split(' — ')[0]} — not updated: {exc}")
            self._timer.stop()
            return
        _fill(self.tree.invisibleRootItem(), self.shown)

    def value(self, *path: str) -> str | None:
        """The text shown at ``path`` (top-level key, then nested keys), None where nothing is
        shown; for tests and scripts."""
        item = self.tree.invisibleRootItem()
        for key in path:
            item = next(
                (item.child(i) for i in range(item.childCount()) if item.child(i).text(0) == key),
                None,
            )
            if item is None:
                return None
        return item.text(1)

    def copy(self) -> str:
        text = json.dumps(self.shown, indent=2, default=str, allow_nan=True)
        QtWidgets.QApplication.clipboard().setText(text)
        return text

    def closeEvent(self, event) -> None:
        self._timer.stop()
        super().closeEvent(event)


def _fill(parent: QtWidgets.QTreeWidgetItem, facts: dict) -> None:
    """Make ``parent``'s children show ``facts``: dicts nest, anything else is one line."""
    existing = {parent.child(i).text(0): parent.child(i) for i in range(parent.childCount())}
    for key, value in facts.items():
        key = str(key)
        item = existing.pop(key, None)
        if item is None:
            item = QtWidgets.QTreeWidgetItem(parent, [key, ""])
        if isinstance(value, dict) and value:
            item.setText(1, "")
            _fill(item, value)
        else:
            item.takeChildren()
            item.setText(1, one_line(value))
    for item in existing.values():
        parent.removeChild(item)
