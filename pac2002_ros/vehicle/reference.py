"""Linear single-track (bicycle) reference of a vehicle description, from the tire model.

Axle cornering stiffness ``C = 2·Kya(Fz_static)`` (``evaluate``'s Kya, E44), axle aligning
stiffness ``N = 2·∂Mz/∂α``, camber stiffnesses ``G = 2·∂Fy/∂γ`` and ``N_γ = 2·∂Mz/∂γ`` at
α = γ = 0 (central differences of ``evaluate``), at the static axle loads.  The wheels of the
reference vehicle stay normal to the body (vertical slide suspensions), so their camber is
the body's roll angle to the road, ``γ = φ = m·h·ay / Σ K_axle`` with each axle's roll
stiffness ``K_axle = 1/(1/(k·t²/2 + K_bar) + 1/(c_z·t²/2))`` (suspension in series with the
tires' vertical stiffness c_z; roll centre at the road).  The lateral load transfer of an
axle, ``ΔFz = m·h·ay·(K_axle/ΣK)/t`` per wheel, changes the rolling resistance of its outer
and inner wheel in opposite directions (``Fx = My/Rl`` of a free-rolling wheel, ``evaluate``'s
rolling-resistance My), so the axle adds the yaw moment ``M_rr = t·∂Fx/∂Fz·ΔFz`` [R: first
order in ay; pinned by test_closed_loop.py::test_understeer_gradient_matches_single_track].
Steady
state of

    Fy_f + Fy_r = m·ay,    a·Fy_f - b·Fy_r + Mz_f + Mz_r + M_rr = 0,
    Fy = C·α + G·φ,  Mz = N·α + N_γ·φ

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

D_ALPHA = 1e-4   # central-difference step of ∂Mz/∂α, ∂Fy/∂γ [rad]
D_FZ = 0.05      # relative central-difference step of ∂Fx/∂Fz [-]


class SingleTrack(NamedTuple):
    """Linear single-track parameters and results."""

    C_front: float       # axle cornering stiffness (ISO sign, < 0) [N/rad]
    C_rear: float
    N_front: float       # axle aligning stiffness [N m/rad]
    N_rear: float
    G_front: float       # axle camber stiffness [N/rad]
    G_rear: float
    roll_gradient: float   # body roll per lateral acceleration [rad/(m/s²)]
    M_rr: float          # rolling-resistance yaw moment per lateral acceleration [N m/(m/s²)]
    K: float             # understeer gradient [rad/(m/s²)]
    K_no_Mz: float       # the same without the aligning moments (the textbook formula)

    def yaw_rate_gain(self, car: Vehicle, speed: float) -> float:
        """Steady yaw-rate gain r/δ [1/s] at `speed` [m/s] (road-wheel angle δ)."""
        return speed / (car.wheelbase + self.K * speed * speed)


def single_track(car: Vehicle, preset: str = 'mfeval') -> SingleTrack:
    """Return the linear single-track model of `car` at its static axle loads.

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
    C, N, G, Ng, Kt, dFx = ([0.0, 0.0] for _ in range(6))
    for w, P in params.items():
        i = car.axle(w)
        Fz0 = car.static_load(w)
        dF = D_FZ * Fz0
        Fz = np.array([Fz0] * 5 + [Fz0 - dF, Fz0 + dF])
        alpha = np.array([0.0, -D_ALPHA, D_ALPHA, 0.0, 0.0, 0.0, 0.0])
        gamma = np.array([0.0, 0.0, 0.0, -D_ALPHA, D_ALPHA, 0.0, 0.0])
        o = evaluate(P, Fz, 0.0, alpha, gamma, preset=preset)
        C[i] += float(o.Kya[0])
        N[i] += float(o.Mz[2] - o.Mz[1]) / (2.0 * D_ALPHA)
        G[i] += float(o.Fy[4] - o.Fy[3]) / (2.0 * D_ALPHA)
        Ng[i] += float(o.Mz[4] - o.Mz[3]) / (2.0 * D_ALPHA)
        Kt[i] = float(o.Cz[0])
        Fx_rr = o.My / o.Rl          # free rolling: My - Rl·Fx = 0 about the axle (hub.py)
        dFx[i] = float(Fx_rr[6] - Fx_rr[5]) / (2.0 * dF)   # ∂Fx/∂Fz (same tire both sides)
    m, a, b, L = car.mass, car.a, car.b, car.wheelbase
    K_axle = []
    for i in (0, 1):
        t2 = 0.5 * car.track[i] ** 2
        K_axle.append(1.0 / (1.0 / (car.spring[i] * t2 + car.anti_roll[i])
                             + 1.0 / (Kt[i] * t2)))
    K_roll = sum(K_axle)
    phi = m * car.h / K_roll          # roll (= camber of every wheel) per m/s² of ay
    # outer wheel +ΔFz, inner -ΔFz: yaw moment t·∂Fx/∂Fz·ΔFz per axle (outer on the right)
    M_rr = sum(2.0 * dFx[i] * m * car.h * K_axle[i] / K_roll * 0.5 for i in (0, 1))
    # per m/s² of ay: [C_f, C_r; a C_f + N_f, -b C_r + N_r] [α_f, α_r] = [m - G φ, b G_r φ ...]
    A = np.array([[C[0], C[1]], [a * C[0] + N[0], -b * C[1] + N[1]]])
    rhs = np.array([m - (G[0] + G[1]) * phi,
                    -(a * G[0] - b * G[1] + Ng[0] + Ng[1]) * phi - M_rr])
    af, ar = np.linalg.solve(A, rhs)
    K = -(af - ar)
    K0 = m / L * (b / -C[0] - a / -C[1])
    return SingleTrack(C[0], C[1], N[0], N[1], G[0], G[1], float(phi), float(M_rr), float(K),
                       float(K0))
