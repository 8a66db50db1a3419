"""The wheel: one top-level name (``imuscope``), pure Python when nothing is compiled, the icons
inside, and every package of the tree listed in pyproject.toml."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_every_package_is_listed_in_pyproject():
    listed = set(
        tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {
        "imuscope." + ".".join(init.parent.relative_to(ROOT).parts)
        for root in ("core", "app")
        for init in (ROOT / root).rglob("__init__.py")
    }
    assert found - listed == set(), "add these to [tool.setuptools] packages in pyproject.toml"


def test_nothing_imports_the_old_top_level_names():
    import imuscope.app.cli  # noqa: F401  (imports the command line and, through it, the core)

    assert "core" not in sys.modules and "app" not in sys.modules


def test_wheel_installs_one_namespace(tmp_path):
    if importlib.util.find_spec("build") is None:
        pytest.skip(
            "the `build` package is not installed (pip install build; it is in the test extra)"
        )
    source = tmp_path / "src"
    shutil.copytree(
        ROOT,
        source,
        ignore=shutil.ignore_patterns(
            ".git",
            ".venv*",
            "build",
            "dist",
            "*.egg-info",
            "__pycache__",
            "*.so",
            "tests",
            "benchmarks",
        ),
    )
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "build",
            "--wheel",
            "--no-isolation",
            "--outdir",
            str(tmp_path / "dist"),
            str(source),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    if result.returncode and "Missing dependencies" in result.stdout + result.stderr:
        pytest.skip(
            "the build backend this venv has is older than pyproject.toml asks: "
            + result.stdout[-300:]
        )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top = {name.split("/")[0] for name in names}
    assert {name for name in top if not name.endswith(".dist-info")} == {"imuscope"}
    assert "imuscope/assets/imuscope.svg" in names and "imuscope/app/cli.py" in names
    if not any((ROOT / "core").rglob("*.c")):
        assert wheel.name.endswith("-py3-none-any.whl"), wheel.name
    assert not [name for name in names if name.endswith((".c", ".h"))]
