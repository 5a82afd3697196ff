"""Steady-state model: the Magic Formula at the kinematic slips, no states (spec §3, §5 intro).

Low speed is handled by the guarded kinematics (kinematics.py): kappa = -Vsx/V_d with |Vx|
floored at VXLOW, alpha reduced by S/VXLOW near standstill (P9) [E], phit and phi with the same
floor.  The law runs in ``Mode.transient`` (no input saturation), so a transient model at
constant inputs converges exactly to this model for |Vx| >= VXLOW.
"""

from __future__ import annotations

from pac2002_ros.model import backend
from pac2002_ros.model.common import low_speed_alpha
from pac2002_ros.model.transient.base import (
    I_FX,
    I_FY,
    I_MX,
    I_MY,
    I_MZ,
    I_RL,
    TransientModel,
)


class SteadyState(TransientModel):
    """Magic Formula evaluated at the (guarded) kinematic slips of each step; stateless."""

    name = 'steady_state'
    road_transition = False    # no states: a parameter swap acts at once

    def _update(self, c, state, dt, u, sl):
        Vx, _Vy, omega, _r, gamma, Fz = u
        alpha_t = low_speed_alpha(backend.PY, sl.alpha, Vx, sl.Vsy, c.VXLOW)  # P9 [E]
        kappa_t = sl.kappa
        if c.turn_slip:
            # [R] below: pinned by test_converges_to_steady_state
            phit = phi = sl.phi                                         # E8, as E144 [R]
        else:
            phit, phi = sl.phit, None
        r = c.row(Fz, kappa_t, alpha_t, gamma, phit, Vx, omega, phi)
        return (r[I_FX], r[I_FY], r[I_MX], r[I_MY], r[I_MZ], kappa_t, alpha_t, r[I_RL]), state
