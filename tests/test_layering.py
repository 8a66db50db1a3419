"""Layering: core/ runs headless (every core module imports with Qt, pyqtgraph and OpenGL
blocked), and the estimators and file formats never reach into the device layer."""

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
import imuscope.core
for info in pkgutil.walk_packages(imuscope.core.__path__, 'imuscope.core.'):
    importlib.import_module(info.name)
print('ok', len(sys.modules))
"""


def test_core_imports_without_any_gui_module():
    result = subprocess.run(
        [sys.executable, "-c", BLOCK_GUI], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("ok")


# Maths and formats: they describe and estimate; devices apply. Only the reader, the recorder and
# the device backends themselves may import imuscope.core.devices.
MODEL_PACKAGES = (
    "imuscope.core.calibration",
    "imuscope.core.fusion",
    "imuscope.core.logs",
    "imuscope.core.motion.zupt",
    "imuscope.core.motion.integration",
    "imuscope.core.motion.gait",
    "imuscope.core.motion.pipeline",
    "imuscope.core.logs.results",
    "imuscope.core.logs.results_csv",
    "imuscope.core.calibration.profiles",
)

BLOCK_DEVICES = r"""
import importlib, pkgutil, sys
class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name == 'imuscope.core.devices' or name.startswith('imuscope.core.devices.'):
            raise ImportError(f'{name} imported by a model module')
sys.meta_path.insert(0, Blocker())
for package in sys.argv[1:]:
    module = importlib.import_module(package)
    for info in pkgutil.walk_packages(getattr(module, '__path__', []), package + '.'):
        importlib.import_module(info.name)
print('ok')
"""


def test_estimators_and_formats_do_not_import_the_device_layer():
    result = subprocess.run(
        [sys.executable, "-c", BLOCK_DEVICES, *MODEL_PACKAGES],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_cli_help_and_version_are_fast_and_do_not_load_qt():
    code = (
        "import sys; from imuscope.app.cli import main\n"
        "try:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
        "assert not any(m.startswith(('PySide6', 'pyqtgraph', 'OpenGL', 'scipy', 'usb')) for m in sys.modules), "
        "sorted(m for m in sys.modules if m.startswith(('PySide6','pyqtgraph','OpenGL','scipy','usb')))"
    )
    started = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert "imuscope 0." in result.stdout
    help_run = subprocess.run(
        [sys.executable, "-m", "app", "--help"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (
        help_run.returncode == 0 and "calibrate" in help_run.stdout and "process" in help_run.stdout
    )
    assert time.monotonic() - started < 10.0  # two interpreter starts; Qt alone would take longer


def test_the_import_linter_contracts_hold():
    """pyproject.toml's [tool.importlinter] contracts, every import statement (inside functions too)."""
    lint_imports = Path(sys.executable).with_name("lint-imports")
    assert lint_imports.exists(), "import-linter is in the test extra: pip install -e '.[test]'"
    result = subprocess.run(
        [str(lint_imports)], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


def test_no_test_module_imports_another_test_module():
    """Shared helpers live in tests/support/ (or conftest fixtures), never in another test file."""
    import re

    tests = Path(__file__).resolve().parent
    pattern = re.compile(r"^\s*(from|import)\s+(tests\.(\w+\.)*)?(test_\w+|conftest)\b", re.M)
    offenders = [
        f"{path.relative_to(tests)}: {match.group(0).strip()}"
        for path in sorted(tests.rglob("*.py"))
        for match in pattern.finditer(path.read_text(encoding="utf-8"))
    ]
    assert offenders == []
