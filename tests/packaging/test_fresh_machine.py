"""A fresh machine (issue 18 §1): what a user meets when the libraries Qt needs are missing.

- The window refuses in one line naming the missing library and the command that installs it,
  exit 2, never Qt's abort (imuscope.app.qt_preflight, called by ``imuscope``/``imuscope gui``).
- Every other command runs without Qt's libraries: PySide6, pyqtgraph and OpenGL unimportable.
- The test suite itself skips its GUI tests with that reason instead of an INTERNALERROR.
- packaging/install-system-packages.sh installs only what is missing, and where it cannot, says
  the exact command to run.

"Unimportable" is made real with a sitecustomize that fails those imports the way a machine
without libglib does; a missing xcb-plugin library with an ``ldd`` that reports it not found.
The real thing, on a minimal Debian 12, is in docs/fresh-machine.md.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from imuscope.app import qt_preflight

ROOT = Path(__file__).resolve().parents[2]
INSTALL_SCRIPT = ROOT / "packaging" / "install-system-packages.sh"
DEBIAN = Path("/etc/debian_version").exists() and shutil.which("apt-get") is not None

# What a machine without libglib does to `import PySide6`, and what it means for pyqtgraph and
# PyOpenGL (which load libGL); each attempt is noted in $QT_ATTEMPTS so a test can see it.
NO_QT_SITECUSTOMIZE = r"""
import os, sys

class _NoQtLibraries:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("PySide6", "shiboken6", "pyqtgraph", "OpenGL"):
            with open(os.environ["QT_ATTEMPTS"], "a") as attempts:
                attempts.write(name + "\n")
            raise ImportError("libglib-2.0.so.0: cannot open shared object file: No such file or directory",
                              name=name)
        return None

sys.meta_path.insert(0, _NoQtLibraries())
"""

# An ldd whose answer for Qt's xcb plugin is that of a machine without libxcb-icccm4.
LDD_WITHOUT_ICCCM = """#!/bin/sh
echo "	linux-vdso.so.1 (0x00007ffc3b5f2000)"
echo "	libQt6XcbQpa.so.6 => /somewhere/PySide6/Qt/lib/libQt6XcbQpa.so.6 (0x00007f0c1a400000)"
echo "	libxcb-icccm.so.4 => not found"
echo "	libc.so.6 => /lib/x86_64-linux-gnu/libc.so.6 (0x00007f0c19e00000)"
"""


def _executable(path: Path, text: str) -> Path:
    path.write_text(text)
    path.chmod(path.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return path


@pytest.fixture
def no_qt_env(tmp_path):
    """Environment for a subprocess on a machine whose Qt cannot load its libraries."""
    site = tmp_path / "no-qt-site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(NO_QT_SITECUSTOMIZE)
    attempts = tmp_path / "qt-attempts.txt"
    attempts.write_text("")
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(site), str(ROOT)]), QT_ATTEMPTS=str(attempts)
    )
    return env, attempts


@pytest.fixture
def no_icccm_env(tmp_path):
    """Environment for a subprocess on a machine whose xcb plugin lacks libxcb-icccm.so.4."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    _executable(bin_dir / "ldd", LDD_WITHOUT_ICCCM)
    env = dict(
        os.environ,
        PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}",
        PYTHONPATH=str(ROOT),
        DISPLAY=os.environ.get("DISPLAY", ":0"),
    )
    env.pop("QT_QPA_PLATFORM", None)
    return env


def _run(args, env, timeout=120, cwd=ROOT):
    return subprocess.run(
        args, check=False, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )


# --- the window's own check -------------------------------------------------------------------


def test_the_window_refuses_in_one_line_when_pyside6_cannot_load_its_libraries(no_qt_env):
    env, _ = no_qt_env
    result = _run([sys.executable, "-m", "app"], env)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr  # not pyqtgraph's "requires one of PyQt5…", no traceback
    assert "libglib-2.0.so.0" in lines[0]
    if DEBIAN:
        assert "apt-get install libglib2.0-0" in lines[0]


def test_the_window_refuses_in_one_line_when_the_xcb_plugin_lacks_a_library(no_icccm_env):
    result = _run([sys.executable, "-m", "app", "gui"], no_icccm_env)
    assert result.returncode == 2, result.stderr  # Qt's abort would be -6 (SIGABRT)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "xcb platform plugin" in lines[0] and "libxcb-icccm.so.4" in lines[0]
    if DEBIAN:
        assert "apt-get install libxcb-icccm4" in lines[0]


