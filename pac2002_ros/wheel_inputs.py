"""Held inputs of the tire node's wheels: zero-order hold with plausibility checks. ROS-free.

:class:`WheelInputs` keeps the latest accepted input of every wheel in plain lists (the
model's ``WheelState`` is built on them, so an accepted value is seen by the next step
without a copy). A setter returns None (accepted) or the reason of a rejection, and a
rejected value changes nothing. The road-input topics (``W/twist``, ``W/load``,
``W/camber``, ``W/deflection``) and the hub input (``W/odom``, through
:mod:`pac2002_ros.wheels`) all end here; ros_io.py re-exports these names.
"""

from __future__ import annotations

import math

__all__ = [
    'MAX_CAMBER', 'MAX_DEFLECTION', 'MAX_LOAD', 'MAX_SPEED', 'MAX_SPIN', 'MAX_YAW_RATE',
    'NOT_FINITE', 'OUT_OF_RANGE', 'RATE_WINDOW_NS', 'WheelInputs',
]

# Plausibility limits of the inputs (beyond them a message is rejected, see WheelInputs).
MAX_SPEED = 1000.0          # |Vx|, |Vy| [m/s]
MAX_SPIN = 1.0e4            # |Ω| [rad/s]
MAX_YAW_RATE = 1.0e3        # |ψ̇| [rad/s]
MAX_CAMBER = 0.5 * math.pi  # |γ| [rad], exclusive
MAX_LOAD = 1.0e7            # Fz [N]
MAX_DEFLECTION = 10.0       # |ρ| [m]
RATE_WINDOW_NS = 100_000_000  # longest message gap used for the deflection rate [ns]

# Rejection reasons returned by the WheelInputs setters (None = accepted).
NOT_FINITE = 'not finite'
OUT_OF_RANGE = 'out of range'


class WheelInputs:
    """Latest accepted inputs of N wheels (zero-order hold): lists of N floats.

    A message is accepted only when every field it carries is finite and within the
    plausibility limits of this module; a rejected message changes nothing (the last good
    values and their receive times stay). A negative load is a lifted wheel and is stored as
    0 N. Receive times are node-clock nanoseconds; 0 means "never received".

    Every accepted value sets :attr:`changed` (the node's timer clears it when it has
    classified the wheels and set their loads: no input changed, no work to redo).

    Parameters
    ----------
    n : int
        Number of wheels.
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.Vx = [0.0] * n          # [m/s]
        self.Vy = [0.0] * n          # [m/s]
        self.omega = [0.0] * n       # [rad/s]
        self.yaw_rate = [0.0] * n    # [rad/s]
        self.gamma = [0.0] * n       # [rad], 0 until received
        self.Fz = [0.0] * n          # [N]
        self.rho = [0.0] * n         # [m]
        self.rho_dot = [0.0] * n     # [m/s], from consecutive deflection messages
        self.twist_ns = [0] * n
        self.load_ns = [0] * n
        self.deflection_ns = [0] * n
        self.changed = True          # a value was accepted since the owner last cleared it

    def set_twist(self, i: int, vx: float, vy: float, om: float, yr: float, now_ns: int
                  ) -> str | None:
        """Store wheel `i`'s Vx, Vy [m/s], Ω, ψ̇ [rad/s]; return a rejection reason or None."""
        isfinite = math.isfinite
        if not (isfinite(vx) and isfinite(vy) and isfinite(om) and isfinite(yr)):
            return NOT_FINITE
        if abs(vx) > MAX_SPEED or abs(vy) > MAX_SPEED or abs(om) > MAX_SPIN \
                or abs(yr) > MAX_YAW_RATE:
            return OUT_OF_RANGE
        self.Vx[i] = vx
        self.Vy[i] = vy
        self.omega[i] = om
        self.yaw_rate[i] = yr
        self.twist_ns[i] = now_ns
        self.changed = True
        return None

    def set_load(self, i: int, value: float, now_ns: int) -> str | None:
        """Store wheel `i`'s load Fz [N] (< 0 stored as 0: lifted); return a reason or None."""
        if not math.isfinite(value):
            return NOT_FINITE
        if value > MAX_LOAD:
            return OUT_OF_RANGE
        self.Fz[i] = value if value > 0.0 else 0.0   # spec §1.1: negative load -> 0
        self.load_ns[i] = now_ns
        self.changed = True
        return None

    def set_camber(self, i: int, value: float) -> str | None:
        """Store wheel `i`'s inclination γ [rad]; return a rejection reason or None."""
        if not math.isfinite(value):
            return NOT_FINITE
        if not abs(value) < MAX_CAMBER:
            return OUT_OF_RANGE
        self.gamma[i] = value
        self.changed = True
        return None

    def set_deflection(self, i: int, value: float, now_ns: int) -> str | None:
        """Store wheel `i`'s tire deflection ρ [m]; return a rejection reason or None.

        The rate ρ̇ is the difference quotient over the receive times of two consecutive
        accepted messages (0 when the previous one is older than RATE_WINDOW_NS; kept when
        both arrive at the same clock time, e.g. within one /clock tick).
        """
        if not math.isfinite(value):
            return NOT_FINITE
        if abs(value) > MAX_DEFLECTION:
            return OUT_OF_RANGE
        gap = now_ns - self.deflection_ns[i]
        if self.deflection_ns[i] == 0 or gap > RATE_WINDOW_NS or gap < 0:
            self.rho_dot[i] = 0.0
        elif gap > 0:
            self.rho_dot[i] = (value - self.rho[i]) * 1e9 / gap
        self.rho[i] = value
        self.deflection_ns[i] = now_ns
        self.changed = True
        return None
