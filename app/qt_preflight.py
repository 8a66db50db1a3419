"""Can Qt start a window here? Asked before the QApplication exists.

A machine without a library Qt needs otherwise ends in Qt's abort ("Fatal Python error: Aborted",
after a misleading "xcb-cursor0 … is needed") or in pyqtgraph's "requires one of PyQt5, PyQt6,
PySide2 or PySide6". This module names the missing library and the command that installs it, in
one line, so ``imuscope`` can exit 2 instead, and the test suite can skip its GUI tests with that
reason. Three checks, in order:

1. PySide6's modules import (a missing ``libglib-2.0.so.0``, ``libEGL.so.1`` … fails here);
2. Qt's xcb platform plugin finds every library it links (``ldd`` on ``libqxcb.so``, which
   lists its whole dependency tree, libQt6XcbQpa's included: a ``not found`` line is a library
   the plugin will fail on);
3. there is a display to open the window on.

Only the GUI imports this; no other command needs Qt's libraries.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

# The PySide6 modules the window uses (pyqtgraph's plots and its OpenGL view).
WINDOW_MODULES = ("QtCore", "QtGui", "QtWidgets", "QtOpenGL", "QtOpenGLWidgets")

# Library file → the Debian/Ubuntu package that installs it, for every library PySide6 and the xcb
# plugin load beyond the C library (checked with `dpkg -S` on Debian 12; tests/packaging/test_fresh_machine.py
# checks them again wherever dpkg knows them). libxcb-NAME.so.N follows the rule in
# debian_package_of().
DEBIAN_PACKAGE_OF_LIBRARY = {
    "libglib-2.0.so.0": "libglib2.0-0",
    "libgthread-2.0.so.0": "libglib2.0-0",
    "libgobject-2.0.so.0": "libglib2.0-0",
    "libEGL.so.1": "libegl1",
    "libGL.so.1": "libgl1",
    "libGLX.so.0": "libglx0",
    "libOpenGL.so.0": "libopengl0",
    "libGLdispatch.so.0": "libglvnd0",
    "libfontconfig.so.1": "libfontconfig1",
    "libfreetype.so.6": "libfreetype6",
    "libdbus-1.so.3": "libdbus-1-3",
    "libX11.so.6": "libx11-6",
    "libX11-xcb.so.1": "libx11-xcb1",
    "libXau.so.6": "libxau6",
    "libXdmcp.so.6": "libxdmcp6",
    "libXrender.so.1": "libxrender1",
    "libXi.so.6": "libxi6",
    "libSM.so.6": "libsm6",
    "libICE.so.6": "libice6",
    "libxkbcommon.so.0": "libxkbcommon0",
    "libxkbcommon-x11.so.0": "libxkbcommon-x11-0",
    "libxcb.so.1": "libxcb1",
    "libpng16.so.16": "libpng16-16",
    "libz.so.1": "zlib1g",
    "libexpat.so.1": "libexpat1",
    "libbrotlidec.so.1": "libbrotli1",
    "libbrotlicommon.so.1": "libbrotli1",
    "libpcre2-8.so.0": "libpcre2-8-0",
    "libzstd.so.1": "libzstd1",
    "liblz4.so.1": "liblz4-1",
    "libbsd.so.0": "libbsd0",
    "libmd.so.0": "libmd0",
    "libgcrypt.so.20": "libgcrypt20",
    "libsystemd.so.0": "libsystemd0",
    "libstdc++.so.6": "libstdc++6",
    "libgssapi_krb5.so.2": "libgssapi-krb5-2",
    "libcap.so.2": "libcap2",
    "libgpg-error.so.0": "libgpg-error0",
    "liblzma.so.5": "liblzma5",
    "libgcc_s.so.1": "libgcc-s1",
}

_MISSING_IN_IMPORT_ERROR = re.compile(r"([\w.+-]+\.so(?:\.\d+)*): cannot open shared object file")
_NOT_FOUND_IN_LDD = re.compile(r"^\s*(\S+)\s+=>\s+not found", re.MULTILINE)
_XCB_LIBRARY = re.compile(r"^lib(xcb-[a-z-]+)\.so\.(\d+)$")


def window_problem() -> str | None:
    """None when Qt can open the window here; else one line naming what is missing and the
    command that installs it."""
    return import_problem() or xcb_plugin_problem() or display_problem()


def import_problem() -> str | None:
    """One line when PySide6's window modules cannot be imported (a library they link is
    missing, or PySide6 itself is not installed); None when they import."""
    try:
        for name in WINDOW_MODULES:
            __import__(f"PySide6.{name}")
    except ImportError as exc:
        missing = _MISSING_IN_IMPORT_ERROR.findall(str(exc))
        if missing:
            # The import names the first library it missed; ldd names the rest, so that one
            # command installs them all.
            missing = list(dict.fromkeys([*missing, *_not_found_by_ldd(_pyside_module_files())]))
            return missing_libraries_message("Qt (PySide6)", missing)
        return (
            f"imuscope: the window cannot start: Qt (PySide6) does not import ({exc}); "
            "reinstall it with: python3 -m pip install --force-reinstall PySide6-Essentials"
        )
    return None


def xcb_plugin_problem(platform: str | None = None) -> str | None:
    """One line when Qt's xcb platform plugin links a library this machine lacks; None when it
    finds them all, when another platform is chosen (QT_QPA_PLATFORM), or when it cannot be
    checked (no ldd, no plugin file: Qt then reports it itself)."""
    platform = os.environ.get("QT_QPA_PLATFORM", "") if platform is None else platform
    if platform and not platform.startswith("xcb"):
        return None
    plugin = xcb_plugin_path()
    missing = _not_found_by_ldd([plugin]) if plugin else []
    return missing_libraries_message("Qt's xcb platform plugin", missing) if missing else None


def display_problem() -> str | None:
    """One line when there is no display to open a window on (DISPLAY and WAYLAND_DISPLAY unset,
    and no platform that needs none chosen); None otherwise."""
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    if os.environ.get("QT_QPA_PLATFORM", "").startswith(
        ("offscreen", "minimal", "vnc", "eglfs", "linuxfb")
    ):
        return None
    return (
        "imuscope: the window cannot start: no display (DISPLAY is unset); run it on a desktop, "
        "or under an X server: xvfb-run -a -s '-screen 0 1600x1000x24 +extension GLX' imuscope"
    )


def xcb_plugin_path() -> Path | None:
    """Qt's xcb platform plugin file (libqxcb.so), where this PySide6 keeps its plugins."""
    from PySide6.QtCore import QLibraryInfo  # imports: import_problem() said so

    plugin = (
        Path(QLibraryInfo.path(QLibraryInfo.LibraryPath.PluginsPath)) / "platforms" / "libqxcb.so"
    )
    return plugin if plugin.is_file() else None


