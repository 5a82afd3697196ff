"""The closed-loop maneuvers: a driver per maneuver, its events, its ISO metrics.

``MANEUVERS`` maps the names of ``vehicle_sim --maneuver`` to the classes.  A maneuver is
started once (:meth:`Maneuver.start`) and asked every step for the driver's controls
(:meth:`Maneuver.control`), for road changes (:meth:`Maneuver.events`, the μ-split) and
whether it is over; afterwards :meth:`Maneuver.metrics` reduces the log (metrics.py).

Courses (all on a level road unless said):

* ``circle``: ISO 4138 steady-state circular driving, constant radius (default 50 m, left),
  speed ramped slowly so that ay rises to ``ay_max``; pure-pursuit path following.
* ``step_steer``: ISO 7401 step steer at constant speed (default 20 m/s), road-wheel step
  ``steer`` [rad] reached in 0.1 s at t = 0.5 s.
* ``double_lane_change``: ISO 3888-1 course (sections 15 / 30 / 25 / 25 / 15 m, centre line
  offset 3.5 m to the left [R: centre-line offset taken as 3.5 m]) at 80 km/h.
* ``mu_split``: straight-line braking from ``v0``; at brake onset the right wheels' friction is
  lowered to ``mu_low`` (SetParameters ``W.mu`` on the tire node), steering held straight.
* ``grade``: parked on a 20 % grade facing uphill, parking brake on.
* ``launch``: from rest, parking brake released at 0.2 s, drive torque stepped to a fraction
  of the maximum.
* ``coast``: straight at ``v0`` with no torque at all (rolling resistance only).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from pac2002_ros.vehicle import metrics
from pac2002_ros.vehicle.config import Vehicle
from pac2002_ros.vehicle.drivers import Controls, Path, PurePursuit, SpeedController
from pac2002_ros.vehicle.plant import VehicleState


def _ramp(t: float, t0: float, t1: float) -> float:
    """0 before t0, 1 after t1, linear in between."""
    return min(max((t - t0) / (t1 - t0), 0.0), 1.0)


class Maneuver:
    """Base: constant-speed straight driving (``v0``) for ``duration`` seconds.

    Parameters
    ----------
    **options
        Overrides of the class attributes listed in ``OPTIONS`` (e.g. ``duration=2.0``).
    """

    name: ClassVar[str] = 'base'
    OPTIONS: ClassVar[tuple[str, ...]] = ('duration', 'v0')
    duration = 5.0       # [s]
    v0 = 20.0            # initial speed [m/s]
    grade = 0.0          # road grade [-]

    def __init__(self, **options: float) -> None:
        for k, v in options.items():
            if k not in self.OPTIONS:
                raise ValueError(f'{self.name}: unknown option {k!r}; options: {self.OPTIONS}')
            setattr(self, k, float(v))
        self.car: Vehicle | None = None
        self.dt = 1e-3

    def start(self, car: Vehicle, dt: float, radius: float) -> None:
        """Set up the drivers for `car` at step `dt` [s] with rolling radius `radius` [m]."""
        self.car, self.dt, self.radius = car, dt, radius
        self.speed = SpeedController(car, radius)

    def control(self, st: VehicleState) -> Controls:
        """Return the controls for the state `st` (default: hold v0 straight)."""
        drive, brake = self.speed(self.dt, st.speed, self.v0)
        return Controls(0.0, drive, brake)

    def events(self, st: VehicleState) -> dict[str, float]:
        """Friction changes to apply now: {wheel: mu} (default none)."""
        return {}

    def done(self, st: VehicleState) -> bool:
        """Return True to end before ``duration``."""
        return False

    def metrics(self, log: dict[str, np.ndarray]) -> dict[str, float]:
        """ISO metrics of the run (name -> value; units in the name)."""
        return {}

    def reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Return the course (x, y) for the plot, if any."""
        return None


