"""The files of a multi-file export, whether a folder or a zip of it, read the same way.

Phone apps and IMU tools export one recording as several CSV files (one per sensor) in a folder,
often zipped. :class:`ExportFiles` lists the files (relative paths with ``/``) and reads one as
text, so a reader never cares which of the two it was given. Zip members are size-checked
before they are read (no zip bomb fills the memory) and never extracted to disk.
"""

from __future__ import annotations

import os
import zipfile
import zlib
from pathlib import Path

from imuscope.core.errors import LogFormatError

MAX_MEMBER_BYTES = 1 << 30  # 1 GiB of text per sensor file: days of 100 Hz rows
MAX_LISTED_FILES = 5000
MAX_DEPTH = 4  # mav0/imu0/data.csv under the folder given, and one level more


class ExportFiles:
    """The files under a folder or in a zip. ``names``: relative paths, sorted, ``/``-separated."""

    def __init__(self, path):
        self.path = os.fspath(path)
        self.is_zip = not os.path.isdir(self.path)
        if self.is_zip:
            try:
                self._zip = zipfile.ZipFile(self.path)
                infos = [i for i in self._zip.infolist() if not i.is_dir()][:MAX_LISTED_FILES]
            except Exception as exc:  # noqa: BLE001 — zipfile raises IndexError, NotImplementedError… on bad bytes
                raise LogFormatError(
                    self.path, f"unreadable zip file ({type(exc).__name__}: {exc})"[:300]
                ) from exc
            self._infos = {i.filename: i for i in infos if not _hidden(i.filename)}
            self.names = sorted(self._infos)
        else:
            names = []
            root = Path(self.path)
            for folder, dirs, files in os.walk(root):
                depth = len(Path(folder).relative_to(root).parts)
                dirs[:] = (
                    sorted(d for d in dirs if not d.startswith(".")) if depth < MAX_DEPTH else []
                )
                names += [
                    (Path(folder) / f).relative_to(root).as_posix()
                    for f in files
                    if not f.startswith(".")
                ]
                if len(names) > MAX_LISTED_FILES:
                    break
            self.names = sorted(names)

    def find(self, basename: str, under: str | None = None) -> list[str]:
        """The names whose last part is ``basename`` (case-insensitive), optionally below ``under``."""
        wanted = basename.lower()
        return [
            n
            for n in self.names
            if n.rsplit("/", 1)[-1].lower() == wanted and (under is None or n.startswith(under))
        ]

    def where(self, name: str) -> str:
        """How a member is named in messages: ``folder/name`` or ``archive.zip!name``."""
        return f"{self.path}!{name}" if self.is_zip else os.path.join(self.path, name)

    def read_bytes(self, name: str) -> bytes:
        if self.is_zip:
            info = self._infos[name]
            if info.file_size > MAX_MEMBER_BYTES:
                raise LogFormatError(
                    self.where(name),
                    f"member of {info.file_size} bytes is beyond {MAX_MEMBER_BYTES}",
                )
            try:
                with self._zip.open(info) as member:
                    data = member.read(MAX_MEMBER_BYTES + 1)
            except (
                zipfile.BadZipFile,
                zlib.error,
                OSError,
                RuntimeError,
                ValueError,
                EOFError,
                NotImplementedError,
            ) as exc:
                raise LogFormatError(self.where(name), f"unreadable zip member ({exc})") from exc
            if len(data) > MAX_MEMBER_BYTES:
                raise LogFormatError(self.where(name), "member expands beyond its declared size")
            return data
        from imuscope.core.logs.textio import read_head

        return read_head(os.path.join(self.path, name), MAX_MEMBER_BYTES)

    def read_text(self, name: str) -> str:
        return self.read_bytes(name).decode("utf-8", errors="replace").lstrip("\ufeff")

    def head_text(self, name: str, size: int = 4096) -> str:
        """The start of a member as text (for telling formats apart)."""
        if self.is_zip:
            info = self._infos[name]
            try:
                with self._zip.open(info) as member:
                    data = member.read(size)
            except (
                zipfile.BadZipFile,
                zlib.error,
                OSError,
                RuntimeError,
                ValueError,
                EOFError,
                NotImplementedError,
            ) as exc:
                raise LogFormatError(self.where(name), f"unreadable zip member ({exc})") from exc
        else:
            from imuscope.core.logs.textio import read_head

            try:
                data = read_head(os.path.join(self.path, name), size)
            except LogFormatError:
                return ""
        return data.decode("utf-8", errors="replace").lstrip("\ufeff")

    def close(self) -> None:
        if self.is_zip:
            self._zip.close()


def _hidden(name: str) -> bool:
    return any(part.startswith(".") or part == "__MACOSX" for part in name.split("/"))
