# PyInstaller recipe: a one-folder build of imuscope in dist/imuscope/.
#   .venv/bin/pip install pyinstaller      (not a default dependency)
#   .venv/bin/pyinstaller --noconfirm packaging/pyinstaller/imuscope.spec
#   dist/imuscope/imuscope --version
# Or run packaging/pyinstaller/smoke_test.sh, which does both.
import os
from PyInstaller.utils.hooks import collect_submodules

ROOT = os.path.abspath(os.path.join(SPECPATH, "..", ".."))

hidden = (collect_submodules("core") + collect_submodules("app")
          + collect_submodules("pyqtgraph.opengl") + ["OpenGL.platform.glx", "OpenGL.arrays.numpymodule"])

a = Analysis(
    [os.path.join(ROOT, "packaging", "pyinstaller", "launch.py")],
    pathex=[ROOT],
    datas=[(os.path.join(ROOT, "assets"), "assets")],
    hiddenimports=hidden,
    excludes=["tkinter", "PyQt5", "PyQt6", "PySide2"],
    noarchive=False,
)
pyz = PYZ(a.pure)
exe = EXE(pyz, a.scripts, [], exclude_binaries=True, name="imuscope", console=True,
          icon=os.path.join(ROOT, "assets", "imuscope-256.png"))
coll = COLLECT(exe, a.binaries, a.datas, name="imuscope")
