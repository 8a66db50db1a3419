"""Calibration engines: compass (hard/soft iron with quality and refusal), gyro offsets and drift,
compass latency. Maths only, no I/O beyond reading/writing calibration JSON, no Qt.

- :mod:`imuscope.core.calibration.compass` — ``calibrate_compass(block)``, the grade and the verdict
- :mod:`imuscope.core.calibration.compass_capture` — live ``CompassCapture`` (the wizard's bounded buffer)
- :mod:`imuscope.core.calibration.compass_fit` — robust staged ellipsoid fit
- :mod:`imuscope.core.calibration.compass_quality` — MotionCal's regions, metrics and gate
- :mod:`imuscope.core.calibration.compass_states` — mixed magnetic states (attached magnet) detection
- :mod:`imuscope.core.calibration.compass_formats` — Phidget 13 numbers, x-io Fusion, Magneto, our JSON
- :mod:`imuscope.core.calibration.world_field` — expected local field from latitude/longitude
- :mod:`imuscope.core.calibration.gyro` — offsets, stillness, drift
- :mod:`imuscope.core.calibration.latency` — compass delay
"""

from imuscope.core.calibration.compass_correction import CompassCorrection

__all__ = ["CompassCorrection"]
