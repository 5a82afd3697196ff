"""The closed loop: MuJoCo vehicle <-> tire provider, one exchange per step; log, CSV, plot.

Step k (time t_k = k·dt)::

    state_k = plant.state();  controls = maneuver.control(state_k);  road events -> set_mu
    odom_k  = plant.odometry()                      # what W/odom carries, stamped t_k
    wrench_k = tires.step(k, t_k, odom_k)          # in process, or the node over DDS
    plant.apply(wrench_k);  log row k;  plant.step()   # -> t_{k+1}

The same loop serves every provider, so the DDS lock-step run and the in-process run differ
only in how ``wrench_k`` is obtained.
"""

from __future__ import annotations

from collections.abc import Callable
import csv
import math
from pathlib import Path
import time
from typing import Any, NamedTuple

import numpy as np

from pac2002_ros.vehicle.config import WHEELS, Vehicle
from pac2002_ros.vehicle.maneuvers import Maneuver
from pac2002_ros.vehicle.plant import Plant, VehicleState
from pac2002_ros.vehicle.tires import static_loaded_radius, tire_params

BASE_COLUMNS = ('t', 'x', 'y', 'yaw', 'speed', 'yaw_rate', 'ay', 'steer', 'ax', 'vy')
WHEEL_COLUMNS = ('Fx', 'Fy', 'Fz', 'kappa', 'alpha')
COLUMNS = BASE_COLUMNS + tuple(f'{w}_{c}' for w in WHEELS for c in WHEEL_COLUMNS)
_NS = 1_000_000_000


class Result(NamedTuple):
    """A finished run."""

    maneuver: str
    vehicle: str
    tires: str
    log: dict[str, np.ndarray]     # COLUMNS -> (n,) arrays, one row per step
    metrics: dict[str, float]
    steps: int
    wall_s: float                  # wall time of the loop [s]

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall time."""
        t = self.log['t']
        return (t[-1] - t[0] + (t[1] - t[0] if len(t) > 1 else 0.0)) / max(self.wall_s, 1e-9)


def wheel_frame_forces(odom: Any, wrench: tuple[float, ...]) -> tuple[float, float, float]:
    """Fx, Fy (along / across the wheel's heading on the road), Fz (road normal) [N]."""
    x, y, z, w = odom.orientation
    ey = (2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w))
    hx, hy = ey[1], -ey[0]                      # ey x (0, 0, 1): the heading on the road
    n = math.hypot(hx, hy) or 1.0
    hx, hy = hx / n, hy / n
    F = wrench[:3]
    return hx * F[0] + hy * F[1], -hy * F[0] + hx * F[1], F[2]


def build_plant(car: Vehicle, maneuver: Maneuver, dt: float) -> tuple[Plant, float]:
    """Plant at static ride height for `maneuver` (grade, initial speed); rolling radius.

    The wheels start spinning at the free-rolling speed V/Re of their tire at the static load
    (``evaluate``'s Re, E19-E21), so that a run at speed starts without a slip transient.
    """
    from pac2002_ros.model import evaluate

    params = tire_params(car)
    rl = {w: static_loaded_radius(P, car.static_load(w)) for w, P in zip(WHEELS, params,
                                                                       strict=True)}
    plant = Plant(car, rl, dt, grade=maneuver.grade)
    v = max(maneuver.v0, 0.1)
    re = [float(evaluate(P, np.array([car.static_load(w)]), 0.0, 0.0, Vx=np.array([v])).Re[0])
          for w, P in zip(WHEELS, params, strict=True)]
    radius = sum(re) / len(re)
    plant.reset(maneuver.v0, radius)
    return plant, radius


