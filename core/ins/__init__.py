"""Inertial navigation: the error-state Kalman filter INS with zero-velocity updates.

- ``imuscope.core.ins.filter``: the filter and its Rauch–Tung–Striebel smoother (maths, no I/O)
- ``imuscope.core.ins.detectors``: the zero-velocity detectors SHOE, ARED, AMVD, MBGTD (statistics)
- ``imuscope.core.ins.auto``: the ``auto`` preset: the log classified, its detector chosen
- ``imuscope.core.ins.noise``: the noise model from the device profile
- ``imuscope.core.ins.engine``: the ``ins`` engine of the registry (``--engine ins``)
- ``imuscope.core.ins.parameters``: its parameters (defaults, units, bounds)

See docs/dead-reckoning.md.
"""
