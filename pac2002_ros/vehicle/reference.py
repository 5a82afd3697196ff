"""Linear single-track (bicycle) reference of a vehicle description, from the tire model.

Axle cornering stiffness ``C = 2·Kya(Fz_static)`` (``evaluate``'s Kya, E44) and axle aligning
stiffness ``N = 2·∂Mz/∂α`` at α = 0 (central difference of ``evaluate``'s Mz), at the static
axle loads; steady state of

    Fy_f + Fy_r = m·ay,    a·Fy_f - b·Fy_r + Mz_f + Mz_r = 0,    Fy = C·α,  Mz = N·α

(ISO signs: α and Fy of opposite sign).  Then ``δ = L/R - (α_f - α_r)`` gives the understeer
gradient K = dδ/d(ay) at constant radius and the steady yaw-rate gain ``r/δ = V/(L + K·V²)``
(Mitschke & Wallentowitz, Dynamik der Kraftfahrzeuge, ch. 30; Pacejka 2012 §1.3).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pac2002_ros.model import evaluate
from pac2002_ros.vehicle.config import WHEELS, Vehicle
from pac2002_ros.vehicle.tires import tire_params

D_ALPHA = 1e-4   # central-difference step of ∂Mz/∂α [rad]


class SingleTrack(NamedTuple):
    """Linear single-track parameters and results."""

    C_front: float       # axle cornering stiffness (ISO sign, < 0) [N/rad]
    C_rear: float
    N_front: float       # axle aligning stiffness [N m/rad]
    N_rear: float
    K: float             # understeer gradient [rad/(m/s²)]
    K_no_Mz: float       # the same without the aligning moments (the textbook formula)

    def yaw_rate_gain(self, car: Vehicle, speed: float) -> float:
        """Steady yaw-rate gain r/δ [1/s] at `speed` [m/s] (road-wheel angle δ)."""
        return speed / (car.wheelbase + self.K * speed * speed)


def single_track(car: Vehicle, preset: str = 'mfeval') -> SingleTrack:
    """The linear single-track model of `car` at its static axle loads.

    Parameters
    ----------
    car : Vehicle
        The description (tires per wheel; the axle's two tires are averaged).
    preset : str
        Steady-state preset of ``evaluate``.

    Returns
    -------
    SingleTrack
        Stiffnesses and the understeer gradient.
    """
    params = dict(zip(WHEELS, tire_params(car), strict=True))
    C, N = [0.0, 0.0], [0.0, 0.0]
    for w, P in params.items():
        i = car.axle(w)
        Fz = np.array([car.static_load(w)] * 3)
        alpha = np.array([0.0, -D_ALPHA, D_ALPHA])
        o = evaluate(P, Fz, 0.0, alpha, preset=preset)
        C[i] += float(o.Kya[0])
        N[i] += float(o.Mz[2] - o.Mz[1]) / (2.0 * D_ALPHA)
    m, a, b, L = car.mass, car.a, car.b, car.wheelbase
    # per m/s² of ay: [C_f, C_r; a C_f + N_f, -b C_r + N_r] [α_f, α_r] = [m, 0]
    A = np.array([[C[0], C[1]], [a * C[0] + N[0], -b * C[1] + N[1]]])
    af, ar = np.linalg.solve(A, np.array([m, 0.0]))
    K = -(af - ar)
    K0 = m / L * (b / -C[0] - a / -C[1])
    return SingleTrack(C[0], C[1], N[0], N[1], float(K), float(K0))
