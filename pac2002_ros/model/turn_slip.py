"""Turn slip and spin: phi and the weighting factors zeta0..zeta8 (spec §3.5, §3.9; [S 57-78]).

Only evaluated when the mode has ``turn_slip``; otherwise every zeta is 1 (spec §3.5).
"""

from __future__ import annotations

from typing import Any, NamedTuple

from pac2002_ros.model.common import TINY

MZPHI_INF_MIN = 1e-6  # floor of Mzphi_inf (E67) and of |Drphi| in x7 (spec §3.9 guards)


class Spin(NamedTuple):
    """Spin and the force-channel zetas (spec §3.9)."""

    phi: Any        # spin [1/m] (E29)
    eps_gamma: Any  # camber reduction (E25)
    zeta1: Any      # Fx peak (E31)
    zeta2: Any      # Fy peak (E43)
    zeta3: Any      # cornering stiffness (E41)
    zeta5: Any      # trail (E61)
    zeta6: Any      # residual-torque B (E66)


NO_SPIN = Spin(0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0)


def eps_gamma(xp, P, dfz):
    """Camber reduction factor εγ = PECP1·(1 + PECP2·dfz) (E25 = E9) [B 4.90] [S 58]."""
    return P.PECP1 * (1.0 + P.PECP2 * dfz)                              # E25 [B 4.90] [S 58]


def spin_bracket(xp, psidot, eps_g, omega, gamma):
    """Spin rate of the contact patch ``psidot - (1 - εγ)·Omega·sin(gamma)`` [rad/s].

    The numerator of E8 / E29 and the forcing of E141 [B 4.76] [S 57]; ``psidot`` turns about
    the downward road normal (kinematics.PSIDOT_SIGN).
    """
    return psidot - (1.0 - eps_g) * omega * xp.sin(gamma)               # E8, E29, E141


def spin(xp, P, M, pre, omega, phi=None) -> Spin:
    """Spin phi (E25-E29) and zeta1, zeta2, zeta3, zeta5, zeta6 (E30-E31, E41-E43, E61, E66).

    ``phi`` given (transient spin, E144) overrides E26-E29.
    """
    R0 = P.UNLOADED_RADIUS
    dfz, Vcx, alpha, gamma = pre.dfz, pre.Vcx, pre.alpha, pre.gamma
    eps_g = eps_gamma(xp, P, dfz)                                       # E25 [B 4.90] [S 58]
    if phi is None:
        Vsyt = -xp.tan(alpha) * xp.abs(Vcx)                             # E26
        V = xp.sqrt(Vcx * Vcx + Vsyt * Vsyt)
        Vct = xp.where(xp.abs(Vcx) < P.VXLOW, P.VXLOW * xp.sgnp(Vcx), V)  # E27 [B p.184] [M]
        psidot = -pre.phit * Vct                                        # E28 [B 4.75]
        b = spin_bracket(xp, psidot, eps_g, omega, gamma)
        phi = b / Vct                                                   # E29 [B 4.76]
    # zeta2/zeta3 argument: spin (mfeval) or turn slip phit (pac2002 preset, §4 #5, [S 63-65])
    phi23 = pre.phit if M.zeta23_phit else phi
    Bxphi = P.PDXP1 * (1.0 + P.PDXP2 * dfz) * xp.cos_atan(P.PDXP3 * pre.kappa)  # E30 [B 4.106]
    zeta1 = xp.cos_atan(Bxphi * R0 * phi)                           # E31 [B 4.105] [S 60]
    zeta3 = xp.cos_atan(P.PKYP1 * R0 * R0 * phi23 * phi23)          # E41 [B 4.79] [S 65]
    Byphi = P.PDYP1 * (1.0 + P.PDYP2 * dfz) * xp.cos_atan(P.PDYP3 * xp.tan(alpha))  # E42
    r = R0 * xp.abs(phi23)
    zeta2 = xp.cos_atan(Byphi * (r + P.PDYP4 * xp.sqrt(r)))         # E43 [B 4.77] [S 63]
    zeta5 = xp.cos_atan(P.QDTP1 * R0 * phi)                         # E61 [B 4.91] [S 71]
    zeta6 = xp.cos_atan(P.QBRP1 * R0 * phi)                         # E66 [B 4.102] [S 76]
    return Spin(phi, eps_g, zeta1, zeta2, zeta3, zeta5, zeta6)


class SpinMoment(NamedTuple):
    """Spin-moment terms of the aligning moment (E67-E74)."""

    Mzphi_inf: Any  # E67 [N m]
    Drphi: Any      # E71 [N m] (the spin moment Mzphi, [S 74])
    zeta7: Any      # E73 (real domain, guarded)
    zeta8: Any      # E74


def spin_moment(xp, P, pre, Fz_M, muy, eps_gamma, Gyk, gamma_abs) -> SpinMoment:
    """Spin moment Drphi, zeta7 and zeta8 (E67-E74), always finite (spec §3.9 guards).

    Kzgr0 uses the book form (E69 note), not MFeval's mis-coded product.
    """
    R0 = P.UNLOADED_RADIUS
    dfz, phit = pre.dfz, pre.phit
    Mzphi_inf = P.QCRP1 * xp.abs(muy) * R0 * Fz_M * xp.sqrt(Fz_M / pre.Fz0p) * P.LMP  # E67
    Mzphi_inf = xp.where(Mzphi_inf < MZPHI_INF_MIN, MZPHI_INF_MIN, Mzphi_inf)  # guard §3.9
    CDrphi = P.QDRP1                                                    # E68 [B 4.96]
    s_c = xp.sin(0.5 * xp.pi * CDrphi)
    # [R] below: pinned by test_spin_moment_guard_qdrp1_zero
    s_c = xp.where(xp.abs(s_c) < TINY, TINY, s_c)                       # guard (QDRP1 = 0) [R]
    DDrphi = Mzphi_inf / s_c                                            # E68 [B 4.94]
    Kzgr0 = Fz_M * R0 * ((P.QDZ8 + P.QDZ9 * dfz)
                         + (P.QDZ10 + P.QDZ11 * dfz) * gamma_abs) * P.LKZC  # E69 book
    den = CDrphi * DDrphi * (1.0 - eps_gamma)
    # [R] below: pinned by test_camber_reduction_of_one_guard
    den = xp.where(xp.abs(den) < TINY, TINY * xp.sgnp(den), den)        # guard (eps_gamma = 1) [R]
    BDrphi = Kzgr0 / den                                                # E70 [M]
    Drphi = DDrphi * xp.sin(CDrphi * xp.atan(BDrphi * R0 * phit))       # E71 [M] [S 74]
    # [R] below: pinned by test_no_load_no_spin_moment (E69 gives Kzgr0 = 0 there too)
    Drphi = xp.where(Fz_M > 0.0, Drphi, 0.0)         # no load, no moment (floor of E67) [R]
    Mzphi90 = Mzphi_inf * (2.0 / xp.pi) * xp.atan(P.QCRP2 * R0 * xp.abs(phit)) * Gyk  # E72
    absD = xp.abs(Drphi)
    x7 = Mzphi90 / (absD + MZPHI_INF_MIN)                               # E73, |Drphi| floored §3.9
    x7 = xp.clip(x7, -1.0, 1.0)                                         # guard §3.9 (not E79)
    zeta7 = (2.0 / xp.pi) * xp.acos(x7)                                 # E73 [S 78]
    zeta8 = 1.0 + Drphi                                                 # E74 [S 73]
    return SpinMoment(Mzphi_inf, Drphi, zeta7, zeta8)
