"""Wheel kinematics: slip velocities, slips, turn slip and spin (spec §1.2-§1.3, [S 7-13, 57]).

Written once against a backend ``xp`` (STYLE §3.4): ``backend.PY`` for the per-wheel float
loop of the transient models, ``backend.NP`` for arrays (:func:`slips`).  Inputs are in the
wheel's road-plane frame, ISO-W (x forward, y left, z up), SI.

Low-speed guards (all cited, all finite for finite inputs):

* ``kappa = -Vsx / V_d`` with ``V_d = sgn⁺(Vx)·max(|Vx|, v_low)``: the spec §1.2 decision
  kappa = -Vsx/Vx (so kappa < 0 is braking in either travel direction), with |Vx| floored at
  ``v_low`` (= VXLOW in the models).  Below VXLOW this is MFeval's low-speed rule kappa·w_l
  (P6/P9: kappa·|Vx|/VXLOW); sgn⁺ keeps it continuous through Vx = 0 from above [R].
* ``alpha = atan2(Vsy, |Vx|)``: tan(alpha) = Vsy/|Vx| (E6), ±π/2 when sliding sideways at
  Vx = 0 and 0 at Vx = Vsy = 0.
* ``phit``, ``phi`` (E7, E8) use the same guarded ``V_d`` (the low-speed denominator of E27).

Sign of the yaw rate in the spin formulas [R]: E7, E8 and E141 are the book's formulas, whose
psidot turns about the *downward* road normal.  The WheelState ``yaw_rate`` turns about the
upward normal (ISO-W z up), so ``psidot = PSIDOT_SIGN·yaw_rate`` with PSIDOT_SIGN = -1.  Only
this sign makes the spin of E8 physically one quantity, the angular velocity of the contact
patch about the normal, ``yaw_rate + (1 - eps_gamma)·Omega·sin(gamma)`` (a wheel inclined by
gamma > 0 about x_W rolls with +Omega·sin(gamma) about z_W), and makes the spin moment Drphi
(E71), whose camber stiffness Kzgr0 ~ QDZ8 < 0 is fitted from camber data, oppose the yaw
rotation: the parking torque dissipates energy (test_spin_moment_opposes_yaw).  With
PSIDOT_SIGN = +1 the parking loop of T1 would feed energy into the steering.

[R] pinned by test_spin_moment_opposes_yaw.

[R] pinned by test_kappa_low_speed_floor_and_continuity.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from pac2002_ros.model import backend
from pac2002_ros.model.common import fz0_prime, load_increment
from pac2002_ros.model.turn_slip import eps_gamma, spin_bracket

# [R] below: pinned by test_spin_moment_opposes_yaw
PSIDOT_SIGN = -1.0  # psidot of E7/E8/E141 (about the downward normal) = PSIDOT_SIGN·yaw_rate [R]


class Slips(NamedTuple):
    """Kinematic slip quantities of one or more wheels (floats or (N,) arrays)."""

    Vsx: Any     # longitudinal slip velocity Vx - Re·Omega [m/s] (E2)
    Vsy: Any     # lateral slip velocity [m/s] (E3)
    kappa: Any   # longitudinal slip -Vsx/V_d [-] (E5, spec §1.2 decision)
    alpha: Any   # slip angle [rad] (E6)
    phit: Any    # turn slip [1/m] (E7)
    phi: Any     # spin [1/m] (E8)


def eps_gamma_at_load(xp, P, Fz):
    """Camber reduction factor εγ (E9 = E25) [S 58] [B 4.90] at load ``Fz`` [N]."""
    Fz0p = fz0_prime(xp, P)                                             # E12 [B 4.E1]
    dfz = load_increment(xp, Fz, Fz0p)                                  # E13 [B 4.E2a]
    return eps_gamma(xp, P, dfz)                                        # E9 [S 58]


def guarded_speed(xp, Vx, v_low):
    """Signed speed denominator ``sgn⁺(Vx)·max(|Vx|, v_low)`` [m/s] (§3.2 P5-P9, E27) [R].

    [R] pinned by test_guarded_speed.
    """
    a = xp.abs(Vx)
    return xp.sgnp(Vx) * xp.where(a > v_low, a, v_low)


def wheel_slips(xp, Vx, Vy, omega, yaw_rate, gamma, Re, eps_g, v_low) -> Slips:
    """Slip velocities, slips, turn slip and spin of a wheel (E2-E8).

    Parameters
    ----------
    xp : backend namespace
        ``backend.PY`` (floats) or ``backend.NP`` (arrays).
    Vx, Vy : float or array
        Wheel-centre velocity in the road plane [m/s] (ISO-W; Vcx = Vx, Vsy = Vy).
    omega : float or array
        Wheel spin rate [rad/s] (> 0 rolling forward).
    yaw_rate : float or array
        Yaw rate of the wheel about the road normal [rad/s].
    gamma : float or array
        Inclination angle [rad].
    Re : float or array
        Effective rolling radius [m] (E21).
    eps_g : float or array
        Camber reduction factor εγ (E9).
    v_low : float
        Speed floor of the slip denominators [m/s] (> 0; the models use VXLOW).

    Returns
    -------
    Slips
        Vsx, Vsy [m/s], kappa [-], alpha [rad], phit, phi [1/m].
    """
    Vsx = Vx - Re * omega                                               # E2 [S 8]
    Vsy = Vy                                                            # E3 [S 9]
    Vd = guarded_speed(xp, Vx, v_low)
    kappa = -Vsx / Vd                                                   # E5 [S 11], §1.2
    alpha = xp.atan2(Vsy, xp.abs(Vx))                                   # E6 [S 12]
    # [R] below: pinned by test_spin_moment_opposes_yaw
    psidot = PSIDOT_SIGN * yaw_rate                                     # [R] see module doc
    phit = -psidot / Vd                                                 # E7 [S 13] [B 4.75]
    b = spin_bracket(xp, psidot, eps_g, omega, gamma)
    phi = -b / Vd                                                       # E8 [S 57] [B 4.76]
    return Slips(Vsx, Vsy, kappa, alpha, phit, phi)


def slips(Vx, Vy, omega, yaw_rate, gamma, Re, eps_g=0.0, v_low=1.0) -> Slips:
    """Array version of :func:`wheel_slips` (numpy backend); inputs broadcast, SI units.

    Parameters
    ----------
    Vx, Vy : array_like
        Wheel-centre velocity [m/s] (ISO-W road plane).
    omega : array_like
        Spin rate [rad/s].
    yaw_rate : array_like
        Yaw rate about the road normal [rad/s].
    gamma : array_like
        Inclination angle [rad].
    Re : array_like
        Effective rolling radius [m].
    eps_g : array_like
        Camber reduction factor (E9).
    v_low : float
        Speed floor of the denominators [m/s], > 0 (VXLOW).

    Returns
    -------
    Slips
        Each field an array of the broadcast shape.
    """
    arr = np.broadcast_arrays(*(np.asarray(x, dtype=float)
                                for x in (Vx, Vy, omega, yaw_rate, gamma, Re, eps_g)))
    return wheel_slips(backend.NP, *arr, float(v_low))
