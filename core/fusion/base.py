"""The one interface every orientation engine implements, and its output record.

An engine turns sample blocks into attitudes (quaternions sensor→ENU, w-first) with diagnostics.
Engines follow VQF's style: *params* are fixed at construction (``engine.params``), the *state*
is everything that changes while samples flow (``get_state()`` / ``set_state()``, JSON-able), so a
run split in two and resumed from a saved state gives the same output as one run.

Output timing: ``update(block)`` returns the estimates of the oldest samples not yet returned, in
input order. A causal engine without look-ahead returns exactly one row per input row; an engine
that needs ``lookahead_samples`` future samples (the report's 10-sample gyro window, the compass
latency pairing) holds that many back, and an offline (non-causal) engine holds everything until
``finish()``. Feeding one batch or many blocks and then calling ``finish()`` gives the same rows.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from imuscope.core.fusion.inputs import EngineInputs
from imuscope.core.params import spec_text
from imuscope.core.samples import SampleBlock


@dataclass(eq=False)
class EngineOutput:
    """n estimates, in input order.

    quat          (n, 4) sensor→ENU, w-first, unit length
    diagnostics   name → (n,) or (n, k): ``gyro_bias_dps`` (n, 3), ``mag_disturbed`` (n,) bool,
                  ``acc_rejected`` (n,) bool, ``rest_detected``, ``gyro_bridged``, ``acc_bridged``…
    lin_acc_mps2  (n, 3) ENU acceleration without gravity, only from engines that remove gravity
                  their own way (the report's method); None → the pipeline removes it.
    inputs        the cleaned inputs (:class:`EngineInputs`) these n estimates came
                  from, row for row, when the engine has them; the pipeline then reuses them
                  instead of preparing the block a second time. None (the default) → it prepares.
    navigation    only from engines that estimate the motion themselves (the INS, imuscope.core.ins):
                  ``vel_mps`` (n, 3), ``pos_m`` (n, 3) ENU, ``stationary`` (n,) bool (the rest
                  they used), ``pos_sd_m`` (n, 3) the position's standard deviation; the
                  pipeline takes them as they are. None → the pipeline integrates.
    """

    quat: np.ndarray
    diagnostics: dict = field(default_factory=dict)
    lin_acc_mps2: np.ndarray | None = None
    inputs: EngineInputs | None = None
    navigation: dict | None = None

    def __len__(self) -> int:
        return int(self.quat.shape[0])

    @classmethod
    def empty(cls) -> "EngineOutput":
        return cls(np.zeros((0, 4)))

    @classmethod
    def concat(cls, parts) -> "EngineOutput":
        parts = [p for p in parts if len(p)]
        if not parts:
            return cls.empty()
        if len(parts) == 1:
            return parts[0]
        common = set.intersection(*(set(p.diagnostics) for p in parts))
        lin = None
        if all(p.lin_acc_mps2 is not None for p in parts):
            lin = np.concatenate([p.lin_acc_mps2 for p in parts])
        navigation = None
        if all(p.navigation is not None for p in parts):
            keys = set.intersection(*(set(p.navigation) for p in parts))
            navigation = {k: np.concatenate([p.navigation[k] for p in parts]) for k in sorted(keys)}
        return cls(
            np.concatenate([p.quat for p in parts]),
            {k: np.concatenate([p.diagnostics[k] for p in parts]) for k in sorted(common)},
            lin,
            navigation=navigation,
        )

    def take(self, index) -> "EngineOutput":
        return EngineOutput(
            self.quat[index],
            {k: v[index] for k, v in self.diagnostics.items()},
            None if self.lin_acc_mps2 is None else self.lin_acc_mps2[index],
            navigation=None
            if self.navigation is None
            else {k: v[index] for k, v in self.navigation.items()},
        )


class Engine(ABC):
    """Orientation engine: params at construction, state while running, estimates out.

    Subclasses set ``name``, ``description`` (one line for ``imuscope engines``) and ``causal``
    (False for engines that need the whole recording), and implement ``_update``, ``get_state``,
    ``set_state``; engines with look-ahead or offline engines also implement ``finish``.
    """

    name: str = "engine"
    description: str = ""
    causal: bool = True
    parameters: tuple = ()  # the ones a user may set (imuscope.core.params.Parameter), in help order

    def __init__(self, profile=None, **params):
        self.profile = profile
        self.params = dict(params)

    @property
    def lookahead_samples(self) -> int:
        """How many future samples the engine waits for before it returns an estimate."""
        return 0

    def parameter_values(self) -> dict:
        """Every user-settable parameter's value in force (its default unless set), in help order."""
        return {p.name: self.params.get(p.name, p.default) for p in self.parameters}

    @property
    def spec(self) -> str:
        """The spec that builds this engine again: "vqf:tauMag=15", just "vqf" with the defaults."""
        return spec_text(self.name, self.parameters, self.parameter_values())

    def update(self, block: SampleBlock) -> EngineOutput:
        """Feed ``block``; returns the estimates that became final (see module docstring)."""
        if len(block) == 0:
            return EngineOutput.empty()
        return self._update(block)

    @abstractmethod
    def _update(self, block: SampleBlock) -> EngineOutput: ...

    def finish(self) -> EngineOutput:
        """No more samples: return the estimates still held back (none for plain causal engines)."""
        return EngineOutput.empty()

    def process(self, block: SampleBlock) -> EngineOutput:
        """Whole recording in one call: ``update(block)`` then ``finish()``."""
        return EngineOutput.concat([self.update(block), self.finish()])

    @abstractmethod
    def get_state(self) -> dict:
        """Everything that changes while samples flow; JSON-able (lists, numbers, bools, None)."""

    @abstractmethod
    def set_state(self, state: dict) -> None:
        """Resume from a state returned by :meth:`get_state` of an engine with the same params."""


def to_jsonable(value):
    """numpy arrays and scalars → lists and Python numbers, recursively (for engine states)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def block_to_state(block: SampleBlock | None):
    """A SampleBlock's readings as JSON-able lists (None for no block); NaN → None."""
    if block is None or len(block) == 0:
        return None
    clean = lambda a: np.where(np.isfinite(a), a, None).tolist()
    return {
        "time_s": block.time_s.tolist(),
        "acc_g": clean(block.acc_g),
        "gyro_dps": clean(block.gyro_dps),
        "mag_gauss": clean(block.mag_gauss),
        "acc_valid": block.acc_valid.tolist(),
        "gyro_valid": block.gyro_valid.tolist(),
        "mag_valid": block.mag_valid.tolist(),
    }


def block_from_state(state) -> SampleBlock | None:
    if not state:
        return None
    arr = lambda v: np.array(v, dtype=float).reshape(-1, 3)
    return SampleBlock(
        time_s=state["time_s"],
        acc_g=arr(state["acc_g"]),
        gyro_dps=arr(state["gyro_dps"]),
        mag_gauss=arr(state["mag_gauss"]),
        acc_valid=state["acc_valid"],
        gyro_valid=state["gyro_valid"],
        mag_valid=state["mag_valid"],
    )
