"""Per-wheel input liveness of the tire node, and a log throttle. ROS-free (no rclpy).

A wheel is, at each step (README "ROS 2 node"):

* ``missing``: its twist or its vertical input (load or deflection) never arrived;
* ``stale``: both arrived, but one is older than ``input_timeout`` (0 disables the check);
* ``live``: both are present and fresh, and the tire touches the road;
* ``lifted``: present and fresh, but off the road (no contact: load <= 0, deflection <= 0,
  or the caller's own contact test, e.g. a hub height above the road).

The model steps ``live`` and ``lifted`` wheels (a lifted wheel's tire forces are zero at
Fz = 0 and its transient states relax); ``missing`` and ``stale`` wheels publish a zero
wrench. A wheel that starts or stops stepping gets its transient states reset
(:attr:`Change.reset`); live <-> lifted keeps them.
"""

from collections.abc import Callable, Hashable, Sequence
import math
import time
from typing import NamedTuple

__all__ = ['LIFTED', 'LIVE', 'MISSING', 'STALE', 'STATES', 'Change', 'Liveness', 'Throttle']

MISSING = 'missing'
STALE = 'stale'
LIVE = 'live'
LIFTED = 'lifted'
STATES = (MISSING, STALE, LIVE, LIFTED)
_STEPPING = frozenset({LIVE, LIFTED})


class Change(NamedTuple):
    """A wheel's state change: wheel index, old and new state, whether to reset its states."""

    i: int
    old: str
    new: str
    reset: bool


class Liveness:
    """The state of N wheels, updated once per step from the receive times of their inputs.

    Parameters
    ----------
    n : int
        Number of wheels; all start ``missing``.
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.state = [MISSING] * n
        self.stepping = [False] * n     # state in (live, lifted), for the hot path

    @staticmethod
    def classify(now_ns: int, timeout_ns: int, twist_ns: int, vertical_ns: int,
                 contact: bool) -> str:
        """Return the state of one wheel (receive times [ns], 0 = never; timeout 0 = none)."""
        if twist_ns <= 0 or vertical_ns <= 0:
            return MISSING
        if timeout_ns and (now_ns - twist_ns > timeout_ns or now_ns - vertical_ns > timeout_ns):
            return STALE
        return LIVE if contact else LIFTED

    def update(self, now_ns: int, timeout_ns: int, twist_ns: Sequence[int],
               vertical_ns: Sequence[int], contact: Sequence[bool]) -> list[Change]:
        """Classify every wheel at clock time `now_ns`; return the changes (usually none).

        Parameters
        ----------
        now_ns : int
            Clock time of the step [ns].
        timeout_ns : int
            Inputs older than this are stale [ns]; 0 disables the check.
        twist_ns, vertical_ns : sequence of int
            Receive times of each wheel's twist and vertical input (load or deflection) [ns];
            0 = never received.
        contact : sequence of bool
            Per wheel: the tire touches the road (with the inputs held).

        Returns
        -------
        list of Change
            One per wheel whose state changed.
        """
        changes = []
        state, classify = self.state, self.classify
        for i in range(self.n):
            new = classify(now_ns, timeout_ns, twist_ns[i], vertical_ns[i], contact[i])
            old = state[i]
            if new != old:
                state[i] = new
                was, now = old in _STEPPING, new in _STEPPING
                self.stepping[i] = now
                changes.append(Change(i, old, new, was != now))
        return changes

    def reset(self) -> None:
        """All wheels ``missing`` again (e.g. after a node restart of the inputs)."""
        self.state[:] = [MISSING] * self.n
        self.stepping[:] = [False] * self.n   # in place: callers may hold the list


class Throttle:
    """At most one event per key every `period_s` (e.g. a log line per wheel and topic).

    Parameters
    ----------
    period_s : float
        Shortest interval between two events of the same key [s].
    clock : callable, optional
        Time source [s]; default ``time.monotonic`` (steady: immune to clock jumps).
    """

    def __init__(self, period_s: float, clock: Callable[[], float] = time.monotonic) -> None:
        self.period_s = period_s
        self._clock = clock
        self._last: dict[Hashable, float] = {}
        self.suppressed: dict[Hashable, int] = {}

    def __call__(self, key: Hashable) -> int:
        """Return 0 when an event of `key` must be dropped, else 1 + the number dropped since."""
        now = self._clock()
        if now - self._last.get(key, -math.inf) < self.period_s:
            self.suppressed[key] = self.suppressed.get(key, 0) + 1
            return 0
        self._last[key] = now
        return 1 + self.suppressed.pop(key, 0)
