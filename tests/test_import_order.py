"""Every module of the core package imports on its own, first, in a fresh process: no import
cycle that only works in one order (imuscope.core.ins.engine once failed unless imuscope.core.fusion came first)."""

import subprocess
import sys

from imuscope.core import samples

PACKAGE = samples.__name__.rpartition(".")[0]  # the core package's installed name

SCRIPT = r"""
import importlib, pkgutil, sys, traceback
package = sys.argv[1]
names = sorted(m.name for m in pkgutil.walk_packages(importlib.import_module(package).__path__, package + "."))
failed = []
for name in names:
    for loaded in [m for m in sys.modules if m == package or m.startswith(package + ".")]:
        del sys.modules[loaded]
    try:
        importlib.import_module(name)
    except Exception:
        failed.append(name + ": " + traceback.format_exc().strip().splitlines()[-1])
print(len(names))
print("\n".join(failed))
"""


def test_every_core_module_imports_first_in_a_fresh_process():
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, PACKAGE], capture_output=True, text=True, timeout=240
    )
    assert done.returncode == 0, done.stderr
    count, *failed = done.stdout.strip().splitlines()
    assert int(count) > 50  # the walk found the package
    assert [line for line in failed if line] == []
