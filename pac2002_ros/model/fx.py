"""Longitudinal force: pure slip Fx0 (spec §3.6, E30-E40) and combined Fx (§3.10, E80-E86)."""

from __future__ import annotations

from typing import Any, NamedTuple

from pac2002_ros.model.common import EPS, TINY


class PureFx(NamedTuple):
    """Pure longitudinal slip results."""

    Fx0: Any  # [N] (E40)
    mux: Any  # friction coefficient (E33)
    Kxk: Any  # slip stiffness [N] (E35)


def pure_fx(xp, P, M, pre, zeta1, gamma_x) -> PureFx:
    """Pure-slip Fx0 (E32-E40); ``gamma_x`` is the plain limited camber (x LGAX in pac2002)."""
    Fz, dfz, dpi, kappa = pre.Fz, pre.dfz, pre.dpi, pre.kappa
    w = pre.w_s if M.fade_offsets else 1.0
    Cx = P.PCX1 * P.LCX                                                 # E32 [B 4.E11]
    mux = ((P.PDX1 + P.PDX2 * dfz) * (1.0 + P.PPX3 * dpi + P.PPX4 * dpi * dpi)
           * (1.0 - P.PDX3 * gamma_x * gamma_x) * P.LMUX)              # E33 [B 4.E13]
    mux = xp.where(Fz == 0.0, 0.0, mux)
    Dx = mux * Fz * zeta1                                               # E34 [B 4.E12] [S 59]
    Kxk = (Fz * (P.PKX1 + P.PKX2 * dfz) * xp.exp(P.PKX3 * dfz)
           * (1.0 + P.PPX1 * dpi + P.PPX2 * dpi * dpi) * P.LKX)        # E35 [B 4.E15] [S 17]
    Bx = Kxk / (Cx * Dx + EPS * xp.sgnp(Dx))                            # E36 [B 4.E16]
    SHx = (P.PHX1 + P.PHX2 * dfz) * P.LHX * w                           # E37 [B 4.E17] [E]
    SVx = Fz * (P.PVX1 + P.PVX2 * dfz) * P.LVX * P.LMUX * zeta1 * w     # E37 [B 4.E18] [E]
    kx = kappa + SHx                                                    # E38 [B 4.E10] [S 16]
    Ex = (P.PEX1 + P.PEX2 * dfz + P.PEX3 * dfz * dfz) * (1.0 - P.PEX4 * xp.sgn(kx)) * P.LEX  # E39
    if M.clamp_E:
        Ex = xp.where(Ex > 1.0, 1.0, Ex)                                # E39 [B 4.E14]
    Bk = Bx * kx
    Fx0 = Dx * xp.sin(Cx * xp.atan(Bk - Ex * (Bk - xp.atan(Bk)))) + SVx  # E40 [B 4.E9] [S 15]
    Fx0 = xp.where(pre.Vcx < 0.0, -Fx0, Fx0)                            # E40 reverse
    return PureFx(Fx0, mux, Kxk)


def combined_fx(xp, P, M, pre, Fx0, gamma_sx):
    """Combined-slip Fx = Gxa·Fx0 (E80-E86); ``gamma_sx`` = gamma* (x LGAX in pac2002)."""
    Cxa = P.RCX1                                                        # E80 [B 4.E55]
    Exa = P.REX1 + P.REX2 * pre.dfz                                     # E81 [B 4.E56]
    if M.clamp_E:
        Exa = xp.where(Exa > 1.0, 1.0, Exa)
    SHxa = P.RHX1                                                       # E82 [B 4.E57]
    Bxa = ((P.RBX1 + P.RBX3 * gamma_sx * gamma_sx) * xp.cos_atan(P.RBX2 * pre.kappa)
           * P.LXAL)                                                    # E83 [B 4.E54]
    a_s = pre.alpha_s + SHxa                                            # E84 [B 4.E53]
    B0 = Bxa * SHxa
    Gxa0 = xp.cos(Cxa * xp.atan(B0 - Exa * (B0 - xp.atan(B0))))         # E85 [B 4.E52]
    B1 = Bxa * a_s
    # [R] below: defensive: cos() of a float is never 0, no test reaches it
    Gxa0 = xp.where(xp.abs(Gxa0) < TINY, TINY, Gxa0)  # zero only if |RCX1| > 1: guard [R]
    Gxa = xp.cos(Cxa * xp.atan(B1 - Exa * (B1 - xp.atan(B1)))) / Gxa0  # E85 [B 4.E51] [S 31]
    if M.clamp_G:
        # [R] below: pinned by test_transient_mode_clamps_combined_weights
        Gxa = xp.where(Gxa < 0.0, 0.0, Gxa)                             # transient mode [R]
    return Gxa * Fx0                                                    # E86 [B 4.E50] [S 30]