def run(maneuver: Maneuver, car: Vehicle, tires: Any, dt: float, *, label: str = '',
        progress: Callable[[VehicleState, float], None] | None = None,
        progress_period_s: float = 1.0) -> Result:
    """Drive `maneuver` with `car` on the tire provider `tires`; return the log and metrics.

    Parameters
    ----------
    maneuver : Maneuver
        What to drive (not started yet).
    car : Vehicle
        The vehicle.
    tires : provider
        ``step(k, stamp_ns, odoms) -> wrenches``, ``set_mu``, ``slips()`` (tires.py).
    dt : float
        Step [s] (the tire node's 1/rate_hz).
    label : str
        Provider name for the result.
    progress : callable, optional
        ``progress(state, real_time_factor)`` about every `progress_period_s` wall seconds.
    progress_period_s : float
        [s].

    Returns
    -------
    Result
        Log (one row per step), metrics, timing.
    """
    plant, radius = build_plant(car, maneuver, dt)
    maneuver.start(car, dt, radius)
    n_max = round(maneuver.duration / dt)
    rows = np.zeros((n_max, len(COLUMNS)))
    wall0 = time.perf_counter()
    next_report = wall0 + progress_period_s
    k = 0
    for k in range(n_max):
        st = plant.state()
        c = maneuver.control(st)
        plant.steer_cmd, plant.drive_torque, plant.brake_torque = c.steer, c.drive, c.brake
        plant.parking = c.parking
        for w, mu in maneuver.events(st).items():
            tires.set_mu(w, mu)
        odoms = plant.odometry()
        wrenches = tires.step(k, round(st.t * _NS), odoms)
        plant.apply(wrenches)
        row = rows[k]
        row[:len(BASE_COLUMNS)] = (st.t, st.x, st.y, st.yaw, st.speed, st.yaw_rate, st.ay,
                                   st.steer, st.ax, st.vy)
        j = len(BASE_COLUMNS)
        for o, wr, (kappa, alpha) in zip(odoms, wrenches, tires.slips(), strict=True):
            row[j:j + 5] = (*wheel_frame_forces(o, wr), kappa, alpha)
            j += 5
        if maneuver.done(st):
            k += 1
            break
        plant.step()
        if progress is not None:
            now = time.perf_counter()
            if now >= next_report:
                next_report = now + progress_period_s
                progress(st, (st.t + dt) / (now - wall0))
    else:
        k = n_max
    wall = time.perf_counter() - wall0
    log = {name: rows[:k, i].copy() for i, name in enumerate(COLUMNS)}
    return Result(maneuver.name, car.name, label, log, maneuver.metrics(log), k, wall)


def write_csv(result: Result, path: str | Path, every: int = 1) -> Path:
    """Write the log as CSV (header = COLUMNS; every `every`-th row) and return the path.

    Parameters
    ----------
    result : Result
        The run.
    path : str or Path
        Output file.
    every : int
        Row decimation (1 = all steps).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = [result.log[c] for c in COLUMNS]
    with open(path, 'w', newline='', encoding='utf-8') as f:
        wr = csv.writer(f)
        wr.writerow(COLUMNS)
        for i in range(0, len(cols[0]), max(1, every)):
            wr.writerow([f'{c[i]:.10g}' for c in cols])
    return path


def summary_lines(result: Result) -> list[str]:
    """Return the metrics summary as text lines."""
    out = [f'{result.maneuver} with {result.vehicle} ({result.tires} tires): '
           f'{result.steps} steps, {result.log["t"][-1]:.2f} s simulated in '
           f'{result.wall_s:.2f} s (real-time factor {result.real_time_factor:.2f})']
    for k, v in result.metrics.items():
        out.append(f'  {k:<36} {v: .6g}')
    return out


def plot(result: Result, path: str | Path, reference: Any = None) -> Path | None:
    """Save trajectory, yaw rate, ay and tire forces as a PNG (None without matplotlib).

    Parameters
    ----------
    result : Result
        The run.
    path : str or Path
        PNG file.
    reference : (x, y) arrays, optional
        Course drawn under the trajectory.
    """
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    L = result.log
    fig, ax = plt.subplots(3, 2, figsize=(11, 9))
    a = ax[0, 0]
    if reference is not None:
        a.plot(reference[0], reference[1], 'k--', lw=0.8, label='course')
    a.plot(L['x'], L['y'], label='CG')
    a.set_xlabel('x [m]')
    a.set_ylabel('y [m]')
    a.set_title('trajectory')
    if np.ptp(L['y']) > 0.2 * np.ptp(L['x']):   # a circle: true shape; a lane change: stretched
        a.axis('equal')
    a.legend(loc='best')
    t = L['t']
    for a, key, lab in ((ax[0, 1], 'yaw_rate', 'yaw rate [rad/s]'),
                        (ax[1, 0], 'ay', 'ay [m/s²]'), (ax[1, 1], 'speed', 'speed [m/s]')):
        a.plot(t, L[key])
        a.set_ylabel(lab)
    tw = ax[1, 1].twinx()
    tw.plot(t, np.degrees(L['steer']), color='tab:orange')
    tw.set_ylabel('road-wheel steer [deg]', color='tab:orange')
    for a, comp in ((ax[2, 0], 'Fy'), (ax[2, 1], 'Fx')):
        for w in WHEELS:
            a.plot(t, L[f'{w}_{comp}'], label=w, lw=0.8)
        a.set_ylabel(f'{comp} [N] (wheel heading frame)')
        a.legend(ncol=4, loc='best')
    for a in ax.flat[1:]:
        a.grid(True, alpha=0.3)
        if a is not ax[0, 0]:
            a.set_xlabel('t [s]')
    fig.suptitle(f'{result.maneuver}: {result.vehicle}, tires {result.tires}')
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
