"""Overturning moment Mx (spec §3.13, E104-E105) and rolling resistance My (§3.14, E106-E110)."""

from __future__ import annotations


def _low_load(xp, Fz, FZMIN, power):
    """Low-load reduction Fz·(Fz/FZMIN)^power below FZMIN (E104, E106) [E]; off if FZMIN <= 0."""
    return xp.where(Fz < FZMIN, Fz * (Fz / FZMIN) ** power, Fz) if FZMIN > 0.0 else Fz


def overturning_moment(xp, P, pre, Fy):
    """Mx (E104-E105) [D 49]; ``Fy`` is the combined lateral force, gamma the plain one."""
    R0, FN, g = P.UNLOADED_RADIUS, P.FNOMIN, pre.gamma
    Fzx = _low_load(xp, pre.Fz, P.FZMIN, 2)                             # E104 [E]
    fy = Fy / FN
    Mx = (R0 * Fzx * P.LMX
          * (P.QSX1 * P.LVMX - P.QSX2 * g * (1.0 + P.PPMX1 * pre.dpi) - P.QSX12 * g * xp.abs(g)
             + P.QSX3 * fy
             + P.QSX4 * xp.cos(P.QSX5 * xp.atan((P.QSX6 * Fzx / FN) ** 2))
             * xp.sin(P.QSX7 * g + P.QSX8 * xp.atan(P.QSX9 * fy))
             + P.QSX10 * xp.atan(P.QSX11 * Fzx / FN) * g)
          + R0 * Fy * P.LMX * (P.QSX13 + P.QSX14 * xp.abs(g)))          # E105 [D 49]
    return Mx


def rolling_resistance(xp, P, pre, Fx):
    """My (E106-E110) [M] [E]; ``Fx`` is the combined longitudinal force."""
    Vcx, uk = pre.Vcx, pre.ukappa
    Fzy = _low_load(xp, pre.uFz, P.FZMIN, 1)                            # E106 [E]
    v = Vcx / P.LONGVL
    My = -P.UNLOADED_RADIUS * Fzy * P.LMY * (P.QSY1 + P.QSY2 * Fx / P.FNOMIN
                                             + P.QSY3 * xp.abs(v) + P.QSY4 * v ** 4)  # E107 [M]
    My = xp.where(Vcx < 0.0, -My, My)                                   # E108
    h = xp.div(P.VXLOW, xp.abs(Vcx)) - 1.0                              # E109 [E]
    low = -1.0 - P.VXLOW - h                                            # (VXLOW added literally)
    # (uk + 1)/(h + 1) written as (uk + 1)·|Vcx|/VXLOW: finite at Vcx = 0 (then My = 0, E110)
    shaped = My * xp.sin((xp.pi / 2.0) * (uk + 1.0) * xp.abs(Vcx) / P.VXLOW)
    My = xp.where((uk >= low) & (uk <= h), shaped, xp.where(uk < low, -My, My))
    My = xp.where(Vcx == 0.0, 0.0, My)                                  # E110
    return My
