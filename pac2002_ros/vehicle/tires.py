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
    """The .tir file of a vehicle's ``tires.W.file``: '' = packaged default, path or name.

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
    """Loaded radius Rl = R0 - rho [m] at which the tire's vertical model gives `Fz` [N]."""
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


class InProcessTires:
    """The tire node's hub-mode computation, called directly (no DDS).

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

    def __init__(self, car: Vehicle, dt: float, model: str = DEFAULT_MODEL,
                 preset: str = 'mfeval') -> None:
        try:
            from pac2002_ros.model import hub
        except ImportError:
            from pac2002_ros.vehicle import _hub_provisional as hub

        self.wheels = WHEELS
        self.dt = dt
        self.base = tire_params(car)
        self._mu = [1.0] * len(WHEELS)
        self.hub = hub.HubWheels(self.base, car.sides, model, preset=preset)

    @property
    def last_rows(self) -> list[tuple[float, ...]]:
        """The model's TireForces rows of the last step (Fx Fy Fz ... kappa alpha ...)."""
        return self.hub.last_rows

    def step(self, k: int, stamp_ns: int, odoms) -> list[tuple[float, ...]]:
        """Wrenches (fixed frame, wheel centre) for the wheel odometry of step `k`.

        Parameters
        ----------
        k : int
            Step index (unused in process; the DDS provider stamps with it).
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
        """Friction factor of one wheel (the node's ``W.mu``)."""
        i = self.wheels.index(wheel)
        self._mu[i] = mu
        self.hub.set_params(i, with_mu(self.base[i], mu))

    def close(self) -> None:
        """Nothing to release."""