def _pyside_module_files() -> list[Path]:
    """The window modules' binaries (PySide6/QtCore.abi3.so …), found without importing PySide6."""
    try:
        spec = importlib.util.find_spec("PySide6")
    except (ImportError, ValueError):
        return []
    if spec is None or not spec.submodule_search_locations:
        return []
    folder = Path(next(iter(spec.submodule_search_locations)))
    return [path for name in WINDOW_MODULES for path in folder.glob(f"{name}.*.so")]


def _not_found_by_ldd(binaries: list[Path]) -> list[str]:
    """The libraries ``ldd`` cannot find for these binaries; [] when ldd is not there to ask."""
    ldd = shutil.which("ldd")
    if ldd is None or not binaries:
        return []
    try:
        listing = subprocess.run(
            [ldd, *map(str, binaries)], check=False, capture_output=True, text=True, timeout=30
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return []
    return libraries_not_found(listing)


def libraries_not_found(ldd_output: str) -> list[str]:
    """The library files ``ldd`` could not find ("libX.so.N => not found"), each once, in order."""
    return list(dict.fromkeys(_NOT_FOUND_IN_LDD.findall(ldd_output)))


def debian_package_of(library: str) -> str | None:
    """The Debian/Ubuntu package that installs a library file, or None when it is not known."""
    if library in DEBIAN_PACKAGE_OF_LIBRARY:
        return DEBIAN_PACKAGE_OF_LIBRARY[library]
    xcb = _XCB_LIBRARY.match(library)
    return f"lib{xcb.group(1)}{xcb.group(2)}" if xcb else None  # libxcb-icccm.so.4 → libxcb-icccm4


def missing_libraries_message(what: str, libraries: list[str]) -> str:
    """One line: ``what`` needs these library files, and the command that installs them."""
    needs = ", ".join(libraries)
    packages = [debian_package_of(library) for library in libraries]
    if not Path("/etc/debian_version").exists() or shutil.which("apt-get") is None:
        how = f"install the packages that provide them (Fedora: dnf provides '*/{libraries[0]}')"
    elif None in packages:
        unknown = libraries[packages.index(None)]
        how = f"find the package that provides {unknown} with: apt-file search {unknown}"
    else:
        sudo = "" if os.geteuid() == 0 else "sudo "
        how = f"install with: {sudo}apt-get install {' '.join(dict.fromkeys(packages))}"
    return f"imuscope: the window cannot start: {what} needs {needs}, not installed; {how}"


def refuse_if_window_cannot_start() -> int:
    """For the GUI entry: print the problem on stderr and return exit status 2, or return 0."""
    problem = window_problem()
    if problem:
        print(problem, file=sys.stderr)
        return 2
    return 0