def test_ldd_lines_that_are_not_found_are_the_missing_libraries():
    listing = (
        "\tlinux-vdso.so.1 (0x00007ffd)\n"
        "\tlibxcb-icccm.so.4 => not found\n"
        "\tlibxcb.so.1 => /lib/x86_64-linux-gnu/libxcb.so.1 (0x00007f)\n"
        "\tlibxcb-cursor.so.0 => not found\n"
        "\tlibxcb-icccm.so.4 => not found\n"
    )
    assert qt_preflight.libraries_not_found(listing) == ["libxcb-icccm.so.4", "libxcb-cursor.so.0"]
    assert qt_preflight.libraries_not_found("\tlibc.so.6 => /lib/libc.so.6 (0x1)\n") == []


def _dpkg_package_of(path: str) -> str | None:
    real = os.path.realpath(path)
    for candidate in dict.fromkeys([path, real, real.removeprefix("/usr"), "/usr" + path]):
        found = subprocess.run(
            ["dpkg", "-S", candidate], check=False, capture_output=True, text=True
        )
        if found.returncode == 0:
            return found.stdout.split(":")[0].strip()
    return None


C_LIBRARY = (
    "linux-vdso",
    "ld-linux",
    "libc.so",
    "libm.so",
    "libdl.so",
    "libpthread.so",
    "librt.so",
)


@pytest.mark.skipif(
    shutil.which("dpkg") is None or shutil.which("ldd") is None, reason="needs dpkg and ldd"
)
def test_every_library_qt_loads_maps_to_the_debian_package_that_installs_it():
    """The command a user is told to run installs the library that was missing: for each library
    the xcb plugin and the window's PySide6 modules link, the map agrees with dpkg."""
    pyside = pytest.importorskip("PySide6")
    binaries = [
        qt_preflight.xcb_plugin_path(),
        *(Path(pyside.__file__).parent / f"{name}.abi3.so" for name in qt_preflight.WINDOW_MODULES),
    ]
    libraries = {}
    for binary in binaries:
        assert binary is not None and binary.is_file(), binary
        for line in subprocess.run(
            ["ldd", str(binary)], check=False, capture_output=True, text=True
        ).stdout.splitlines():
            name, _, rest = line.strip().partition(" => ")
            path = rest.split(" (")[0]
            if path.startswith("/") and "PySide6" not in path and "shiboken6" not in path:
                libraries[name] = path
    assert (
        "libxcb-icccm.so.4" in libraries and "libglib-2.0.so.0" in libraries
    )  # the two seen in issue 18
    wrong = {}
    for name, path in libraries.items():
        if name.startswith(C_LIBRARY):
            continue
        owner = _dpkg_package_of(path)
        if owner is not None and qt_preflight.debian_package_of(name) != owner:
            wrong[name] = (qt_preflight.debian_package_of(name), owner)
    assert not wrong, f"library: (our package, dpkg's) {wrong}"


def test_the_list_of_system_packages_holds_what_the_message_names():
    """Every package the preflight can name for the window is in the [run] list make run installs."""
    run_list = _packages_of(ROOT / "packaging" / "system-packages-debian.txt", "run")
    for library in (
        "libglib-2.0.so.0",
        "libEGL.so.1",
        "libfontconfig.so.1",
        "libxcb-icccm.so.4",
        "libxcb-cursor.so.0",
        "libxkbcommon-x11.so.0",
        "libX11-xcb.so.1",
        "libdbus-1.so.3",
    ):
        assert qt_preflight.debian_package_of(library) in run_list, library


def _packages_of(list_file: Path, section: str) -> set[str]:
    packages, current = set(), None
    for line in list_file.read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith("["):
            current = line.strip("[]")
        elif current == section:
            packages.add(line.split()[0])
    return packages


# --- the command line without Qt --------------------------------------------------------------

CLI_WITHOUT_QT = r"""
import importlib, pkgutil, sys
import imuscope.app.commands
from imuscope.app.cli import main

for info in pkgutil.iter_modules(imuscope.app.commands.__path__):
    if info.name != "gui":
        importlib.import_module("imuscope.app.commands." + info.name)
log, out, recorded = sys.argv[1:4]
for arguments in (["info", log], ["info", log, "--json"], ["devices"], ["engines"],
                  ["record", recorded, "--seconds", "1"], ["process", log, "--out", out, "--json"],
                  ["markers", log]):
    status = main(arguments)
    assert status == 0, (arguments, status)
print("all ran")
"""


