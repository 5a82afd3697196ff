"""Extra outputs of spec §3.15 (E111-E121).

Rolling radii, contact patch, deflection and loaded radius, carcass stiffnesses and
relaxation lengths.
"""

from __future__ import annotations

import math

import numpy as np

from pac2002_ros.model import backend
from pac2002_ros.model.common import TINY, pressure_increment, rolling_radius, vertical_stiffness


def effective_rolling_radius(params, Fz, omega, p=None):
    """Effective rolling radius Re and free radius R_omega [m] at load Fz [N], spin omega [rad/s].

    E19-E21 [P eq 1, 5, 7]; ``p`` [Pa] defaults to INFLPRES.  Floats or arrays.
    """
    p = params.INFLPRES if p is None else p
    dpi = pressure_increment(backend.PY, params, p)                      # E14
    if np.ndim(Fz) == 0 and np.ndim(omega) == 0 and np.ndim(p) == 0:
        return rolling_radius(backend.PY, params, float(Fz), float(omega), float(dpi))
    with np.errstate(all='ignore'):
        return rolling_radius(backend.NP, params, np.asarray(Fz, float),
                              np.asarray(omega, float), dpi)


def q_a(P):
    """Contact-length coefficients (Q_A1, Q_A2); the empirical fit when both are 0 (E113) [E]."""
    if P.Q_A1 == 0.0 and P.Q_A2 == 0.0:
        y = math.log10(P.UNLOADED_RADIUS * P.VERTICAL_STIFFNESS / P.FNOMIN)
        qa1 = -0.0388 * y ** 3 + 0.2509 * y ** 2 - 0.6283 * y + 0.6279
        return qa1, 1.693 * qa1 ** 2
    return P.Q_A1, P.Q_A2


def contact_half_length(xp, P, uFz, dpi):
    """Half contact length a [m] (E111-E114) [M], with the bottoming cap (E112) [E]."""
    R0 = P.UNLOADED_RADIUS
    NCz = vertical_stiffness(xp, P, dpi)                                # E111
    cap = (R0 - P.RIM_RADIUS - P.BOTTOM_OFFST) * NCz
    Fa = xp.where(R0 - uFz / NCz < P.RIM_RADIUS + P.BOTTOM_OFFST, cap, uFz)  # E112 [E]
    qa1, qa2 = q_a(P)                                                   # E113
    f = Fa / P.FNOMIN
    return R0 * (qa2 * f + qa1 * xp.sqrt(xp.where(f > 0.0, f, 0.0)))    # E114 [M]


def q_fz1(P) -> float:
    """Q_FZ1 of the MF 6.1 load-deflection law from VERTICAL_STIFFNESS (E115) [P eq 4].

    A negative discriminant (Q_FZ2 too large) gives 0 [R] (pinned by test_load_deflection_guards).
    """
    k = P.VERTICAL_STIFFNESS * P.UNLOADED_RADIUS / P.FNOMIN
    disc = k * k - 4.0 * P.Q_FZ2
    return math.sqrt(disc) if disc >= 0.0 else 0.0


def speed_force_factor(xp, P, omega, Fx, Fy):
    """Speed and horizontal-force factor of MF 6.1's load-deflection law (E116) [B A3.3].

    ``1 + Q_V2·(R0/LONGVL)·|omega| - (Q_FCX·Fx/FNOMIN)² - (Q_FCY·Fy/FNOMIN)²`` [-].
    """
    fx, fy = P.Q_FCX * Fx / P.FNOMIN, P.Q_FCY * Fy / P.FNOMIN
    return (1.0 + P.Q_V2 * (P.UNLOADED_RADIUS / P.LONGVL) * xp.abs(omega)
            - fx * fx - fy * fy)                                        # E116 [B A3.3]


def deflection(xp, P, Fz_R, R_omega, omega_out, Fx, Fy, dpi):
    """Deflection rho, loaded radius Rl [m] and vertical stiffness Cz [N/m] (E115-E118).

    Closed form of MF 6.1's load-deflection law (normative for MFeval 4.3.1).  Guards [R]:
    Q_FZ2 = 0 gives the linear law; a negative discriminant gives rho = 0.

    [R] pinned by test_load_deflection_guards.
    """
    R0, FN = P.UNLOADED_RADIUS, P.FNOMIN
    Q_FZ2 = P.Q_FZ2
    Q_FZ1 = q_fz1(P)                                                    # E115 [P eq 4]
    E = speed_force_factor(xp, P, omega_out, Fx, Fy)                    # E116 [B A3.3]
    E = E * (1.0 + P.PFZ1 * dpi) * FN
    # [R] below: not pinned: E = 0 needs 1 + PFZ1·dpi = 0 exactly
    E = xp.where(xp.abs(E) < TINY, TINY, E)                             # guard [R]
    if Q_FZ2 != 0.0:
        disc = Q_FZ1 * Q_FZ1 + 4.0 * Q_FZ2 * Fz_R / E
        x = (-Q_FZ1 + xp.sqrt(xp.where(disc > 0.0, disc, 0.0))) / (2.0 * Q_FZ2)  # E117
    else:
        # [R] below: pinned by test_load_deflection_guards
        x = xp.div(Fz_R / E, Q_FZ1)                                     # linear law [R]
    rho = xp.fmax(x * R0, 0.0)                                          # E118
    Rl = xp.fmax(R_omega - rho, 0.0)
    rho_out = xp.where(Fz_R == 0.0, 1e-6, rho)
    # [R] below: pinned by test_load_deflection_guards
    rho_out = xp.where(rho_out <= 0.0, 1e-6, rho_out)                   # guard [R]
    Cz = Fz_R / rho_out
    return rho_out, Rl, Cz


def carcass_stiffness(P, dfz, dpi):
    """Overall longitudinal and lateral carcass stiffness Cx, Cy [N/m] (E119) [P 17, 18]."""
    Cx = (P.LONGITUDINAL_STIFFNESS * (1.0 + P.PCFX1 * dfz + P.PCFX2 * dfz * dfz)
          * (1.0 + P.PCFX3 * dpi))
    Cy = (P.LATERAL_STIFFNESS * (1.0 + P.PCFY1 * dfz + P.PCFY2 * dfz * dfz)
          * (1.0 + P.PCFY3 * dpi))
    return Cx, Cy


def relaxation_lengths(xp, P, Fz, dfz, Fz0p, gamma):
    """Relaxation lengths sigma_kappa, sigma_alpha [m] (E120-E121) [M]; plain gamma."""
    R0 = P.UNLOADED_RADIUS
    sk = ((P.PTX1 + P.PTX2 * dfz) * xp.exp(-P.PTX3 * dfz) * P.LSGKP * R0 * Fz / P.FNOMIN)  # E120
    ratio = xp.where(Fz == 0.0, 0.0, xp.div(Fz, P.PTY2 * Fz0p))  # PTY2 = 0: +Inf (spec note)
    sa = (P.PTY1 * xp.sin(2.0 * xp.atan(ratio))
          * (1.0 - P.PKY3 * xp.abs(gamma)) * R0 * P.LFZO * P.LSGAL)     # E121
    return sk, sa
