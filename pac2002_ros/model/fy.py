"""Lateral force: pure slip Fy0 (spec §3.7, E41-E55) and combined Fy (§3.11, E87-E96)."""

from __future__ import annotations

from typing import Any, NamedTuple

from pac2002_ros.model.common import EPS, TINY


class PureFy(NamedTuple):
    """Pure lateral slip results needed downstream."""

    Fy0: Any   # [N] (E54)
    muy: Any   # friction coefficient, zeroed at Fz = 0 (E55)
    Kya: Any   # cornering stiffness [N/rad] (E44)
    SHy: Any   # horizontal shift after w_s (E47)
    SVy: Any   # vertical shift after w_s (E47)
    By: Any    # (E53)
    Cy: Any    # (E49)


def cornering_stiffness(xp, P, pre, gamma_sy, zeta3):
    """Kya (E44) [B 4.E25] [S 22, 64]."""
    Fz0p = pre.Fz0p
    return (P.PKY1 * Fz0p * (1.0 + P.PPY1 * pre.dpi) * (1.0 - P.PKY3 * xp.abs(gamma_sy))
            * xp.sin(P.PKY4 * xp.atan(xp.div(pre.Fz / Fz0p,
                                              (P.PKY2 + P.PKY5 * gamma_sy * gamma_sy)
                                              * (1.0 + P.PPY2 * pre.dpi))))
            * zeta3 * P.LKY)


def shy_turnslip(xp, P, M, pre, spin, gamma_sy, Kya, SVyg):
    """Turn-slip lateral shift zeta4 - 1 = SHyphi - SVyg/K'ya (spec §3.9 zeta4 row, [S 66-70]).

    Used only by the pac2002 preset (§4 #4); MFeval's 5.2 branch ignores it.
    """
    R0 = P.UNLOADED_RADIUS
    sV = xp.sgn(pre.Vcx)
    Kya0 = cornering_stiffness(xp, P, pre, 0.0, 1.0)                    # Kya(gamma* = 0)
    Kya0p = Kya0 + EPS * xp.sgnp(Kya0)                                  # K'ya0
    Kyg0 = (P.PHY3 * Kya0 + pre.Fz * (P.PVY3 + P.PVY4 * pre.dfz)) * P.LKYC  # 5.2 form §3.7
    CHyp = P.PHYP1
    DHyp = (P.PHYP2 + P.PHYP3 * pre.dfz) * sV
    den = CHyp * DHyp * Kya0p * (1.0 - spin.eps_gamma)
    # [R] below: pinned by test_turn_slip_fy_shift_guard_at_standstill
    den = xp.where(xp.abs(den) < TINY, TINY * xp.sgnp(den), den)        # guard at Vx = 0 [R]
    BHyp = Kyg0 / den
    EHyp = P.PHYP4
    if M.clamp_E:
        EHyp = xp.where(EHyp > 1.0, 1.0, EHyp)
    x = BHyp * R0 * spin.phi
    SHyp = DHyp * xp.sin(CHyp * xp.atan(x - EHyp * (x - xp.atan(x)))) * sV
    Kyap = Kya + EPS * xp.sgnp(Kya)
    return SHyp - SVyg / Kyap                                           # zeta4 - 1 [S 68]


