"""The simulated PhidgetSpatial 1056: scenarios with ground truth and the unit's error model."""

from imuscope.core.simulator.errors import ErrorModel, ResolvedErrors, resolve_errors
from imuscope.core.simulator.scenarios import SCENARIOS, build_trajectory
from imuscope.core.simulator.sensors import Simulator, simulate

__all__ = [
    "ErrorModel",
    "ResolvedErrors",
    "SCENARIOS",
    "Simulator",
    "build_trajectory",
    "resolve_errors",
    "simulate",
]
