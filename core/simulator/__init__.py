"""The simulated PhidgetSpatial 1056: scenarios with ground truth and the unit's error model."""

from core.simulator.errors import ErrorModel, ResolvedErrors, resolve_errors
from core.simulator.scenarios import SCENARIOS, build_trajectory
from core.simulator.sensors import Simulator, simulate

__all__ = ["ErrorModel", "ResolvedErrors", "SCENARIOS", "Simulator", "build_trajectory", "resolve_errors", "simulate"]
