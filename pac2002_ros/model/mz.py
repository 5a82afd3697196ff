"""Aligning moment of MF 5.2 (spec §3.8 E56-E77, §3.12 E97-E102).

Trail and residual-torque coefficients, then the combined aligning moment.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from pac2002_ros.model import turn_slip
from pac2002_ros.model.common import EPS, TINY


class MzCoeffs(NamedTuple):
    """Pure-slip aligning-moment coefficients."""

    Dt: Any
    Bt: Any
    Ct: Any
    Et: Any
    Dr: Any
    Br: Any
    Cr: Any
    alpha_t: Any   # (E60)
    alpha_r: Any   # (E60)
    Kyap: Any      # K'ya (E58)
    Mzphi: Any     # spin moment Drphi (E71), 0 without turn slip
    Mzphi_inf: Any  # (E67), 0 without turn slip


def _lmuy_star(P) -> float:
    """lambda*_muy = LMUY (E18), floored for divisions: LMUY = 0 is a frictionless road [R].

    [R] pinned by test_frictionless_road_lmuy_zero.
    """
    return P.LMUY if P.LMUY >= TINY else TINY


def coefficients(xp, P, M, pre, fy0, spin, Gyk, gamma_z, gamma_sz) -> MzCoeffs:
    """Dt, Bt, Ct, Et, Dr, Br, Cr of the aligning moment (E56-E77).

    ``gamma_z`` is the plain limited camber, ``gamma_sz`` gamma* (both x LGAZ in pac2002).
    ``Gyk`` (E95) feeds Mzphi90 (E72) under turn slip.
    """
    R0 = P.UNLOADED_RADIUS
    dfz, dpi, Fz0p = pre.dfz, pre.dpi, pre.Fz0p
    if M.limits:                                                        # E56 [E]
        Fz_M = xp.where(pre.Fz <= 0.0, 0.0, pre.Fz_low)
    else:
        Fz_M = pre.Fz
    lmuy = _lmuy_star(P)
    SHt = P.QHZ1 + P.QHZ2 * dfz + (P.QHZ3 + P.QHZ4 * dfz) * gamma_sz    # E57 [B 4.E35]
    Kyap = fy0.Kya + EPS * xp.sgnp(fy0.Kya)                             # E58 [B 4.E39]
    SHf = fy0.SHy + fy0.SVy / Kyap                                      # E59 [B 4.E38] [S 29]
    alpha_r = pre.alpha_s + SHf                                         # E60 [B 4.E37] [S 26]
    alpha_t = pre.alpha_s + SHt                                         # E60 [B 4.E34] [S 28]
    Dt = ((P.QDZ1 + P.QDZ2 * dfz) * (1.0 - P.PPZ1 * dpi)
          * (1.0 + P.QDZ3 * gamma_z + P.QDZ4 * gamma_z * gamma_z)
          * Fz_M * (R0 / Fz0p) * P.LTR * spin.zeta5)                    # E62 [P A60]
    Bt = ((P.QBZ1 + P.QBZ2 * dfz + P.QBZ3 * dfz * dfz)
          * (1.0 + P.QBZ4 * gamma_z + P.QBZ5 * xp.abs(gamma_z)) * P.LKY / lmuy)  # E63 [P A58]
    Ct = P.QCZ1                                                         # E64 [B 4.E41]
    Et = ((P.QEZ1 + P.QEZ2 * dfz + P.QEZ3 * dfz * dfz)
          * (1.0 + (P.QEZ4 + P.QEZ5 * gamma_sz) * (2.0 / xp.pi) * xp.atan(Bt * Ct * alpha_t)))
    if M.clamp_E:                                                       # E65 [B 4.E44]
        Et = xp.where(Et > 1.0, 1.0, Et)
    if M.turn_slip:
        zeta0, zeta2, zeta6 = 0.0, spin.zeta2, spin.zeta6               # E66 [S 67, 76]
        sm = turn_slip.spin_moment(xp, P, pre, Fz_M, fy0.muy, spin.eps_gamma, Gyk,
                                   xp.abs(gamma_z))
        zeta7, zeta8, Mzphi, Mzphi_inf = sm.zeta7, sm.zeta8, sm.Drphi, sm.Mzphi_inf
    else:
        zeta0 = zeta2 = zeta6 = zeta7 = zeta8 = 1.0
        Mzphi = Mzphi_inf = 0.0
    Dr = (Fz_M * R0 * ((P.QDZ6 + P.QDZ7 * dfz) * P.LRES * zeta2
                       + ((P.QDZ8 + P.QDZ9 * dfz) * (1.0 + P.PPZ2 * dpi)
                          + (P.QDZ10 + P.QDZ11 * dfz) * xp.abs(gamma_sz))
                       * gamma_sz * P.LKZC * zeta0)
          * P.LMUY * xp.sgn(pre.Vcx) * xp.cos(pre.alpha_s) + zeta8 - 1.0)  # E75 [B 4.E47] [S 72]
    Br = (P.QBZ9 * P.LKY / lmuy + P.QBZ10 * fy0.By * fy0.Cy) * zeta6    # E76 [B 4.E45] [S 75]
    Cr = zeta7                                                          # E77 [B 4.E46] [S 77]
    return MzCoeffs(Dt, Bt, Ct, Et, Dr, Br, Cr, alpha_t, alpha_r, Kyap, Mzphi, Mzphi_inf)


class MzResult(NamedTuple):
    """Combined aligning moment and its parts."""

    Mz: Any   # [N m] (E102)
    t: Any    # pneumatic trail [m] (E99-E100)
    Mzr: Any  # residual torque [N m] (E98, E100)


def aligning_moment(xp, P, M, pre, c: MzCoeffs, Kxk, Fx, Fy, SVyk, gamma_z) -> MzResult:
    """Compute the combined aligning moment Mz = -t·(Fy - SVyk) + Mzr + s·Fx (E97-E102).

    Uncombined mode (file USE_MODE 3, spec §2.5): alpha_eq := alpha, no s·Fx, Fy = Fy0.
    """
    w = pre.w_s if M.fade_moments else 1.0
    kappa = pre.kappa
    at, ar = c.alpha_t, c.alpha_r
    if M.combined:
        k2 = (Kxk / c.Kyap) ** 2 * kappa * kappa
        ta, tr = xp.tan(at), xp.tan(ar)
        at_eq = xp.atan(xp.sqrt(ta * ta + k2)) * xp.sgn(at)             # E97 [P A54] [S 36]
        ar_eq = xp.atan(xp.sqrt(tr * tr + k2)) * xp.sgn(ar)             # E97 [P A55] [S 37]
        Fz_norm = pre.Fz0p if M.s_fz0prime else P.FNOMIN                # §4 #9
        s = (P.UNLOADED_RADIUS * (P.SSZ1 + P.SSZ2 * Fy / Fz_norm
                                  + (P.SSZ3 + P.SSZ4 * pre.dfz) * gamma_z) * P.LS)  # E98 [P A56]
    else:
        at_eq, ar_eq, s = at, ar, 0.0
    Mzr = c.Dr * xp.cos(c.Cr * xp.atan(c.Br * ar_eq))                  # E98 [B 4.E75] [S 35]
    Bta = c.Bt * at_eq
    t = (c.Dt * xp.cos(c.Ct * xp.atan(Bta - c.Et * (Bta - xp.atan(Bta)))) * pre.cos_ap)  # E99
    if M.trail_lfzo:
        t = t * P.LFZO                                                  # E99 [E] (mfeval, §4 #8)
    t = t * w                                                           # E100
    Mzr = Mzr * w
    Mz = -t * (Fy - SVyk) + Mzr + s * Fx                                # E102 [M] [S 33]
    return MzResult(Mz, t, Mzr)
