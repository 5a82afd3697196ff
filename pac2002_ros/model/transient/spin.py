"""Transient spin phi_M for turn slip and parking (spec §5.3, E141-E144, [S 79-80]) [R].

Plain-float helpers for the per-wheel loops of the stretched-string and contact-mass models.
The ODE of E141-E142 is linear in phi_M once the saturation factor is frozen over a step, so it
is advanced with its exact exponential (zero-order hold), finite at Vx = 0 (integrator limit).

[R] pinned by test_t1_parking_loop_memory_is_that_of_e142.
"""

from __future__ import annotations

import math

from pac2002_ros.model import backend
from pac2002_ros.model.kinematics import PSIDOT_SIGN
from pac2002_ros.model.turn_slip import MZPHI_INF_MIN, spin_bracket

# [R] below: pinned by test_absurd_but_finite_inputs
SPIN_R0_MAX = 1e3   # state bound |phi_M|·R0 <= 1e3 (finite under any input; §5 "finite") [R]
X_SMALL = 1e-9      # below this lambda·dt the exponential update uses its 2-term series


def relax(lam: float, dt: float) -> tuple[float, float]:
    """Exact zero-order-hold factors of dx/dt = -lam·x + b over ``dt`` [s].

    Returns ``(e, phi1)`` with ``x(dt) = e·x(0) + phi1·b``: ``e = exp(-lam·dt)`` and
    ``phi1 = (1 - e)/lam``, which tends to ``dt`` as lam -> 0 (pure integrator).
    """
    x = lam * dt
    if x < X_SMALL:
        return 1.0 - x, dt * (1.0 - 0.5 * x)
    return math.exp(-x), -math.expm1(-x) / lam


def spin_forcing(yaw_rate: float, omega: float, gamma: float, eps_g: float, Vx: float) -> float:
    """Right-hand side term of E141: ``-(psidot - (1 - eps_gamma)·Omega·sin gamma)·sgn⁺(Vx)``.

    ``psidot = PSIDOT_SIGN·yaw_rate`` (yaw rate about the downward normal, see kinematics.py).
    """
    # [R] below: pinned by test_converges_to_steady_state
    s = -1.0 if Vx < 0.0 else 1.0                                       # sgn⁺ (§0.2) [R]
    # [R] below: pinned by test_spin_moment_opposes_yaw
    psidot = PSIDOT_SIGN * yaw_rate                                     # [R] kinematics.py
    return -spin_bracket(backend.PY, psidot, eps_g, omega, gamma) * s   # E141 [S 57]


def low_speed_weight(w: float, VXLOW: float) -> float:
    """w_Vlow = ½·(1 + cos(π·|Vx|/VXLOW)) for |Vx| <= VXLOW, else 0 (E142); 1 at standstill."""
    if w >= VXLOW:
        return 0.0
    # [R] below: pinned by test_t1_parking_loop_memory_is_that_of_e142
    return 0.5 * (1.0 + math.cos(math.pi * w / VXLOW))                   # E142 [R]


def advance_spin(phiM: float, b: float, w: float, sigma: float, dt: float, Mzphi: float,
                 Mzphi_inf: float, VXLOW: float, R0: float) -> float:
    """Advance the transient spin phi_M [1/m] by ``dt`` (E141-E142).

    Parameters
    ----------
    phiM : float
        Transient spin at the start of the step [1/m].
    b : float
        Forcing of E141 [rad/s] (:func:`spin_forcing`).
    w : float
        |Vx| [m/s].
    sigma : float
        Spin relaxation length sigma_phi [m] (> 0).
    dt : float
        Step [s].
    Mzphi, Mzphi_inf : float
        Spin moment Drphi(phi_M) (E143) and its limit (E67) [N m] at the start of the step.
    VXLOW : float
        Low-speed threshold [m/s].
    R0 : float
        Unloaded radius [m] (state bound).

    Returns
    -------
    float
        phi_M at the end of the step [1/m].
    """
    rate_bar = (b - w * phiM) / sigma                                   # E141 (unsaturated)
    same = (phiM > 0.0 and rate_bar > 0.0) or (phiM < 0.0 and rate_bar < 0.0)
    p = low_speed_weight(w, VXLOW) if same else 0.0                     # E142 loading rule
    ratio = Mzphi / max(Mzphi_inf, MZPHI_INF_MIN)                       # guard §5.3
    g = 1.0 - p * ratio * ratio                                         # E142 [S 79]
    if g < 0.0:
        g = 0.0                                                         # guard §5.3
    e, phi1 = relax(g * w / sigma, dt)
    phiM = phiM * e + (g * b / sigma) * phi1                            # exact ZOH of E141-E142
    lim = SPIN_R0_MAX / R0
    return lim if phiM > lim else (-lim if phiM < -lim else phiM)