def test_every_command_but_the_window_runs_without_qt(no_qt_env, tmp_path, write_sim_log):
    env, attempts = no_qt_env
    log = write_sim_log(tmp_path / "walk.csv", "walk", 6.0, seed=3)
    result = _run(
        [
            sys.executable,
            "-c",
            CLI_WITHOUT_QT,
            str(log),
            str(tmp_path / "out.csv"),
            str(tmp_path / "recorded.csv"),
        ],
        env,
        timeout=240,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "all ran" in result.stdout
    assert attempts.read_text() == "", f"imported without need: {attempts.read_text()}"
    assert (tmp_path / "out.csv").stat().st_size > 0 and (
        tmp_path / "recorded.csv"
    ).stat().st_size > 0


# --- the test suite without Qt ----------------------------------------------------------------

# GUI modules (marked gui), modules that import imuscope.app.gui after importorskip("pyqtgraph"), and one
# without Qt at all.
SUITE_SAMPLE = [
    "tests/app/gui/test_gui_window.py",
    "tests/app/gui/test_gui_buffers.py",
    "tests/app/gui/test_gui_display_frame.py",
    "tests/core/test_frames.py",
]


def _pytest_summary(result) -> str:
    return result.stdout.strip().splitlines()[-1] if result.stdout.strip() else ""


def test_the_suite_skips_gui_tests_when_pyside6_cannot_load(no_qt_env):
    env, _ = no_qt_env
    result = _run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", *SUITE_SAMPLE],
        env,
        timeout=600,
    )
    output = result.stdout + result.stderr
    assert "INTERNALERROR" not in output and "Fatal Python error" not in output
    assert result.returncode == 0, output[-3000:]
    summary = _pytest_summary(result)
    assert "passed" in summary and "skipped" in summary and "error" not in summary, summary
    assert "libglib-2.0.so.0" in output  # the skip reason names the missing library
    for module in ("test_gui_window.py", "test_gui_buffers.py", "test_gui_display_frame.py"):
        assert any(line.startswith("SKIPPED") and module in line for line in output.splitlines()), (
            module
        )


def test_a_test_module_that_imports_qt_at_its_top_is_skipped_not_an_error(no_qt_env, tmp_path):
    """No module of the suite does it today; the next one will not end the run in an error."""
    env, _ = no_qt_env
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "conftest.py").write_text(
        "from tests.conftest import *  # noqa: F401,F403 (the hooks)\n"
    )
    (suite / "test_imports_qt.py").write_text(
        "import pyqtgraph\n\n\ndef test_plots():\n    assert pyqtgraph\n"
    )
    (suite / "test_plain.py").write_text("def test_sum():\n    assert 1 + 1 == 2\n")
    result = _run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", str(suite)],
        env,
        cwd=suite,
    )
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-3000:]
    assert _pytest_summary(result).startswith("1 passed, 1 skipped"), output[-2000:]
    assert "test_imports_qt.py" in output and "libglib-2.0.so.0" in output


def test_the_suite_skips_gui_tests_when_the_xcb_plugin_lacks_a_library(no_icccm_env):
    result = _run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-rs",
            "-p",
            "no:cacheprovider",
            "tests/app/gui/test_gui_window.py",
            "tests/core/test_frames.py",
        ],
        no_icccm_env,
        timeout=600,
    )
    output = result.stdout + result.stderr
    assert "Fatal Python error" not in output and "INTERNALERROR" not in output
    assert result.returncode == 0, output[-3000:]
    summary = _pytest_summary(result)
    assert "passed" in summary and "skipped" in summary, summary
    assert "libxcb-icccm.so.4" in output


# --- packaging/install-system-packages.sh -----------------------------------------------------

FAKE_DPKG_QUERY = """#!/bin/sh
# the real one's output for the packages it knows; $FAKE_MISSING are not installed
shift 2
for package in "$@"; do
  case " $FAKE_MISSING " in *" $package "*) echo "dpkg-query: no packages found matching $package" >&2 ;;
    *) echo "$package ii " ;; esac
done
"""
FAKE_APT_GET = '#!/bin/sh\necho "apt-get $*" >> "$CALLS"\n'
FAKE_ID = '#!/bin/sh\necho "$FAKE_UID"\n'
FAKE_SUDO = """#!/bin/sh
echo "sudo $*" >> "$CALLS"
[ "$1" = -n ] && exit "$FAKE_SUDO_N"
exec "$@"
"""


