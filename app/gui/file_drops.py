"""Files and folders dropped on the window (or given on the command line): logs to replay, a
setup file, a calibration file; a folder lists the logs in it (subfolders too).

A part of the window (``imuscope.app.gui.session``): logs go to ``Session.open_requested``; a setup and
a calibration file to the functions it is given (the tuning part's, the device tools').

A CSV no reader recognises opens the import dialog (``imuscope.app.gui.import_dialog``); the column map
made there goes with the path into ``Session.column_maps`` (the replay reads the file with it)
and is remembered for files with the same header line (``imuscope.app.column_maps``): a later one loads
directly, the banner naming the mapping used. Cancel leaves the window as it was.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pyqtgraph.Qt import QtCore, QtWidgets


@dataclass
class MappingUsed:
    """A column map a CSV is read with (``record``: the column-map JSON) and where it came from, in words."""

    record: dict
    how: str


class FileDropsPart(QtCore.QObject):
    """What a drop (or the command line) asks for, sorted and sent where it belongs."""

    dialog_opened = QtCore.Signal(object)  # the ImportDialog about to run (tests drive it)

    def __init__(self, session, parent, import_setup, import_calibration):
        super().__init__(parent)
        self.session, self.import_setup, self.import_calibration = (
            session,
            import_setup,
            import_calibration,
        )
        session.mapping_change_requested.connect(self.change_mapping)

    @staticmethod
    def local_paths(mime) -> list[str]:
        if not mime.hasUrls():
            return []
        return [url.toLocalFile() for url in mime.urls() if url.isLocalFile()]

    def drag_enter(self, event) -> None:
        if self.local_paths(event.mimeData()):
            event.acceptProposedAction()
        else:
            event.ignore()

    def drag_move(self, event) -> None:
        if self.local_paths(event.mimeData()):
            event.acceptProposedAction()

    def drop(self, event) -> None:
        paths = self.local_paths(event.mimeData())
        if not paths:
            event.ignore()
            return
        event.acceptProposedAction()
        self.open_paths(paths)

    @staticmethod
    def _is_setup_file(path) -> bool:
        """A JSON file marked as an imuscope setup (anything unreadable is left to the calibration import)."""
        from imuscope.app.setup_file import is_setup
        from imuscope.core.errors import LogFormatError
        from imuscope.core.files.jsonio import load_json_file

        try:
            return is_setup(load_json_file(path))
        except LogFormatError:
            return False

    def open_paths(self, paths) -> None:
        """Files and folders dropped or given on the command line. A file is opened whatever it
        is (a bad one gets its error); from a folder (subfolders too) only the files a log reader
        recognises are listed, so a dataset folder with its README and licences opens cleanly."""
        from imuscope.core.logs.folders import (
            logs_in_folder,
        )  # the log readers load when first needed, not at start-up

        from imuscope.app.column_maps import load_saved_maps

        files, skipped, stopped, to_map = [], [], [], []
        saved = load_saved_maps()
        for path in paths:
            if Path(path).is_dir():
                logs, others, stopped_early = logs_in_folder(path)
                files += logs
                # a CSV of a folder whose header has a remembered mapping is a log too
                mapped = [
                    str(Path(path) / name)
                    for name in others
                    if self._use_saved_mapping(Path(path) / name, saved)
                ]
                files += mapped
                others = [name for name in others if str(Path(path) / name) not in mapped]
                logs += mapped
                skipped += others
                if stopped_early:
                    stopped.append(str(path))
                if not logs:
                    unknown_csvs = [
                        name for name in others[:50] if self._needs_mapping(Path(path) / name)
                    ]
                    hint = (
                        f"; to read {unknown_csvs[0]} and its like, drop that file: the import dialog maps its "
                        "columns, and the folder's files with its header are then read with that mapping"
                        if unknown_csvs
                        else ""
                    )
                    self.session.banner.show_message(
                        f"No logs in {path}: none of the {len(others)} files looked at is "
                        f"in a supported format{hint}",
                        "error",
                    )
            elif str(path).lower().endswith(".json"):  # a setup or a calibration file, not a log
                if self._is_setup_file(path):
                    self.import_setup(path)
                else:
                    self.import_calibration(path)
            elif self._needs_mapping(path):
                if self._use_saved_mapping(path, saved):
                    files.append(path)
                else:
                    to_map.append(path)
            else:
                files.append(path)
        if files:
            self.session.open_requested.emit(files)
        if (
            to_map
        ):  # after the drop event has returned: a modal dialog inside it holds the drag source
            QtCore.QTimer.singleShot(0, lambda: self._map_then_open(to_map))
        notes = []
        if skipped and files:
            shown = ", ".join(skipped[:3]) + (
                f" and {len(skipped) - 3} more" if len(skipped) > 3 else ""
            )
            plural = "s that are" if len(skipped) > 1 else " that is"
            notes.append(f"skipped {len(skipped)} file{plural} not a log: {shown}")
        if stopped:
            notes.append(
                f"stopped early in {', '.join(stopped)}: too many files (drop a smaller folder for the rest)"
            )
        if notes:
            before = self.session.status.currentMessage()
            self.session.status.showMessage(" · ".join(([before] if before else []) + notes), 10000)

    # --- CSVs in no known format: a column map -----------------------------------------------
    @staticmethod
    def _needs_mapping(path) -> bool:
        """A text file no reader recognises (a binary one, a missing one: its reader says why)."""
        from imuscope.core.errors import LogFormatError
        from imuscope.core.logs import detect_format

        if not Path(path).is_file():
            return False
        try:
            detect_format(path)
        except LogFormatError as exc:
            return exc.problem.startswith("unknown log format")
        return False

    def _use_saved_mapping(self, path, saved) -> bool:
        """Whether a remembered mapping (of ``saved``) is for the header of ``path``, a CSV in no
        known format; if so it goes into ``Session.column_maps``."""
        from imuscope.app.column_maps import saved_map_for, store_path

        if not saved or not self._needs_mapping(path):
            return False
        entry = saved_map_for(path, saved=saved)
        if entry is None:
            return False
        self.session.column_maps[str(Path(path).expanduser())] = MappingUsed(
            entry.record, f"the mapping saved for its header in {store_path()}"
        )
        return True

    def _map_then_open(self, paths) -> None:
        """The import dialog for each CSV (one made for the first serves a second of the same
        header); those given a mapping are opened."""
        from imuscope.app.column_maps import load_saved_maps

        accepted = []
        for path in paths:
            if self._use_saved_mapping(path, load_saved_maps()) or self.ask_mapping(path):
                accepted.append(path)
        if accepted:
            self.session.open_requested.emit(accepted)

    def ask_mapping(self, path, initial: dict | None = None) -> bool:
        """The import dialog for ``path``; on OK its mapping is used and remembered (False: cancelled)."""
        from imuscope.app.column_maps import remember_map
        from imuscope.app.gui.import_dialog import ImportDialog
        from imuscope.core.errors import LogFormatError

        try:
            dialog = ImportDialog(path, self.session.dialog_parent, initial=initial)
        except LogFormatError as exc:  # unreadable after all: the replay names the problem
            self.session.banner.show_message(f"Cannot import {Path(path).name}: {exc}", "error")
            return False
        self.dialog_opened.emit(dialog)
        if dialog.exec() != QtWidgets.QDialog.DialogCode.Accepted or dialog.mapping is None:
            return False
        record = dialog.mapping
        how = "the mapping made in the import dialog"
        try:
            store = remember_map(dialog.header_line(record), record)
        except OSError as exc:
            store = None
            how += f" (not remembered: {exc.strerror or exc})"
        if store is not None:
            how += f", remembered for its header in {store}"
        self.session.column_maps[str(Path(path).expanduser())] = MappingUsed(record, how)
        return True

    def change_mapping(self, path) -> None:
        """The banner's "Change the mapping…": the dialog on the mapping in use, then the log read again."""
        used = self.session.column_maps.get(str(path))
        if self.ask_mapping(path, initial=used.record if used else None):
            self.session.open_requested.emit([str(path)])

    def open_recent(self, path) -> None:
        """File → Recent files: a CSV in no known format with its remembered mapping (or the dialog)."""
        from imuscope.app.column_maps import load_saved_maps

        if self._needs_mapping(path) and not self._use_saved_mapping(path, load_saved_maps()):
            self._map_then_open([str(path)])
            return
        self.session.open_requested.emit([str(path)])

    def open_dialog(self) -> None:
        """File → Open…: the files chosen, opened as if dropped (an unknown CSV: the import dialog)."""
        from imuscope.app.gui.replay_mode import LOG_PATTERNS

        paths, _ = QtWidgets.QFileDialog.getOpenFileNames(
            self.session.dialog_parent, "Open logs", str(Path.home()), LOG_PATTERNS
        )
        if paths:
            self.open_paths(paths)

    def open_folder_dialog(self) -> None:
        folder = QtWidgets.QFileDialog.getExistingDirectory(
            self.session.dialog_parent, "Open the logs in a folder", str(Path.home())
        )
        if folder:
            self.open_paths([folder])
