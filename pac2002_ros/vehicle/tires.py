"""Tire force providers of the closed loop: wheel odometry in, hub wrenches out.

A provider has ``wheels``, ``step(k, stamp_ns, odoms) -> list of 6-tuples`` (per wheel the
force and moment of the road on the wheel at its centre, fixed frame: the node's hub-mode
``W/wrench``), ``set_mu(wheel, mu)`` and ``close()``.  :class:`InProcessTires` runs the tire
node's hub path without DDS: the same model package (``make_model``), the same hub geometry
(``model/hub.py``) in the same order as ``TireNode`` in hub mode.  The DDS provider lives in
``vehicle_sim.py`` (ROS glue).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

from pac2002_ros.errors import ParamError
from pac2002_ros.model import read_tir
from pac2002_ros.vehicle.config import WHEELS, Vehicle

DEFAULT_MODEL = 'contact_mass'


def resolve_tire(value: str) -> Path:
    """Return the .tir file of a vehicle's ``tires.W.file``: '' = packaged default, path or name.

    Parameters
    ----------
    value : str
        The file entry.

    Returns
    -------
    pathlib.Path
        An existing file.
    """
    from pac2002_ros import resources

    if value == '':
        return resources.default_tir_path()
    path = Path(os.path.expanduser(value))
    if path.is_file():
        return path
    try:
        return resources.tir_path(value)
    except (FileNotFoundError, ValueError):
        raise ParamError('tires.file', value, 'no such file (neither a path nor a packaged '
                         'tire)') from None


def tire_params(car: Vehicle) -> list[Any]:
    """TireParams of every wheel of `car` (WHEELS order)."""
    cache: dict[Path, Any] = {}
    out = []
    for f in car.tire_files:
        p = resolve_tire(f)
        if p not in cache:
            cache[p] = read_tir(p)
        out.append(cache[p])
    return out


def with_mu(P: Any, mu: float) -> Any:
    """`P` with LMUX and LMUY multiplied by `mu` (the node's ``W.mu``)."""
    return dataclasses.replace(P, LMUX=P.LMUX * mu, LMUY=P.LMUY * mu)


def static_loaded_radius(P: Any, Fz: float, preset: str = 'mfeval') -> float:
    """Return the loaded radius R0 - rho [m] at which the vertical model gives `Fz` [N]."""
    from pac2002_ros.model.vertical import VerticalModel

    vm = VerticalModel(P, preset)
    lo, hi = 0.0, 0.5 * P.UNLOADED_RADIUS
    for _ in range(80):   # bisection on the monotone elastic law
        mid = 0.5 * (lo + hi)
        if vm.force(mid) < Fz:
            lo = mid
        else:
            hi = mid
    return P.UNLOADED_RADIUS - 0.5 * (lo + hi)


class HubWheels:
    """The tire node's per-step hub-input computation for N wheels, without ROS.

    The same calls in the same order as ``TireNode`` with ``W.input: hub`` (node.py:
    ``_odom_cb``, ``_update_live``, ``_on_timer``, ``_publish``): ``hub_kinematics_one`` on
    each W/odom, the wheel state held (``ros_io.WheelInputs.set_twist``), Fz from the tire's
    vertical model with the E116 terms of the previous step's Fx, Fy, one ``step_rows`` of
    the transient model (spec §1.5 mirrored wheels wrapped in ``MirroredModel``), and
    ``road_wrench_one`` back to the wheel centre in the fixed frame.

    Parameters
    ----------
    params : sequence of TireParams
        Per wheel.
    sides : sequence of str
        'left' / 'right' per wheel ('' = as measured).
    model : str
        Transient model name.
    preset : str
        'mfeval' or 'pac2002'.
    road_height : float
        Road plane z [m].
    """

    def __init__(self, params, sides, model: str, preset: str = 'mfeval',
                 road_height: float = 0.0) -> None:
        from pac2002_ros.model.side import MirroredModel, mirror_flags
        from pac2002_ros.model.transient import WheelState, make_model
        from pac2002_ros.model.vertical import VerticalModel

        n = len(params)
        self.n = n
        self.params = list(params)
        self.preset = preset
        self.road_height = road_height
        self.mirror = mirror_flags(self.params, sides)
        self.model = make_model(model, self.params, n_wheels=n, preset=preset)
        if any(self.mirror):
            self.model = MirroredModel(self.model, self.mirror)
        self._vertical_cls = VerticalModel
        self.vertical = [VerticalModel(P, preset) for P in self.params]
        self.fz = [0.0] * n
        self.Vx, self.Vy, self.omega, self.yaw_rate, self.gamma, self.rho, self.rho_dot = (
            [0.0] * n for _ in range(7))
        self.wheel = WheelState(self.Vx, self.Vy, self.omega, self.yaw_rate, self.gamma,
                                self.fz)
        self.last_fxy = ([0.0] * n, [0.0] * n)
        self.hub: list[Any] = [None] * n
        self.last_rows: list[tuple[float, ...]] = [(0.0,) * 13] * n

    def set_params(self, i: int, P: Any) -> None:
        """Swap wheel `i`'s parameters (states kept; the node's post-set path)."""
        self.params[i] = P
        self.model.set_params(i, P)
        self.vertical[i] = self._vertical_cls(P, self.preset)

    def step(self, dt: float, odoms) -> list[tuple[float, ...]]:
        """One node step: odometry in, road-on-wheel wrenches (fixed frame, centre) out.

        Parameters
        ----------
        dt : float
            Step [s].
        odoms : sequence of WheelOdom
            Per wheel.

        Returns
        -------
        list of tuple
            Per wheel (Fx, Fy, Fz, Mx, My, Mz).
        """
        from pac2002_ros.model.hub import hub_kinematics_one, road_wrench_one

        for i, o in enumerate(odoms):
            k = hub_kinematics_one(o.position, o.orientation, o.linear, o.angular,
                                   self.road_height, self.params[i].UNLOADED_RADIUS)
            if not k.valid:
                raise ValueError(f'wheel {i}: odometry rejected ({o})')
            self.Vx[i], self.Vy[i], self.omega[i], self.yaw_rate[i] = (
                k.Vx, k.Vy, k.omega, k.yaw_rate)
            self.gamma[i], self.rho[i], self.rho_dot[i] = k.gamma, k.rho, k.rho_dot
            self.hub[i] = (k, o.position)
        for i in range(self.n):   # Fz from deflection, E116 terms from the last step
            self.fz[i] = float(self.vertical[i].force(
                self.rho[i], self.rho_dot[i], self.gamma[i], self.omega[i],
                self.last_fxy[0][i], self.last_fxy[1][i]))
        rows = self.model.step_rows(dt, self.wheel)
        self.last_rows = rows
        out = []
        for i, r in enumerate(rows):
            self.last_fxy[0][i], self.last_fxy[1][i] = r[0], r[1]
            k, pos = self.hub[i]
            f, m = road_wrench_one(k.axes, k.contact, pos, r[:3], r[3:6])
            out.append((*f, *m))
        return out


class InProcessTires:
    """The tire node's hub-mode computation, called directly (no DDS): :class:`HubWheels`.

    Parameters
    ----------
    car : Vehicle
        Tire files and sides per wheel.
    dt : float
        Step [s] (1/rate_hz of the node).
    model : str
        Transient model name (``make_model``).
    preset : str
        'mfeval' or 'pac2002'.
    """

    label = 'inprocess'

    def __init__(self, car: Vehicle, dt: float, model: str = DEFAULT_MODEL,
                 preset: str = 'mfeval') -> None:
        self.wheels = WHEELS
        self.dt = dt
        self.base = tire_params(car)
        self.mu = [1.0] * len(WHEELS)
        self.hub = HubWheels(self.base, car.sides, model, preset=preset)

    def step(self, k: int, stamp_ns: int, odoms) -> list[tuple[float, ...]]:
        """Wrenches (fixed frame, wheel centre) for the wheel odometry of step `k`.

        Parameters
        ----------
        k : int
            Step index (unused in process).
        stamp_ns : int
            Time of the odometry [ns] (unused in process).
        odoms : sequence of WheelOdom
            Per wheel in WHEELS order.

        Returns
        -------
        list of tuple
            Per wheel (Fx, Fy, Fz, Mx, My, Mz) [N], [N m].
        """
        return self.hub.step(self.dt, odoms)

    def slips(self) -> list[tuple[float, float]]:
        """(kappa, alpha) of every wheel at the last step (the node's W/slip values)."""
        return [(r[6], r[7]) for r in self.hub.last_rows]

    def set_mu(self, wheel: str, mu: float) -> None:
        """Friction factor of one wheel (the node's ``W.mu``; no change, no swap, as there)."""
        i = self.wheels.index(wheel)
        if mu != self.mu[i]:
            self.mu[i] = mu
            self.hub.set_params(i, self.base[i] if mu == 1.0 else with_mu(self.base[i], mu))

    def close(self) -> None:
        """Nothing to release."""