class Circle(Maneuver):
    """ISO 4138 constant radius: slow speed ramp, or ``levels`` discrete steady speeds.

    With ``levels`` = n > 1 the lateral acceleration is held at n values from ay_min to
    ay_max for ``hold_s`` each (1 s speed ramp at the start of each hold), the duration is
    n·hold_s, and K is fitted to the mean of the last ``window_s`` of every hold (ISO 4138
    "constant radius, discrete speeds").
    """

    name = 'circle'
    OPTIONS = ('duration', 'radius_m', 'ay_min', 'ay_max', 'levels', 'hold_s')
    radius_m = 50.0
    ay_min = 0.3
    ay_max = 2.2
    duration = 30.0
    settle_s = 4.0
    levels = 0.0
    hold_s = 5.0
    window_s = 1.5

    def __init__(self, **options: float) -> None:
        super().__init__(**options)
        self.v0 = math.sqrt(self.ay_min * self.radius_m)
        self.v1 = math.sqrt(self.ay_max * self.radius_m)
        n = int(self.levels)
        if n > 1:
            self.duration = n * self.hold_s
            ay = np.linspace(self.ay_min, self.ay_max, n)
            self.v_levels = np.sqrt(ay * self.radius_m)

    def start(self, car: Vehicle, dt: float, radius: float) -> None:
        """Path and speed ramp."""
        super().start(car, dt, radius)
        R = self.radius_m
        th = np.linspace(-0.5 * math.pi, 3.5 * math.pi, 20000)   # two laps, left turn
        self.path = Path(R * np.cos(th), R + R * np.sin(th))
        self.steering = PurePursuit(car, self.path, preview_s=0.5, min_lookahead=3.0)

    def v_ref(self, t: float) -> tuple[float, float]:
        """Target speed [m/s] and its rate [m/s²] at time t."""
        if int(self.levels) > 1:
            vl = self.v_levels
            i = min(int(t / self.hold_s), len(vl) - 1)
            if i == 0:
                return float(vl[0]), 0.0
            f = _ramp(t, i * self.hold_s, i * self.hold_s + 1.0)
            rate = (vl[i] - vl[i - 1]) if 0.0 < f < 1.0 else 0.0
            return float(vl[i - 1] + (vl[i] - vl[i - 1]) * f), float(rate)
        t0, t1 = self.settle_s, self.duration
        f = _ramp(t, t0, t1)
        rate = (self.v1 - self.v0) / (t1 - t0) if t0 < t < t1 else 0.0
        return self.v0 + (self.v1 - self.v0) * f, rate

    def control(self, st: VehicleState) -> Controls:
        """Pure pursuit on the circle, PI speed on the ramp."""
        v, a = self.v_ref(st.t)
        drive, brake = self.speed(self.dt, st.speed, v, a)
        return Controls(self.steering(st.x, st.y, st.yaw, st.speed), drive, brake)

    def metrics(self, log: dict[str, np.ndarray]) -> dict[str, float]:
        """Understeer gradient (regression of δ - L r/V over ay = V r)."""
        t = log['t']
        if int(self.levels) > 1:
            ends = self.hold_s * np.arange(1, int(self.levels) + 1)
            return metrics.understeer_levels(log, self.car.wheelbase, ends, self.window_s)
        return metrics.understeer(log, self.car.wheelbase, t > self.settle_s + 1.0)

    def reference(self):
        """Return the circle."""
        return self.path.x, self.path.y


class StepSteer(Maneuver):
    """ISO 7401 step steer at constant speed."""

    name = 'step_steer'
    OPTIONS = ('duration', 'v0', 'steer', 'ramp_s')
    v0 = 20.0
    steer = 0.03          # road-wheel step [rad]
    t_step = 0.5          # [s]
    ramp_s = 0.1          # [s]
    duration = 4.0

    def control(self, st: VehicleState) -> Controls:
        """Steering step, PI speed hold."""
        drive, brake = self.speed(self.dt, st.speed, self.v0)
        d = self.steer * _ramp(st.t, self.t_step, self.t_step + self.ramp_s)
        return Controls(d, drive, brake)

    def metrics(self, log: dict[str, np.ndarray]) -> dict[str, float]:
        """Yaw-rate gain, response time, overshoot, settling."""
        return metrics.step_response(log, self.t_step + 0.5 * self.ramp_s)


