"""Tire force providers of the closed loop: wheel odometry in, hub wrenches out.

A provider has ``wheels``, ``step(k, stamp_ns, odoms) -> list of 6-tuples`` (per wheel the
force and moment of the road on the wheel at its centre, fixed frame: the node's hub-mode
``W/wrench``), ``set_mu(wheel, mu)`` and ``close()``.  :class:`InProcessTires` runs the tire
node's hub path without DDS: the node's own ROS-free wheel pipeline
(:class:`pac2002_ros.wheels.TireWheels`: hub geometry, vertical load with the E116 terms,
model step, road wrench at the wheel centre) in the node's order.  The DDS provider lives in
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
from pac2002_ros.wheels import TireWheels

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


class InProcessTires:
    """The tire node's hub-mode computation, called directly (no DDS): ``TireWheels.step``.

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
        self.pipeline = TireWheels.for_hub(self.base, car.sides, model, preset=preset)

    def step(self, k: int, stamp_ns: int, odoms) -> list[tuple[float, ...]]:
        """Wrenches (fixed frame, wheel centre) for the wheel odometry of step `k`.

        Parameters
        ----------
        k : int
            Step index (unused in process).
        stamp_ns : int
            Time of the odometry [ns]: the inputs' receive time (nothing in process
            depends on it).
        odoms : sequence of WheelOdom
            Per wheel in WHEELS order.

        Returns
        -------
        list of tuple
            Per wheel (Fx, Fy, Fz, Mx, My, Mz) [N], [N m].
        """
        return self.pipeline.step(self.dt, odoms, max(stamp_ns, 1))

    def slips(self) -> list[tuple[float, float]]:
        """(kappa, alpha) of every wheel at the last step (the node's W/slip values)."""
        rows = self.pipeline.last_rows
        if rows is None:   # before the first step
            return [(0.0, 0.0)] * len(self.wheels)
        return [(r[6], r[7]) for r in rows]

    def set_mu(self, wheel: str, mu: float) -> None:
        """Friction factor of one wheel (the node's ``W.mu``; no change, no swap, as there)."""
        i = self.wheels.index(wheel)
        if mu != self.mu[i]:
            self.mu[i] = mu
            self.pipeline.set_params(i, self.base[i] if mu == 1.0
                                     else with_mu(self.base[i], mu))

    def close(self) -> None:
        """Nothing to release."""
