"""core/ runs headless: importing every core module with Qt, pyqtgraph and OpenGL blocked works."""

import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

BLOCK_GUI = r"""
import importlib, pkgutil, sys
class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('PySide6', 'PyQt5', 'PyQt6', 'pyqtgraph', 'OpenGL', 'shiboken6'):
            raise ImportError(f'core must not import {name}')
sys.meta_path.insert(0, Blocker())
import core
for info in pkgutil.walk_packages(core.__path__, 'core.'):
    importlib.import_module(info.name)
print('ok', len(sys.modules))
"""


def test_core_imports_without_any_gui_module():
    result = subprocess.run([sys.executable, "-c", BLOCK_GUI], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("ok")


def test_cli_help_and_version_are_fast_and_do_not_load_qt():
    code = ("import sys; from app.cli import main\n"
            "try:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
            "assert not any(m.startswith(('PySide6', 'pyqtgraph', 'OpenGL', 'scipy', 'usb')) for m in sys.modules), "
            "sorted(m for m in sys.modules if m.startswith(('PySide6','pyqtgraph','OpenGL','scipy','usb')))")
    started = time.monotonic()
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "imuscope 0." in result.stdout
    help_run = subprocess.run([sys.executable, "-m", "app", "--help"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert help_run.returncode == 0 and "calibrate" in help_run.stdout and "process" in help_run.stdout
    assert time.monotonic() - started < 10.0  # two interpreter starts; Qt alone would take longer
