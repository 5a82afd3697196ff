"""Steady-state model: the Magic Formula at the kinematic slips, no states (spec §3, §5 intro).

Low speed is handled by the guarded kinematics (kinematics.py): kappa = -Vsx/V_d with |Vx|
floored at VXLOW, alpha reduced by S/VXLOW near standstill (P9) [E], phit and phi with the same
floor.  The law runs in ``Mode.transient`` (no input saturation), so a transient model at
constant inputs converges exactly to this model for |Vx| >= VXLOW.
"""

from __future__ import annotations

from typing import NamedTuple

from pac2002_ros.model import backend
from pac2002_ros.model.common import low_speed_alpha
from pac2002_ros.model.transient.base import TransientModel
from pac2002_ros.model.transient.transition import NO_BLEND, Blend


class NoState(NamedTuple):
    """The steady-state model has no states (``tr`` stays off: a swap acts at once)."""

    tr: Blend


def steady_update(law, law_old, P, Po, M, C, dt, Vx, omega, yaw_rate, gamma, Fz, eps_g, Vsx,
                  Vsy, kappa, alpha, phit, phi, s):
    """Evaluate the law at the guarded kinematic slips (``base.wheel_step``'s ``update``)."""
    alpha_t = low_speed_alpha(backend.PY, alpha, Vx, Vsy, C.VXLOW)      # P9 [E]
    kappa_t = kappa
    if M.turn_slip:
        # [R] below: pinned by test_converges_to_steady_state
        phit_l = phi                                                    # E8, as E144 [R]
        phi_l = phi
    else:
        phit_l = phit
        phi_l = None
    r = law(P, Fz, kappa_t, alpha_t, gamma, phit_l, Vx, omega, phi_l)
    return r.Fx, r.Fy, r.Mx, r.My, r.Mz, kappa_t, alpha_t, r.Rl, s


class SteadyState(TransientModel):
    """Magic Formula evaluated at the (guarded) kinematic slips of each step; stateless."""

    name = 'steady_state'
    road_transition = False    # no states: a parameter swap acts at once
    initial = NoState(NO_BLEND)
    update = staticmethod(steady_update)
