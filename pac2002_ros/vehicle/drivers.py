"""Driver models: speed control by drive/brake torque, path following by pure pursuit.

Both are small stateful controllers stepped once per simulation step with the chassis state
(plant.VehicleState); they know the vehicle only through its description.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from pac2002_ros.vehicle.config import Vehicle


class Controls(NamedTuple):
    """What the driver sets for one step."""

    steer: float = 0.0          # front road-wheel angle [rad]
    drive: float = 0.0          # total drive torque at the wheels [N m]
    brake: float = 0.0          # total service brake torque [N m]
    parking: bool = False


class SpeedController:
    """PI speed control: drive torque above the target's need, service brakes below.

    Parameters
    ----------
    car : Vehicle
        Mass and torque limits.
    radius : float
        Effective rolling radius [m] (force <-> torque).
    kp : float
        Proportional gain [1/s] (acceleration per m/s of error).
    ki : float
        Integral gain [1/s²].
    """

    def __init__(self, car: Vehicle, radius: float, kp: float = 1.5, ki: float = 0.5) -> None:
        self.car, self.R, self.kp, self.ki = car, radius, kp, ki
        self.integral = 0.0

    def __call__(self, dt: float, v: float, v_ref: float, a_ref: float = 0.0
                 ) -> tuple[float, float]:
        """Return (drive torque, brake torque) [N m] for speed `v` toward `v_ref` [m/s].

        Parameters
        ----------
        dt : float
            Step [s].
        v : float
            Speed [m/s].
        v_ref : float
            Target speed [m/s].
        a_ref : float
            Feed-forward acceleration of the target [m/s²].
        """
        e = v_ref - v
        a = a_ref + self.kp * e + self.ki * self.integral
        T = self.car.mass * a * self.R
        lim = self.car.max_drive_torque
        if -lim < T < lim:   # anti-windup: integrate only when unsaturated
            self.integral += e * dt
        return (min(T, lim), 0.0) if T >= 0.0 else (0.0, min(-T, self.car.max_brake_torque))


class Path:
    """A reference path as a dense polyline (x, y) [m] with its arc length."""

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        self.x, self.y = np.asarray(x, float), np.asarray(y, float)
        ds = np.hypot(np.diff(self.x), np.diff(self.y))
        self.s = np.concatenate(([0.0], np.cumsum(ds)))
        self._i = 0

    def nearest(self, x: float, y: float, window: int = 200) -> int:
        """Index of the point nearest (x, y), searched forward from the last one."""
        i0 = self._i
        j = slice(max(i0 - 5, 0), min(i0 + window, len(self.x)))
        d = (self.x[j] - x) ** 2 + (self.y[j] - y) ** 2
        self._i = int(j.start + np.argmin(d))
        return self._i

    def lateral_error(self, x: float, y: float) -> float:
        """Signed distance of (x, y) from the path (+ = left of it) [m]."""
        i = min(self.nearest(x, y), len(self.x) - 2)
        tx, ty = self.x[i + 1] - self.x[i], self.y[i + 1] - self.y[i]
        n = math.hypot(tx, ty) or 1.0
        return ((x - self.x[i]) * -ty + (y - self.y[i]) * tx) / n


class PurePursuit:
    """Pure-pursuit steering about the rear axle (Coulter 1992) with a speed-scaled preview.

    Parameters
    ----------
    car : Vehicle
        Wheelbase and steering limit.
    path : Path
        Reference.
    preview_s : float
        Look-ahead time [s]; look-ahead distance = max(min_lookahead, preview_s·v).
    min_lookahead : float
        [m].
    ref_offset : float, optional
        Distance of the steered reference point behind the CG [m] (default: the rear axle,
        the classic pure pursuit; 0 = the CG).
    """

    def __init__(self, car: Vehicle, path: Path, preview_s: float = 0.7,
                 min_lookahead: float = 4.0, ref_offset: float | None = None) -> None:
        self.car, self.path = car, path
        self.preview_s, self.min_lookahead = preview_s, min_lookahead
        self.ref_offset = car.b if ref_offset is None else ref_offset

    def __call__(self, x: float, y: float, yaw: float, v: float) -> float:
        """Front road-wheel angle [rad] that steers the rear axle onto the path.

        Parameters
        ----------
        x, y : float
            CG position [m].
        yaw : float
            Heading [rad].
        v : float
            Speed [m/s].
        """
        b = self.ref_offset
        xr, yr = x - b * math.cos(yaw), y - b * math.sin(yaw)
        Ld = max(self.min_lookahead, self.preview_s * abs(v))
        p = self.path
        i = p.nearest(x, y)
        j = int(np.searchsorted(p.s, p.s[i] + Ld + b))
        j = min(j, len(p.x) - 1)
        dx, dy = p.x[j] - xr, p.y[j] - yr
        alpha = math.atan2(dy, dx) - yaw
        dist = max(math.hypot(dx, dy), 1e-3)
        delta = math.atan2(2.0 * self.car.wheelbase * math.sin(alpha), dist)
        m = self.car.max_steer
        return min(max(delta, -m), m)
