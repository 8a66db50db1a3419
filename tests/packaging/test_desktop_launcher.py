"""The desktop launcher: `make install-desktop` installs an entry that starts this checkout's
imuscope, with its icon, and hands the files it is given to the window as logs to replay."""

from __future__ import annotations

import configparser
import os
import shlex
import struct
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _install(tmp_path) -> Path:
    data = tmp_path / "share"
    env = {**os.environ, "XDG_DATA_HOME": str(data), "HOME": str(tmp_path)}
    result = subprocess.run(
        ["sh", str(ROOT / "packaging" / "install-desktop.sh"), str(ROOT)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    return data


def _entry(data: Path) -> dict:
    parser = configparser.ConfigParser(interpolation=None)
    parser.optionxform = str  # keys are case-sensitive in desktop entries
    parser.read(data / "applications" / "imuscope.desktop", encoding="utf-8")
    return dict(parser["Desktop Entry"])


def test_the_installed_launcher_starts_this_checkouts_imuscope(tmp_path):
    entry = _entry(_install(tmp_path))
    assert entry["Type"] == "Application" and entry["Terminal"] == "false"
    command = shlex.split(entry["Exec"])
    assert command[-1] == "%F"  # files opened with the launcher are passed on
    venv_imuscope = ROOT / ".venv" / "bin" / "imuscope"
    if venv_imuscope.exists():
        assert command[0] == str(venv_imuscope)
    # the command it runs is imuscope (--version: no window needed)
    executable = (
        command[0] if os.path.isabs(command[0]) else str(Path(sys.executable).with_name(command[0]))
    )
    result = subprocess.run([executable, "--version"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and result.stdout.startswith("imuscope ")
    # the window identifies itself by the same name, so the desktop groups it under the launcher
    gui_source = (ROOT / "app" / "commands" / "gui.py").read_text()
    assert entry["StartupWMClass"] == "imuscope" and 'setDesktopFileName("imuscope")' in gui_source


def test_the_launcher_icon_is_installed_where_the_entry_looks_for_it(tmp_path):
    data = _install(tmp_path)
    assert _entry(data)["Icon"] == "imuscope"
    png = (data / "icons" / "hicolor" / "256x256" / "apps" / "imuscope.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", png[16:24])  # IHDR
    assert (width, height) == (256, 256)
    svg = (data / "icons" / "hicolor" / "scalable" / "apps" / "imuscope.svg").read_text()
    assert "<svg" in svg


def test_files_given_to_the_launcher_reach_the_window_as_logs(monkeypatch):
    import imuscope.app.commands.gui
    from imuscope.app.cli import main

    opened = []
    monkeypatch.setattr(
        imuscope.app.commands.gui, "run", lambda args: opened.append(args.files) or 0
    )
    assert main(["/data/walk.csv", "/data/run 2.csv.gz"]) == 0  # what Exec=… %F expands to
    assert opened == [["/data/walk.csv", "/data/run 2.csv.gz"]]
