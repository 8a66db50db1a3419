"""The ``auto`` mounting classifier for a live stream: feed sample blocks, get a decision.

    classifier = MountingClassifier()
    for block in device_blocks:
        decision = classifier.feed(block)
        if decision.changed:
            banner(decision.kind, decision.reason)       # says that it changed its mind, and why

The offline classifier (imuscope.core.ins.auto.classify) sees the whole log; live there is only what has
arrived. So this one classifies the last ``window_s`` seconds every ``every_s`` seconds, gives no
decision before ``MIN_LOG_S`` (imuscope.core.ins.auto) of samples, and changes its mind only when a new
kind has come out of ``confirmations`` classifications in a row (a walk that pauses at a
crossing should not flip the preset to "still" for a moment), and not to a kind other than a
foot while the window's strides or swings are still growing in number (a walk that is starting
looks like a hand-held motion with rests until its strides are enough). Each decision carries its reason
and a ``changed`` flag; a change's reason names what it was before.

No Qt: the GUI calls ``feed`` from its reader's listener and shows the decision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imuscope.core.samples import SampleBlock

UNDECIDED = "undecided"


@dataclass(frozen=True)
class MountingParams:
    """window_s: seconds of the stream classified (the latest); every_s: seconds of new samples
    between two classifications; confirmations: classifications in a row a new kind needs."""

    window_s: float = 30.0
    every_s: float = 2.0
    confirmations: int = 2


@dataclass(frozen=True)
class MountingDecision:
    """kind: one of imuscope.core.ins.auto's kinds, or "undecided" (not enough seen yet); reason: why,
    in words; changed: the kind differs from the one the previous ``feed`` returned; seen_s:
    seconds of the stream seen so far; classified_s: the window the decision rests on, s."""

    kind: str
    reason: str
    changed: bool
    seen_s: float
    classified_s: float


class MountingClassifier:
    """Streaming mounting classifier (module docstring): params + state, no I/O."""

    def __init__(self, params: MountingParams | None = None):
        self.params = params or MountingParams()
        self._blocks: list[SampleBlock] = []
        self._first_s: float | None = None
        self._last_s: float | None = None
        self._next_check_s: float | None = None
        self._kind, self._reason = UNDECIDED, "not enough samples yet"
        self._candidate, self._candidate_count = None, 0
        self._classified_s = 0.0
        self._gait_evidence = 0  # strides or swings in the window at the last classification

    @property
    def decision(self) -> MountingDecision:
        return MountingDecision(self._kind, self._reason, False, self._seen_s(), self._classified_s)

    def _seen_s(self) -> float:
        return 0.0 if self._first_s is None else float(self._last_s - self._first_s)

    def feed(self, block: SampleBlock) -> MountingDecision:
        """Take the next block (any length, time stamps increasing); the decision after it."""
        from imuscope.core.ins.auto import MIN_LOG_S

        if len(block) == 0:
            return self.decision
        if self._first_s is None:
            self._first_s = float(block.time_s[0])
            self._next_check_s = self._first_s + MIN_LOG_S
        self._last_s = float(block.time_s[-1])
        self._blocks.append(block)
        self._trim()
        previous = self._kind
        if self._last_s >= self._next_check_s:
            self._next_check_s = self._last_s + self.params.every_s
            self._classify(previous)
        return MountingDecision(
            self._kind, self._reason, self._kind != previous, self._seen_s(), self._classified_s
        )

    def _trim(self) -> None:
        start = self._last_s - self.params.window_s
        while len(self._blocks) > 1 and self._blocks[1].time_s[0] <= start:
            self._blocks.pop(0)

    def _classify(self, previous: str) -> None:
        from imuscope.core.fusion.inputs import InputState, nominal_interval_s
        from imuscope.core.ins.auto import classify

        window = SampleBlock.concat(self._blocks)
        window = window.take(np.flatnonzero(window.time_s >= self._last_s - self.params.window_s))
        inputs = InputState(nominal_interval_s(window.time_s)).prepare(
            window, gyro_offsets_dps=None, need_mag=False
        )
        if len(inputs) < 3:
            return
        found = classify(window, inputs)
        if found["kind"] == "too short":
            return
        evidence = int(found.get("gait_evidence", 0))
        growing, self._gait_evidence = evidence > self._gait_evidence, evidence
        if found["kind"] not in (self._kind, "foot-mounted walk") and growing:
            return  # strides are coming: wait for enough of them before deciding against a foot
        if found["kind"] == self._kind:
            self._reason = found["reason"]
            self._candidate, self._candidate_count = None, 0
            self._classified_s = float(inputs.time_s[-1] - inputs.time_s[0])
            return
        if found["kind"] == self._candidate:
            self._candidate_count += 1
        else:
            self._candidate, self._candidate_count = found["kind"], 1
        needed = 1 if self._kind == UNDECIDED else self.params.confirmations
        if self._candidate_count >= needed:
            self._classified_s = float(inputs.time_s[-1] - inputs.time_s[0])
            if previous == UNDECIDED:
                self._reason = f"{found['reason']} (the first {self._seen_s():.0f} s)"
            else:
                self._reason = (
                    f"changed its mind after {self._seen_s():.0f} s: was {previous}, now {found['kind']}: "
                    f"{found['reason']} (the last {self._classified_s:.0f} s, {self._candidate_count} "
                    "classifications in a row)"
                )
            self._kind = found["kind"]
            self._candidate, self._candidate_count = None, 0
