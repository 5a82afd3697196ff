"""Input preprocessing and quantities shared by all channels (spec §3.2-§3.4).

Functions take a backend ``xp`` (see :mod:`backend`), the tyre parameters ``P`` (SI,
verbatim .tir names), the :class:`~pac2002_ros.model.modes.Mode` ``M`` and row values that
are either floats (``xp = PY``) or equally shaped arrays (``xp = NP``).
"""

from __future__ import annotations

from typing import Any, NamedTuple

EPS = 1e-6  # ε = εx = εy = εk = εv = εr  [B 4.E6a] spec §0.3
# [R] below: pinned by test_guards.py
TINY = 1e-12  # floor of divisors that are zero only for non-physical data [R]
EPS_M = 2.220446049250313e-16  # machine epsilon added to an input ω (E22)


class Pre(NamedTuple):
    """Processed inputs (spec §3.2 P1-P12) and the common quantities of §3.3."""

    uFz: Any        # unlimited load [N] (P2)
    ukappa: Any     # unlimited kappa (P2)
    kappa_out: Any  # output column 7 (P6)
    alpha_out: Any  # output column 8 (P12)
    Vcx: Any        # raw input Vx [m/s] (P2)
    Fz: Any         # processed load (<= FZMAX under limits) [N]
    Fz_low: Any     # load raised to FZMIN under limits (P10)
    kappa: Any
    alpha: Any      # processed alpha [rad]
    gamma: Any      # processed (plain) gamma [rad]
    phit: Any       # processed turn slip [1/m]
    p: Any          # processed pressure [Pa]
    w_s: Any        # smooth low-speed factor (P5)
    dfz: Any        # E13
    dpi: Any        # E14
    Fz0p: float     # Fz0' E12
    alpha_s: Any    # alpha* E15
    gamma_s: Any    # gamma* E15
    cos_ap: Any     # cos(alpha') E17


def fz0_prime(xp, P):
    """Scaled nominal load Fz0' = LFZO·FNOMIN [N] (E12) [B 4.E1]."""
    return P.LFZO * P.FNOMIN                                            # E12 [B 4.E1]


def load_increment(xp, Fz, Fz0p):
    """Normalised load increment dfz = (Fz - Fz0')/Fz0' (E13) [B 4.E2a]."""
    return (Fz - Fz0p) / Fz0p                                           # E13 [B 4.E2a]


def pressure_increment(xp, P, p):
    """Normalised pressure increment dpi = (p - NOMPRES)/NOMPRES (E14) [B 4.E2b]."""
    return (p - P.NOMPRES) / P.NOMPRES                                  # E14 [B 4.E2b]


def vertical_stiffness(xp, P, dpi):
    """Pressure-corrected vertical stiffness Cz' = VERTICAL_STIFFNESS·(1 + PFZ1·dpi) [N/m].

    E19 [P eq 5]; the same factor is E111's NCz.
    """
    return P.VERTICAL_STIFFNESS * (1.0 + P.PFZ1 * dpi)                  # E19 [P eq 5], E111


def smooth_low_speed_factor(xp, Vcx, VXLOW):
    """Smooth low-speed factor w_s = ½·(1 - cos(π·Vcx/VXLOW)) for |Vcx| <= VXLOW, else 1 (P5)."""
    return xp.where(xp.abs(Vcx) <= VXLOW, 0.5 * (1.0 - xp.cos(xp.pi * Vcx / VXLOW)), 1.0)  # P5


def low_speed_alpha(xp, alpha, Vx, Vsy, v_low):
    """Slip angle reduced near standstill: ``alpha·S/v_low`` when ``S = |Vx| + |Vsy| < v_low``.

    MFeval's P9 reduction [E] (spec §3.2), used by the steady-state model so that a creeping
    wheel does not jump to the sliding force: the force then grows with the slip speed.
    """
    S = xp.abs(Vx) + xp.abs(Vsy)                                        # P9 [E]
    return xp.where(S < v_low, alpha * S / v_low, alpha)


