"""The tire node's step clock: how many model steps a timer tick runs, and which it publishes.

ROS-free (no rclpy): the node reads its clock and hands the time [ns] to :meth:`StepClock.tick`;
the model runs the steps of the returned :class:`Tick`, publishes the ones it names, then calls
:meth:`StepClock.commit`. The rules (README "ROS 2 node"):

* the model time advances on a fixed grid of ``period_ns`` (1/rate_hz); a tick integrates
  every grid step up to the clock (a late tick catches up with sub-steps of exactly one
  period, rounded to the nearest step);
* the first tick anchors the grid one period before the clock (one step);
* a gap longer than ``max_catchup`` (pause, time jump) is clamped: only the last
  ``max_catchup`` is integrated and only its last step is published; the steps not integrated
  are counted as ``skipped`` (whole periods: the grid is kept);
* the clock going back by more than a period (simulation restart) re-anchors the grid at the
  clock and asks for a state reset; no step then;
* of the integrated steps, every ``wrench_decimation``-th of the step count is published
  (1 = every step); the model steps all of them.

Counters (kept in the ``stats`` mapping given, shared with the node): ``ticks`` (ticks that
stepped), ``steps``, ``published`` (counted by the publisher), ``unpublished`` (steps whose
wrench was not published: decimated or inside a clamped gap), ``clamped``, ``skipped``,
``jumps_back``. Invariant after every commit: steps == published + unpublished.
"""

from collections.abc import MutableMapping
from typing import NamedTuple

__all__ = ['STEP_COUNTERS', 'StepClock', 'Tick']

STEP_COUNTERS = ('ticks', 'steps', 'published', 'unpublished', 'clamped', 'skipped',
                 'jumps_back')


class Tick(NamedTuple):
    """What one timer tick does.

    Attributes
    ----------
    n : int
        Model steps to run (0: none).
    t0_ns : int
        Model time before the first step [ns]; step k (1..n) ends at ``t0_ns + k * period``.
    publish : range
        The step numbers k whose wrench is published (``k in publish``).
    first : bool
        The first tick of the node's life (inputs received before it count as received now).
    lag_ns : int
        Clock minus model time at the tick [ns] (before clamping).
    jump_back_ns : int
        > 0: the clock went back by this much; the grid was re-anchored, reset the states.
    skipped : int
        > 0: the gap was clamped; this many grid steps are not integrated.
    """

    n: int
    t0_ns: int
    publish: range
    first: bool
    lag_ns: int
    jump_back_ns: int
    skipped: int = 0


_NONE = range(0)


class StepClock:
    """Fixed-step schedule of the model against a (possibly jumping) clock.

    Parameters
    ----------
    period_ns : int
        Model step [ns] (>= 1).
    max_catchup_ns : int
        Longest clock advance integrated in one tick [ns]; at least one step is.
    stats : MutableMapping[str, int], optional
        Where the counters of :data:`STEP_COUNTERS` are kept (created when absent).
    wrench_decimation : int
        Publish every N-th step's wrench (>= 1).
    """

    def __init__(self, period_ns: int, max_catchup_ns: int,
                 stats: MutableMapping[str, int] | None = None, wrench_decimation: int = 1
                 ) -> None:
        if period_ns < 1:
            raise ValueError(f'period_ns must be >= 1, got {period_ns}')
        self.period_ns = int(period_ns)
        self.max_catchup_ns = max_catchup_ns
        self.wrench_decimation = wrench_decimation
        self.stats = stats if stats is not None else {}
        for k in STEP_COUNTERS:
            self.stats.setdefault(k, 0)
        self.t_model_ns: int | None = None   # clock time the model has been advanced to

    @property
    def max_catchup_ns(self) -> int:
        """Longest clock advance integrated in one tick [ns]."""
        return self._n_max * self.period_ns

    @max_catchup_ns.setter
    def max_catchup_ns(self, value: int) -> None:
        self._n_max = max(1, round(value / self.period_ns))

    @property
    def wrench_decimation(self) -> int:
        """Publish every N-th step's wrench."""
        return self._dec

    @wrench_decimation.setter
    def wrench_decimation(self, value: int) -> None:
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f'wrench_decimation must be an integer >= 1, got {value!r}')
        self._dec = value

    def tick(self, now_ns: int) -> Tick:
        """Plan the steps of a tick at clock time `now_ns` [ns] (nothing is committed yet)."""
        h = self.period_ns
        t = self.t_model_ns
        first = t is None
        if t is None:
            t = now_ns - h
        lag = now_ns - t
        if lag <= 0:
            if lag < -h:   # the clock went back (e.g. a simulation restart): re-anchor
                self.t_model_ns = now_ns
                self.stats['jumps_back'] += 1
                return Tick(0, now_ns, _NONE, first, lag, -lag)
            return Tick(0, t, _NONE, first, lag, 0)
        n = max(1, (lag + h // 2) // h)
        n_max = self._n_max
        if n > n_max:
            st = self.stats
            st['clamped'] += 1
            st['skipped'] += n - n_max
            # the skipped steps are whole periods: the grid (and the stamps) stay where they were
            return Tick(n_max, t + (n - n_max) * h, range(n_max, n_max + 1), first, lag, 0,
                        n - n_max)
        dec = self._dec
        if dec == 1:
            return Tick(n, t, range(1, n + 1), first, lag, 0)
        done = self.stats['steps']
        return Tick(n, t, range(dec - done % dec, n + 1, dec), first, lag, 0)

    def commit(self, tick: Tick) -> None:
        """Book the steps of `tick` after they ran; the model time is committed last.

        Whoever sees the new model time also sees the counters of the steps that reached it.
        ``published`` is counted by the publisher, one per published step.
        """
        if tick.n == 0:
            return
        st = self.stats
        st['ticks'] += 1
        st['steps'] += tick.n
        st['unpublished'] += tick.n - len(tick.publish)
        self.t_model_ns = tick.t0_ns + tick.n * self.period_ns