@pytest.fixture
def fake_system(tmp_path):
    """``run(what, uid, missing, sudo_n=None)``: the install script on a fake Debian (its own
    PATH: dpkg-query, apt-get, id and optionally sudo are fakes); returns (result, calls)."""
    bin_dir = tmp_path / "fakebin"
    bin_dir.mkdir()
    for tool in ("sh", "awk", "dirname", "tr", "env", "cat"):
        (bin_dir / tool).symlink_to(shutil.which(tool))
    _executable(bin_dir / "dpkg-query", FAKE_DPKG_QUERY)
    _executable(bin_dir / "apt-get", FAKE_APT_GET)
    _executable(bin_dir / "id", FAKE_ID)
    calls = tmp_path / "calls.txt"

    def run(what, uid, missing, sudo_n=None):
        sudo = bin_dir / "sudo"
        if sudo_n is None:
            sudo.unlink(missing_ok=True)
        else:
            _executable(sudo, FAKE_SUDO)
        calls.write_text("")
        env = {
            "PATH": str(bin_dir),
            "FAKE_MISSING": " ".join(missing),
            "FAKE_UID": str(uid),
            "FAKE_SUDO_N": str(sudo_n),
            "CALLS": str(calls),
        }
        result = subprocess.run(
            [str(bin_dir / "sh"), str(INSTALL_SCRIPT), what],
            check=False,
            env=env,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=30,
        )
        return result, calls.read_text().splitlines()

    return run


def test_nothing_missing_means_nothing_run_and_nothing_said(fake_system):
    result, calls = fake_system("test", uid=0, missing=[])
    assert result.returncode == 0 and result.stdout == "" and result.stderr == ""
    assert calls == []


def test_as_root_it_updates_once_then_installs_only_what_is_missing(fake_system):
    result, calls = fake_system("run", uid=0, missing=["libxcb-icccm4", "libglib2.0-0", "xvfb"])
    assert result.returncode == 0, result.stderr
    assert calls == [
        "apt-get update -qq",
        "apt-get install -y -qq --no-install-recommends libglib2.0-0 libxcb-icccm4",
    ]  # no xvfb for run
    result, calls = fake_system("test", uid=0, missing=["xvfb", "xauth"])
    assert calls[-1] == "apt-get install -y -qq --no-install-recommends xvfb xauth"


def test_as_a_user_it_says_why_then_uses_sudo(fake_system):
    result, calls = fake_system("run", uid=1000, missing=["libxcb-icccm4"], sudo_n=0)
    assert result.returncode == 0, result.stderr
    assert "sudo" in result.stdout and "libxcb-icccm4" in result.stdout
    assert calls == [
        "sudo -n true",
        "sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq",
        "apt-get update -qq",
        "sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends libxcb-icccm4",
        "apt-get install -y -qq --no-install-recommends libxcb-icccm4",
    ]


def test_a_user_without_sudo_gets_the_exact_command(fake_system):
    result, calls = fake_system("run", uid=1000, missing=["libxcb-icccm4", "libegl1"])
    assert result.returncode == 1
    assert (
        "su -c 'apt-get update && apt-get install -y --no-install-recommends libegl1 libxcb-icccm4'"
        in result.stderr
    )
    assert calls == []


def test_sudo_that_needs_a_password_without_a_terminal_gets_the_exact_command(fake_system):
    result, calls = fake_system("test", uid=1000, missing=["xvfb"], sudo_n=1)
    assert result.returncode == 1
    assert (
        "sudo sh -c 'apt-get update && apt-get install -y --no-install-recommends xvfb'"
        in result.stderr
    )
    assert calls == ["sudo -n true"]  # asked whether it may, installed nothing


def test_a_system_without_apt_gets_the_list_and_stops(fake_system, tmp_path):
    (tmp_path / "fakebin" / "apt-get").unlink()
    (tmp_path / "fakebin" / "dpkg-query").unlink()
    result, _ = fake_system("run", uid=0, missing=[])
    assert result.returncode == 1
    assert "libxcb-icccm4" in result.stderr and "no dpkg-query/apt-get" in result.stderr


def test_a_failed_venv_says_what_to_install_and_leaves_no_half_venv(tmp_path):
    venv = tmp_path / "venv"
    python = _executable(
        tmp_path / "python-without-venv",
        f'#!/bin/sh\nmkdir -p "{venv}/bin"\necho "ensurepip is not available" >&2\nexit 1\n',
    )
    result = _run(
        ["make", "--no-print-directory", "venv", f"PYTHON={python}", f"VENV={venv}"],
        dict(os.environ),
        timeout=60,
    )
    assert result.returncode != 0
    assert "sudo apt-get install python3-venv" in result.stderr
    assert not venv.exists()  # the next make starts again instead of using a venv without pip