def preprocess(xp, P, M, Fz, kappa, alpha, gamma, phit, Vx, p) -> Pre:
    """Spec §3.2 steps P1-P12 and §3.3 E12-E17, in that order."""
    Fz = xp.where(Fz < 0.0, 0.0, Fz)                                    # P1
    uFz, ukappa, ualpha, Vcx = Fz, kappa, alpha, Vx                     # P2
    kappa_out = kappa
    VXLOW = P.VXLOW
    w_s = 1.0
    if M.limits and M.low_speed_slip:
        phit = phit * xp.cos(alpha)                                     # P4 [E]
        w_s = smooth_low_speed_factor(xp, Vcx, VXLOW)                   # P5
        w_l = xp.where(xp.abs(Vcx) <= VXLOW, xp.abs(Vcx) / VXLOW, 1.0)
        kappa_out = kappa_out * w_l                                     # P6
        phit = phit * w_l                                               # P7
        Vsy0 = xp.tan(alpha) * Vcx                                      # P8
        phit = xp.where(Vcx < 0.0, -phit, phit)
        kappa = kappa * w_l
        alpha = low_speed_alpha(xp, alpha, Vcx, Vsy0, VXLOW)            # P9
    elif M.limits:
        phit = phit * xp.cos(alpha)                                     # P4 [E]
        phit = xp.where(Vcx < 0.0, -phit, phit)                         # P8
    if M.fade_offsets and not M.limits:
        # transient mode: offsets fade below VXLOW with the P5 smooth factor [R]
        # ... [R] pinned by test_transient_mode_offsets_fade_at_standstill
        w_s = smooth_low_speed_factor(xp, Vcx, VXLOW)
    Fz_low = Fz
    if M.saturate:                                                      # P10
        alpha = xp.clip(alpha, P.ALPMIN, P.ALPMAX)
        gamma = xp.clip(gamma, P.CAMMIN, P.CAMMAX)
        Fz = xp.where(Fz > P.FZMAX, P.FZMAX, Fz)
        Fz_low = xp.where(Fz < P.FZMIN, P.FZMIN, Fz)
        p = xp.clip(p, P.PRESMIN, P.PRESMAX)
        kappa = xp.clip(kappa, P.KPUMIN, P.KPUMAX)
    alpha_out = xp.where(Vcx == 0.0, 0.0, ualpha)                       # P12 [E]
    Fz0p = fz0_prime(xp, P)                                             # E12 [B 4.E1]
    dfz = load_increment(xp, Fz, Fz0p)                                  # E13 [B 4.E2a]
    dpi = pressure_increment(xp, P, p)                                  # E14 [B 4.E2b]
    if M.alpha_star:                                                    # E15 [B 4.E3, 4.E4]
        alpha_s = xp.tan(alpha) * xp.sgn(Vcx)
        gamma_s = xp.sin(gamma)
    else:
        alpha_s, gamma_s = alpha, gamma
    Vsyb = xp.tan(alpha) * xp.abs(Vcx)                                  # E16 [B 4.E5]
    Vc = xp.sqrt(Vcx * Vcx + Vsyb * Vsyb)
    Vcp = Vc + EPS * xp.sgnp(Vc)                                        # E16 [B 4.E6a]
    cos_ap = Vcx / Vcp                                                  # E17 (= cos(acos(.)))
    return Pre(uFz, ukappa, kappa_out, alpha_out, Vcx, Fz, Fz_low, kappa, alpha, gamma, phit,
               p, w_s, dfz, dpi, Fz0p, alpha_s, gamma_s, cos_ap)


def rolling_radius(xp, P, uFz, omega, dpi):
    """Free and effective rolling radius at spin rate ``omega`` (E19-E21).

    Returns ``(Re, R_omega)`` [m]; uses the unlimited load ``uFz`` (E21).
    """
    R0 = P.UNLOADED_RADIUS
    Czp = vertical_stiffness(xp, P, dpi)                                # E19 [P eq 5]
    w = omega * R0 / P.LONGVL
    R_omega = R0 * (P.Q_RE0 + P.Q_V1 * w * w)                            # E20 [P eq 1]
    Re = R_omega - (P.FNOMIN / Czp) * (P.DREFF * xp.atan(P.BREFF * uFz / P.FNOMIN)
                                       + P.FREFF * uFz / P.FNOMIN)        # E21 [P eq 7]
    return Re, R_omega