def pure_fy(xp, P, M, pre, spin, gamma_sy) -> PureFy:
    """Pure-slip Fy0 (E44-E55); ``gamma_sy`` = gamma* (x LGAY in pac2002)."""
    Fz, dfz, dpi = pre.Fz, pre.dfz, pre.dpi
    w = pre.w_s if M.fade_offsets else 1.0
    zeta2 = spin.zeta2
    Kya = cornering_stiffness(xp, P, pre, gamma_sy, spin.zeta3)         # E44
    SVyg = Fz * (P.PVY3 + P.PVY4 * dfz) * gamma_sy * P.LKYC * P.LMUY * zeta2  # E45 [B 4.E28]
    if M.shy_turnslip and M.turn_slip:
        # seed (66): pHy3·gamma·zeta0 + zeta4 - 1 with zeta0 = 0 under turn slip
        SHy = (P.PHY1 + P.PHY2 * dfz) * P.LHY + shy_turnslip(xp, P, M, pre, spin, gamma_sy,
                                                              Kya, SVyg)
    else:
        SHy = (P.PHY1 + P.PHY2 * dfz) * P.LHY + P.PHY3 * gamma_sy * P.LKYC  # E46 [M]
    SVy = Fz * (P.PVY1 + P.PVY2 * dfz) * P.LVY * P.LMUY * zeta2 + SVyg   # E47 [B 4.E29]
    SHy = SHy * w                                                       # E47 [E]
    SVy = SVy * w
    ay = pre.alpha_s + SHy                                              # E48 [B 4.E20] [S 21]
    Cy = P.PCY1 * P.LCY                                                 # E49 [B 4.E21]
    muy = ((P.PDY1 + P.PDY2 * dfz) * (1.0 + P.PPY3 * dpi + P.PPY4 * dpi * dpi)
           * (1.0 - P.PDY3 * gamma_sy * gamma_sy) * P.LMUY)             # E50 [B 4.E23]
    Dy = muy * Fz * zeta2                                               # E51 [B 4.E22] [S 61]
    Ey = ((P.PEY1 + P.PEY2 * dfz)
          * (1.0 + P.PEY5 * gamma_sy * gamma_sy - (P.PEY3 + P.PEY4 * gamma_sy) * xp.sgnp(ay))
          * P.LEY)                                                      # E52 [B 4.E24]
    if M.clamp_E:
        Ey = xp.where(Ey > 1.0, 1.0, Ey)
    By = Kya / (Cy * Dy + EPS * xp.sgnp(Dy))                            # E53 [B 4.E26]
    Ba = By * ay
    Fy0 = Dy * xp.sin(Cy * xp.atan(Ba - Ey * (Ba - xp.atan(Ba)))) + SVy  # E54 [B 4.E19] [S 20]
    if M.alpha_star:
        Fy0 = xp.where(pre.Vcx < 0.0, -Fy0, Fy0)                        # E54 reverse (T = 2)
    muy = xp.where(Fz == 0.0, 0.0, muy)                                 # E55
    return PureFy(Fy0, muy, Kya, SHy, SVy, By, Cy)


class CombinedFy(NamedTuple):
    """Combined lateral slip results."""

    Fy: Any    # [N] (E96)
    SVyk: Any  # [N] (E88)
    Gyk: Any   # (E95)


def combined_fy(xp, P, M, pre, Fy0, muy, zeta2, gamma_sy) -> CombinedFy:
    """Combined-slip Fy = Gyk·Fy0 + SVyk (E87-E96)."""
    dfz, kappa, a_s = pre.dfz, pre.kappa, pre.alpha_s
    w = pre.w_s if M.fade_offsets else 1.0
    DVyk = (muy * pre.Fz * (P.RVY1 + P.RVY2 * dfz + P.RVY3 * gamma_sy)
            * xp.cos_atan(P.RVY4 * a_s) * zeta2)                    # E87 [B 4.E67]
    SVyk = DVyk * xp.sin(P.RVY5 * xp.atan(P.RVY6 * kappa)) * P.LVYKA * w  # E88 [B 4.E66] [E]
    SHyk = P.RHY1 + P.RHY2 * dfz                                        # E89 [B 4.E65]
    Eyk = P.REY1 + P.REY2 * dfz                                         # E90 [B 4.E64]
    if M.clamp_E:
        Eyk = xp.where(Eyk > 1.0, 1.0, Eyk)
    Cyk = P.RCY1                                                        # E91 [B 4.E63]
    Byk = ((P.RBY1 + P.RBY4 * gamma_sy * gamma_sy) * xp.cos_atan(P.RBY2 * (a_s - P.RBY3))
           * P.LYKA)                                                    # E92 [B 4.E62]
    ks = kappa + SHyk                                                   # E93 [B 4.E61]
    B0 = Byk * SHyk
    Gyk0 = xp.cos(Cyk * xp.atan(B0 - Eyk * (B0 - xp.atan(B0))))         # E94
    # [R] below: defensive: cos() of a float is never 0, no test reaches it
    Gyk0 = xp.where(xp.abs(Gyk0) < TINY, TINY, Gyk0)  # zero only if |RCY1| > 1: guard [R]
    B1 = Byk * ks
    Gyk = xp.cos(Cyk * xp.atan(B1 - Eyk * (B1 - xp.atan(B1)))) / Gyk0   # E95 [B 4.E59-60] [S 32]
    if M.clamp_G:
        # [R] below: pinned by test_transient_mode_clamps_combined_weights
        Gyk = xp.where(Gyk < 0.0, 0.0, Gyk)                             # transient mode [R]
    return CombinedFy(Gyk * Fy0 + SVyk, SVyk, Gyk)                      # E96 [B 4.E58]
