"""Where each checked datagram goes on the receiver's timeline, so that one wrong ``seq`` or
``timestamp`` costs that datagram only (``imuscope.core.devices.udp``).

A datagram is taken when it *follows* the last one taken: ``seq`` one to ``max_seq_step`` on
(the ones between count as lost samples) and time forward by at most ``max_step_s``. One a
little behind (a repeat, one the network reordered) is late and dropped. Anything else — a
huge jump forward, time or ``seq`` far back (the sender started again) — is a *jump*: held,
not used, until ``confirm`` datagrams in a row follow each other from it. Then the stream has
truly moved and the held ones are taken; if the old stream goes on instead, they are dropped
as unconfirmed. The very first datagrams are confirmed the same way, so a stray first one
cannot anchor the timeline either.

A confirmed jump forward in time that the receiver's own clock saw pass (an outage, an unplugged
1056) stays a gap; any other jump (a restarted sender, a clock set) continues the timeline one
interval after the last sample, as a replugged 1056 does, so the timeline never goes back and
never leaps.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

from imuscope.core.devices.udp_datagrams import Datagram

CONFIRM_DATAGRAMS = 3
MAX_CANDIDATES = (
    4  # jumps waiting for confirmation at once (a stray among the first datagrams, a second sender)
)
MAX_STEP_S = 1.0
MAX_STEP_INTERVALS = 250  # a slow sender (interval 1 s) may step further than MAX_STEP_S
LATE_WINDOW_S = 1.0  # how far back a datagram is only late; further back it is a restart
WALL_SLACK_S = 1.0  # network delay and sending in bursts, on top of the wall time that passed


@dataclass
class _Taken:
    seq: int | None
    stamp_s: float  # the sender's time stamp
    time_s: float  # on the receiver's timeline
    arrival_s: float  # receiver's monotonic clock


class DatagramTimeline:
    """Places datagrams (:meth:`place`) and counts what it refuses; no I/O, no clock of its own."""

    def __init__(self, interval_s: float, confirm: int = CONFIRM_DATAGRAMS):
        self.interval_s = float(interval_s)
        self.confirm = max(1, confirm)
        self.max_step_s = max(MAX_STEP_S, MAX_STEP_INTERVALS * self.interval_s)
        self.max_seq_step = max(16, round(2 * self.max_step_s / self.interval_s))
        self.lost_samples = 0  # seq numbers skipped between datagrams taken
        self.late = 0  # repeats and datagrams a little behind
        self.unconfirmed = 0  # jumps no following datagram confirmed
        self.gaps = 0  # confirmed jumps kept as gaps in time
        self.restarts = 0  # confirmed jumps placed right after the last sample
        self.notes: list[str] = []  # what happened, for the device's events; the caller empties it
        self._last: _Taken | None = None
        self._held: list[list[tuple[Datagram, float]]] = []  # candidate chains, oldest first
        self._shift_s = 0.0  # timeline time − sender time

    def place(self, datagram: Datagram, arrival_s: float) -> list[tuple[float, Datagram]]:
        """(timeline time s, datagram) of each datagram taken now: none, this one, or a
        confirmed jump's held datagrams with this one."""
        last = self._last
        if last is not None and self._follows(last.seq, last.stamp_s, datagram):
            self._drop_held()  # the old stream goes on: whatever jumped away was wrong
            if datagram.seq is not None and last.seq is not None:
                self.lost_samples += datagram.seq - last.seq - 1
            return [self._take(datagram, arrival_s)]
        for chain in self._held:
            newest = chain[-1][0]
            if self._follows(newest.seq, newest.timestamp_s, datagram):
                chain.append((datagram, arrival_s))
                return self._confirmed(chain) if len(chain) >= self.confirm else []
        if last is not None and self._is_late(last, datagram):
            self.late += 1
            return []
        self._held.append([(datagram, arrival_s)])
        if (
            len(self._held) > MAX_CANDIDATES
        ):  # give up the oldest of the shortest: the least confirmed
            shortest = min(self._held, key=len)
            self._held.remove(shortest)
            self.unconfirmed += len(shortest)
        return self._confirmed(self._held[-1]) if self.confirm == 1 else []

    def finish(self) -> None:
        """The stream has ended: a jump still waiting was never confirmed."""
        self._drop_held()

    # --- rules -----------------------------------------------------------------------------
    def _follows(self, seq: int | None, stamp_s: float, datagram: Datagram) -> bool:
        step_s = datagram.timestamp_s - stamp_s
        if not 0.0 < step_s <= self.max_step_s:
            return False
        if seq is None or datagram.seq is None:
            return True
        return 1 <= datagram.seq - seq <= self.max_seq_step

    def _is_late(self, last: _Taken, datagram: Datagram) -> bool:
        if not -LATE_WINDOW_S <= datagram.timestamp_s - last.stamp_s <= 0.0:
            return False
        if datagram.seq is None or last.seq is None:
            return True
        # seq 0 behind a later one is a sender starting again, not a late datagram
        return datagram.seq != 0 and -self.max_seq_step <= datagram.seq - last.seq <= 0

    def _confirmed(self, held) -> list[tuple[float, Datagram]]:
        self._held.remove(held)
        self._drop_held()  # one stream goes on; the other candidates were not it
        first, first_arrival_s = held[0]
        last = self._last
        if last is not None:
            step_s = first.timestamp_s - last.stamp_s
            seen_pass_s = first_arrival_s - last.arrival_s
            if 0.0 < step_s <= seen_pass_s + WALL_SLACK_S:
                self.gaps += 1
                if first.seq is not None and last.seq is not None and first.seq > last.seq:
                    # no more samples lost than the gap had room for, whatever seq says
                    self.lost_samples += min(
                        first.seq - last.seq - 1, max(0, round(step_s / self.interval_s) - 1)
                    )
                self.notes.append(f"a gap of {step_s:.3g} s in the stream")
            else:
                self._shift_s = last.time_s + self.interval_s - first.timestamp_s
                self.restarts += 1
                self.notes.append("the sender started again: its samples continue the timeline")
        for (earlier, _), (later, _) in pairwise(held):
            if earlier.seq is not None and later.seq is not None:
                self.lost_samples += later.seq - earlier.seq - 1
        return [self._take(datagram, arrival_s) for datagram, arrival_s in held]

    def _take(self, datagram: Datagram, arrival_s: float) -> tuple[float, Datagram]:
        time_s = datagram.timestamp_s + self._shift_s
        self._last = _Taken(datagram.seq, datagram.timestamp_s, time_s, arrival_s)
        return time_s, datagram

    def _drop_held(self) -> None:
        self.unconfirmed += sum(len(chain) for chain in self._held)
        self._held = []
