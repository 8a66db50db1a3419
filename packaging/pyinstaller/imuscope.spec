# PyInstaller recipe: a one-folder build of imuscope in dist/imuscope/ (Windows, macOS, Linux).
#   .venv/bin/pip install pyinstaller      (not a default dependency)
#   .venv/bin/pyinstaller --noconfirm packaging/pyinstaller/imuscope.spec
#   dist/imuscope/imuscope --version
# Or run packaging/pyinstaller/smoke_test.sh, which does both and checks both USB transports load.
# Build on the system you ship for: PyInstaller does not cross-compile. What was built and run
# where: packaging/README.md.
#
# What it bundles beyond what PyInstaller finds on its own:
# - hidapi (hid:// transport): cython-hidapi's extension modules `hid` (and `hidraw` on Linux)
#   and the libraries its wheel carries beside them (Linux: hidapi.libs/ libusb + libudev;
#   Windows: hidapi.libs/ if delvewheel put any there; macOS: *.dylibs/ from delocate), kept in
#   the same folder names so the extensions' $ORIGIN / @loader_path references still resolve.
# - pyusb's backends and libusb-package's libusb-1.0 (usb:// transport; libusb-package ships
#   its own PyInstaller hook for its library).
# - Qt: PySide6's hook brings the platform plugin of the build system (windows: qwindows,
#   macOS: qcocoa, Linux: xcb/wayland) and the image formats; the OpenGL widgets and SVG are
#   named here because pyqtgraph imports them lazily. PyOpenGL picks its platform module by
#   name at run time, so the build system's one is named too.
# - icons: imuscope.ico (Windows .exe), imuscope.icns (macOS .app), made from assets/imuscope.svg
#   by make_icons.py.
import glob
import importlib.util
import os
import sys

from PyInstaller.utils.hooks import collect_submodules

ROOT = os.path.abspath(os.path.join(SPECPATH, "..", ".."))
HERE = os.path.join(ROOT, "packaging", "pyinstaller")
WINDOWS = sys.platform.startswith("win")
MACOS = sys.platform == "darwin"


def hidapi_binaries():
    """(source, destination folder) of cython-hidapi's extensions' own libraries."""
    found = []
    for module in ("hid", "hidraw"):
        spec = importlib.util.find_spec(module)
        if spec is None or not spec.origin:
            continue
        site = os.path.dirname(spec.origin)
        for folder in ("hidapi.libs", "hidapi.dylibs", ".dylibs"):
            for path in glob.glob(os.path.join(site, folder, "*")):
                if os.path.isfile(path):
                    found.append((path, folder))
    return sorted(set(found))


hidapi_modules = [m for m in ("hid", "hidraw") if importlib.util.find_spec(m) is not None]
if "hid" not in hidapi_modules:
    raise SystemExit("imuscope.spec: hidapi is not installed (pip install hidapi): the hid:// transport needs it")

if WINDOWS:
    gl_platform = ["OpenGL.platform.win32"]
elif MACOS:
    gl_platform = ["OpenGL.platform.darwin"]
else:
    gl_platform = ["OpenGL.platform.glx", "OpenGL.platform.egl"]

hidden = (collect_submodules("imuscope.core") + collect_submodules("imuscope.app") + collect_submodules("pyqtgraph.opengl")
          + hidapi_modules + ["usb.backend.libusb1", "usb.backend.libusb0", "usb.backend.openusb", "libusb_package"]
          + ["PySide6.QtOpenGL", "PySide6.QtOpenGLWidgets", "PySide6.QtSvg"]
          + gl_platform + ["OpenGL.arrays.numpymodule", "OpenGL.arrays.ctypesarrays", "OpenGL.arrays.numbers"])

a = Analysis(
    [os.path.join(HERE, "launch.py")],
    pathex=[ROOT],
    binaries=hidapi_binaries(),
    datas=[(os.path.join(ROOT, "assets"), os.path.join("imuscope", "assets"))],
    hiddenimports=hidden,
    excludes=["tkinter", "PyQt5", "PyQt6", "PySide2"],
    noarchive=False,
)
pyz = PYZ(a.pure)

# The command line (all systems): `imuscope`, `imuscope devices`, `imuscope record …`.
cli = EXE(pyz, a.scripts, [], exclude_binaries=True, name="imuscope", console=True,
          icon=os.path.join(HERE, "imuscope.ico") if WINDOWS else None, upx=False)
executables = [cli]
if WINDOWS or MACOS:
    # The window without a console (double-click; on macOS the .app's executable). With no
    # arguments imuscope opens the window; macOS hands dropped files over as arguments.
    gui = EXE(pyz, a.scripts, [], exclude_binaries=True, name="imuscope-gui", console=False,
              icon=os.path.join(HERE, "imuscope.ico" if WINDOWS else "imuscope.icns"), upx=False,
              argv_emulation=MACOS)
    executables = [gui, cli]  # the .app's main executable is the first one

coll = COLLECT(*executables, a.binaries, a.datas, name="imuscope", upx=False)

if MACOS:
    app = BUNDLE(
        coll,
        name="imuscope.app",
        icon=os.path.join(HERE, "imuscope.icns"),
        bundle_identifier="org.imuscope.imuscope",
        info_plist={
            "CFBundleName": "imuscope",
            "CFBundleDisplayName": "imuscope",
            "NSHighResolutionCapable": True,
            "LSMinimumSystemVersion": "11.0",
            # recordings dropped on the Dock icon open in the window
            "CFBundleDocumentTypes": [{"CFBundleTypeName": "imuscope log", "CFBundleTypeRole": "Viewer",
                                       "LSItemContentTypes": ["public.comma-separated-values-text"]}],
        },
    )
