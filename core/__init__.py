"""imuscope's headless core: devices, sample blocks, simulator, logs, fusion, calibration.

Nothing in this package imports Qt, pyqtgraph or OpenGL (checked by tests/test_layering.py), so
the command line, the tests and offline processing run without a display.
"""

__version__ = "0.1.0"
