"""Status of the tire node's wheels and stepping for ``/diagnostics`` (ROS-free logic).

The node publishes a diagnostic_msgs/DiagnosticArray at 1 Hz: one status per wheel, named
``<node>: <wheel>``, and one for the node itself, named ``<node>``.  This module decides the
levels, messages and values from plain numbers; the node only fills the messages (STYLE §5:
logic apart from the middleware).

Wheel levels, first match wins:

======  ==========  ============================================================
level   state       when
======  ==========  ============================================================
ERROR   error       a model step failed or gave a non-finite output this period
WARN    missing     its inputs never arrived (all the topics its input mode needs)
WARN    stale       inputs older than ``input_timeout`` (zero wrench, states reset)
WARN    rejected    input messages were rejected this period (NaN, range, quaternion)
WARN    lifted      no road contact: Fz = 0 (load input 0, or hub input off the road)
OK      live        stepping on fresh inputs
======  ==========  ============================================================

Node level: WARN when a clock gap was clamped (``max_catchup``) during the period, else OK.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

OK, WARN, ERROR = 0, 1, 2          # diagnostic_msgs/DiagnosticStatus levels
WHEEL_STATES = ('live', 'lifted', 'rejected', 'stale', 'missing', 'error')
PERIOD_S = 1.0                     # publication period of /diagnostics [s] (steady clock)

__all__ = ['ERROR', 'OK', 'PERIOD_S', 'WARN', 'WHEEL_STATES', 'NodeSample', 'Status',
           'StatusBook', 'WheelSample', 'percentile']


@dataclass(frozen=True)
class Status:
    """One diagnostic status: level (OK/WARN/ERROR), message and (key, value) strings."""

    name: str
    level: int
    message: str
    values: tuple[tuple[str, str], ...]
    hardware_id: str = ''


@dataclass(frozen=True)
class WheelSample:
    """What the node knows about one wheel when it reports.

    Attributes
    ----------
    received : every input the wheel's mode needs arrived at least once.
    live : the last step used fresh, valid inputs.
    lifted : no road contact at the last step (Fz = 0 while live).
    rejected : rejected input messages so far (total).
    errors : failed model steps and non-finite outputs of this wheel so far (total).
    Fz, kappa, alpha : load [N], longitudinal slip [-], slip angle [rad] of the last step.
    tir_file, side, model, input : configuration shown as values.
    """

    received: bool
    live: bool
    lifted: bool
    rejected: int
    errors: int
    Fz: float
    kappa: float
    alpha: float
    tir_file: str
    side: str
    model: str
    input: str = 'road'


@dataclass(frozen=True)
class NodeSample:
    """Counters of the node's stepping when it reports (totals since start).

    Attributes
    ----------
    t_s : steady-clock time of the sample [s].
    steps, late_ticks, clamps : model steps, timer callbacks that caught up more than one
        step, clamped clock gaps.
    step_times_s : durations of the timer callbacks since the last report [s].
    rate_hz : the configured step rate [Hz].
    """

    t_s: float
    steps: int
    late_ticks: int
    clamps: int
    step_times_s: Sequence[float]
    rate_hz: float


def percentile(values: Sequence[float], q: float) -> float:
    """Nearest-rank percentile ``q`` (0-100) of `values`; NaN for none."""
    if not values:
        return math.nan
    s = sorted(values)
    k = max(1, math.ceil(q / 100.0 * len(s)))
    return s[min(k, len(s)) - 1]


def _num(x: float, fmt: str = '.6g') -> str:
    return format(x, fmt) if math.isfinite(x) else 'nan'


class StatusBook:
    """Turns samples into statuses; keeps the previous counters to judge "this period".

    Parameters
    ----------
    node_name : str
        Name of the node (status names ``<node>: <wheel>`` and ``<node>``).
    wheels : sequence of str
        Wheel names.
    """

    def __init__(self, node_name: str, wheels: Sequence[str]) -> None:
        self.node_name = node_name
        self.wheels = tuple(wheels)
        self._rejected = [0] * len(self.wheels)
        self._errors = [0] * len(self.wheels)
        self._node: NodeSample | None = None

    def wheel_status(self, i: int, s: WheelSample) -> Status:
        """Status of wheel `i` from its sample (updates the period counters)."""
        new_rej = s.rejected - self._rejected[i]
        new_err = s.errors - self._errors[i]
        self._rejected[i], self._errors[i] = s.rejected, s.errors
        w = self.wheels[i]
        if new_err > 0:
            level, state = ERROR, 'error'
            msg = f'{new_err} model failure(s) or non-finite output(s); zero wrench published'
        elif not s.received:
            level, state, msg = WARN, 'missing', 'waiting for inputs; zero wrench published'
        elif not s.live:
            level, state = WARN, 'stale'
            msg = 'inputs stale; zero wrench published, transient states reset'
        elif new_rej > 0:
            level, state = WARN, 'rejected'
            msg = f'{new_rej} input message(s) rejected; last good values held'
        elif s.lifted:
            level, state, msg = WARN, 'lifted', 'wheel off the road (Fz = 0)'
        else:
            level, state, msg = OK, 'live', 'stepping'
        values = (('state', state), ('input', s.input), ('Fz', _num(s.Fz)),
                  ('kappa', _num(s.kappa)), ('alpha', _num(s.alpha)),
                  ('rejected', str(s.rejected)), ('errors', str(s.errors)),
                  ('tire file', s.tir_file), ('side', s.side), ('model', s.model))
        return Status(f'{self.node_name}: {w}', level, msg, values, hardware_id=w)

    def node_status(self, s: NodeSample) -> Status:
        """Status of the node's stepping over the period since the previous call."""
        prev, self._node = self._node, s
        if prev is None:
            dt, steps, late, clamps = math.nan, 0, s.late_ticks, s.clamps
        else:
            dt = s.t_s - prev.t_s
            steps = s.steps - prev.steps
            late = s.late_ticks - prev.late_ticks
            clamps = s.clamps - prev.clamps
        rate = steps / dt if dt > 0.0 else math.nan
        p99 = percentile(s.step_times_s, 99.0)
        if clamps > 0:
            level, msg = WARN, f'{clamps} clock gap(s) clamped to max_catchup this period'
        elif prev is not None and steps == 0:
            level, msg = OK, 'no steps this period (clock paused?)'
        else:
            level, msg = OK, 'stepping'
        values = (('achieved step rate [Hz]', _num(rate, '.1f')),
                  ('configured rate [Hz]', _num(s.rate_hz, 'g')),
                  ('late ticks', str(late)), ('catch-up clamps', str(clamps)),
                  ('step time p99 [ms]', _num(p99 * 1e3, '.3f')),
                  ('steps total', str(s.steps)))
        return Status(self.node_name, level, msg, values)