def dlc_course(width: float, x0: float = 0.0, offset: float = 3.5
               ) -> tuple[np.ndarray, np.ndarray, list[tuple[float, float, float, float]]]:
    """ISO 3888-1 double lane change: centre line (x, y) and the lanes (x0, x1, y_c, w).

    Parameters
    ----------
    width : float
        Vehicle width [m] (sets the lane widths).
    x0 : float
        Start of section 1 [m].
    offset : float
        Lateral offset of section 3's centre line [m].
    """
    L = (15.0, 30.0, 25.0, 25.0, 15.0)
    edges = x0 + np.concatenate(([0.0], np.cumsum(L)))
    x = np.arange(x0 - 60.0, edges[-1] + 60.0, 0.05)
    y = np.zeros_like(x)
    up = (x > edges[1]) & (x < edges[2])
    y[up] = offset * 0.5 * (1.0 - np.cos(math.pi * (x[up] - edges[1]) / L[1]))
    y[(x >= edges[2]) & (x <= edges[3])] = offset
    dn = (x > edges[3]) & (x < edges[4])
    y[dn] = offset * 0.5 * (1.0 + np.cos(math.pi * (x[dn] - edges[3]) / L[3]))
    lanes = [(edges[0], edges[1], 0.0, 1.1 * width + 0.25),
             (edges[2], edges[3], offset, width + 1.0),
             (edges[4], edges[5], 0.0, max(1.3 * width + 0.25, 3.0))]
    return x, y, lanes


class DoubleLaneChange(Maneuver):
    """ISO 3888-1 at 80 km/h with a pure-pursuit driver."""

    name = 'double_lane_change'
    OPTIONS = ('duration', 'v0')
    v0 = 80.0 / 3.6
    duration = 7.0
    run_up = 20.0         # course starts this far ahead of the car [m]

    def start(self, car: Vehicle, dt: float, radius: float) -> None:
        """Course and path follower."""
        super().start(car, dt, radius)
        self.width = max(car.track) + 0.25
        x, y, self.lanes = dlc_course(self.width, self.run_up)
        self.path = Path(x, y)
        self.steering = PurePursuit(car, self.path, preview_s=0.6, min_lookahead=6.0,
                                    ref_offset=0.0)   # steering the CG: less overshoot
        self._err = Path(x, y)

    def control(self, st: VehicleState) -> Controls:
        """Pure pursuit, PI speed hold."""
        drive, brake = self.speed(self.dt, st.speed, self.v0)
        return Controls(self.steering(st.x, st.y, st.yaw, st.speed), drive, brake)

    def metrics(self, log: dict[str, np.ndarray]) -> dict[str, float]:
        """Peak lateral deviation from the centre line, peaks of ay and yaw rate, lanes."""
        return metrics.lane_change(log, self.path.x, self.path.y, self.lanes, self.width)

    def reference(self):
        """Return the centre line."""
        return self.path.x, self.path.y


class MuSplit(Maneuver):
    """Straight-line braking with the right wheels on low friction, steering straight."""

    name = 'mu_split'
    OPTIONS = ('duration', 'v0', 'decel', 'mu_left', 'mu_right')
    v0 = 20.0
    decel = 7.0           # brake torque for this deceleration on a high-μ road [m/s²]
    mu_left = 1.0
    mu_right = 0.3
    t_brake = 0.5         # brake onset [s]
    duration = 8.0
    stop_speed = 0.1      # [m/s]

    def start(self, car: Vehicle, dt: float, radius: float) -> None:
        """Brake torque of the target deceleration."""
        super().start(car, dt, radius)
        self.T_brake = min(car.mass * self.decel * radius, car.max_brake_torque)
        self._fired = False
        self.stopped_at: float | None = None

    def control(self, st: VehicleState) -> Controls:
        """Hold speed, then the brake torque ramped in over 0.2 s; parking brake at rest."""
        if st.t < self.t_brake:
            drive, brake = self.speed(self.dt, st.speed, self.v0)
            return Controls(0.0, drive, brake)
        if self.stopped_at is None and st.speed < self.stop_speed:
            self.stopped_at = st.t
        return Controls(0.0, 0.0, self.T_brake * _ramp(st.t, self.t_brake, self.t_brake + 0.2),
                        self.stopped_at is not None)

    def events(self, st: VehicleState) -> dict[str, float]:
        """At brake onset: W.mu of the left and right wheels."""
        if self._fired or st.t < self.t_brake:
            return {}
        self._fired = True
        return {'fl': self.mu_left, 'rl': self.mu_left, 'fr': self.mu_right,
                'rr': self.mu_right}

    def done(self, st: VehicleState) -> bool:
        """Over 0.3 s after the stop."""
        return self.stopped_at is not None and st.t > self.stopped_at + 0.3

    def metrics(self, log: dict[str, np.ndarray]) -> dict[str, float]:
        """Return the stopping distance and time, yaw angle and lateral drift at the stop."""
        return metrics.braking(log, self.t_brake, self.stop_speed)


class Grade(Maneuver):
    """Parked on a grade (default 20 %), parking brake on from the start."""

    name = 'grade'
    OPTIONS = ('duration', 'grade', 'settle_s')
    v0 = 0.0
    grade = 0.2
    duration = 12.0
    settle_s = 2.0

    def control(self, st: VehicleState) -> Controls:
        """Parking brake only."""
        return Controls(parking=True)

    def metrics(self, log: dict[str, np.ndarray]) -> dict[str, float]:
        """Creep distance after settling, and the largest speed then."""
        return metrics.creep(log, self.settle_s)


class Launch(Maneuver):
    """From rest: parking brake released at 0.2 s, drive torque stepped up."""

    name = 'launch'
    OPTIONS = ('duration', 'torque_fraction')
    v0 = 0.0
    duration = 6.0
    torque_fraction = 0.6
    t_go = 0.2

    def control(self, st: VehicleState) -> Controls:
        """Parked, then the drive torque ramped in over 0.3 s."""
        if st.t < self.t_go:
            return Controls(parking=True)
        T = self.torque_fraction * self.car.max_drive_torque * _ramp(st.t, self.t_go,
                                                                      self.t_go + 0.3)
        return Controls(0.0, T, 0.0)

    def metrics(self, log: dict[str, np.ndarray]) -> dict[str, float]:
        """Return the times to 50 and 100 km/h, distance, peak acceleration."""
        return metrics.launch(log, self.t_go)


class Coast(Maneuver):
    """Straight at v0 with no torques: rolling resistance only."""

    name = 'coast'
    OPTIONS = ('duration', 'v0')
    v0 = 20.0
    duration = 4.0

    def control(self, st: VehicleState) -> Controls:
        """Nothing."""
        return Controls()

    def metrics(self, log: dict[str, np.ndarray]) -> dict[str, float]:
        """Mean deceleration after the first second."""
        return metrics.coast(log, 1.0)


MANEUVERS: dict[str, type[Maneuver]] = {
    c.name: c for c in (Circle, StepSteer, DoubleLaneChange, MuSplit, Grade, Launch, Coast)}


def make_maneuver(name: str, **options: Any) -> Maneuver:
    """Return the maneuver `name` of :data:`MANEUVERS` with `options` (ValueError if unknown)."""
    try:
        cls = MANEUVERS[name]
    except KeyError:
        raise ValueError(f'unknown maneuver {name!r}; choose one of {sorted(MANEUVERS)}'
                         ) from None
    return cls(**options)
