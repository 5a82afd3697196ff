"""Stretched-string model: first-order slip relaxation (spec §5.1, E123-E128, [S 38-44]).

States per wheel: the deflections u1, v1 [m] of the leading contact point and, with turn slip,
the transient spin phi_M [1/m] (E141-E144, sigma_phi = sigma_alpha).  With the inputs held over
a step the relaxation ODEs are linear, ``sigma·dx/dt = -|Vx|·x + sigma·f``, and are advanced
with their exact exponential:

``x(t + dt) = exp(-|Vx|·dt/sigma)·x(t) + sigma·(1 - exp(-|Vx|·dt/sigma))/|Vx| · f``

(the last factor tends to ``dt`` at Vx = 0, where the string is an undamped spring of stiffness
Kxk/sigma_kappa and |Kya|/sigma_alpha: "at standstill the deflection depends solely on the
relaxation length" [S §2.4.1]).  sigma_kappa and sigma_alpha (E120, E121, with LSGKP, LSGAL) are
those of the previous evaluation at the same wheel (exact at constant load).

Guards: states bounded by |u1| <= SLIP_MAX·sigma_kappa, |v1| <= SLIP_MAX·sigma_alpha [R].  A
relaxation length below SIGMA_MIN = 1e-4 m (Fz -> 0, or a file without relaxation data, e.g.
PTX1 = PTY1 = 0) means no lag: the slip is the steady-state model's kinematic slip and the state
is held at 0 [R] (spec §5.1 freezes the state instead, which would leave such a tyre without
Fx/Fy forever).  Optional low-speed damping (E128, DAMP_VLOW), off by default.

A live parameter swap (``set_params``, e.g. a step of LMUY) is felt over the relaxation
lengths sigma_kappa, sigma_alpha (transition.py): E123-E127 relax the slips, and the string,
which lumps carcass and tread into sigma, relaxes a change of the road the same way [R].

[R] pinned by test_stretched_string_blend_is_the_exponential_in_travel.

[R] pinned by test_no_relaxation_data_means_no_lag.

[R] pinned by test_absurd_but_finite_inputs.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from pac2002_ros.model import backend
from pac2002_ros.model.common import low_speed_alpha
from pac2002_ros.model.transient.base import (
    SIGMA_MIN,
    SLIP_MAX,
    TransientModel,
    base_const,
    travel,
)
from pac2002_ros.model.transient.spin import advance_spin, low_speed_weight, relax, spin_forcing
from pac2002_ros.model.transient.transition import NO_BLEND, Blend, advance_blend, law_at


class SSConst(NamedTuple):
    """Constants of a stretched-string wheel (``base.Const`` first)."""

    dpi: float
    VXLOW: float
    R0: float
    damping: float     # 1.0: the low-speed damping of E128 is on
    DAMP_VLOW: float   # its coefficient [-] (E128)


class SSState(NamedTuple):
    """State of a stretched-string wheel and the law outputs it keeps from the last step."""

    u1: float         # longitudinal deflection of the leading contact point [m] (E124)
    v1: float         # lateral deflection [m] (E123)
    phiM: float       # transient spin [1/m] (E141-E144)
    fresh: float      # 1.0: sk ... Mzphi_inf are the last step's law outputs; 0.0: none yet
    sk: float         # sigma_kappa [m] (E120)
    sa: float         # sigma_alpha [m] (E121)
    Mzphi: float      # spin moment [N m] (E71)
    Mzphi_inf: float  # its limit [N m] (E67)
    tr: Blend         # road transition (transition.py)


def ss_update(law, law_old, P, Po, M, C, dt, Vx, omega, yaw_rate, gamma, Fz, eps_g, Vsx, Vsy,
              kappa, alpha, phit, phi, s):
    """First-order relaxation of the slips over one step (``base.wheel_step``'s ``update``)."""
    u1, v1, phiM, tr = s.u1, s.v1, s.phiM, s.tr
    if s.fresh > 0.0:
        sk, sa, Mzphi, Mzphi_inf = s.sk, s.sa, s.Mzphi, s.Mzphi_inf
    else:                    # no previous evaluation: sigma at this load, zero slip
        r0 = law_at(law, law_old, P, Po, tr, Fz, 0.0, 0.0, gamma, phiM, Vx, omega, phiM)
        sk, sa, Mzphi, Mzphi_inf = r0.sigmax, r0.sigmay, r0.Mzphi, r0.Mzphi_inf
    w = abs(Vx)
    # [R] below: pinned by test_converges_to_steady_state
    sg = -1.0 if Vx < 0.0 else 1.0                                      # sgn⁺ (E125) [R]
    if sk >= SIGMA_MIN:
        e, phi1 = relax(w / sk, dt)
        u1 = e * u1 - phi1 * Vsx                                        # E124 [S 39], exact ZOH
        lim = SLIP_MAX * sk
        u1 = lim if u1 > lim else (-lim if u1 < -lim else u1)
        kappa_t = u1 / sk * sg                                          # E125 [S 40]
    else:
        # [R] below: pinned by test_no_relaxation_data_means_no_lag
        u1 = 0.0                                                        # no relaxation [R]
        kappa_t = kappa
    if sa >= SIGMA_MIN:
        e, phi1 = relax(w / sa, dt)
        v1 = e * v1 + phi1 * Vsy                                        # E123 [S 38], exact ZOH
        lim = SLIP_MAX * sa
        v1 = lim if v1 > lim else (-lim if v1 < -lim else v1)
        alpha_t = math.atan(v1 / sa)                                    # E126 [S 41]
    else:
        v1 = 0.0
        # [R] below: pinned by test_no_relaxation_data_means_no_lag
        alpha_t = low_speed_alpha(backend.PY, alpha, Vx, Vsy, C.VXLOW)  # [R]
    if M.turn_slip:
        if sa >= SIGMA_MIN:                                             # sigma_phi = sigma_alpha
            b = spin_forcing(yaw_rate, omega, gamma, eps_g, Vx)         # E141
            phiM = advance_spin(phiM, b, w, sa, dt, Mzphi, Mzphi_inf, C.VXLOW, C.R0)
        else:
            phiM = phi
        phit_l = phiM                                                   # E144
        phi_l = phiM
    else:
        phit_l = phit
        phi_l = None
    # [R] below: pinned by test_stretched_string_blend_is_the_exponential_in_travel
    if tr.on > 0.0:                                                     # road change [R]
        tr = advance_blend(tr, travel(Vx, C.VXLOW, dt), sk, sa)
    r = law_at(law, law_old, P, Po, tr, Fz, kappa_t, alpha_t, gamma, phit_l, Vx, omega,
               phi_l)                                                   # E127
    Fx = r.Fx
    Fy = r.Fy
    if C.damping > 0.0 and w < C.VXLOW:
        wv = low_speed_weight(w, C.VXLOW) * C.DAMP_VLOW
        sk_ = sk if sk >= SIGMA_MIN else SIGMA_MIN
        sa_ = sa if sa >= SIGMA_MIN else SIGMA_MIN
        # [R] below: pinned by test_low_speed_damping_option
        Fx = Fx - wv * r.Kxk / sk_ * Vsx                                # E128 [R]
        # [R] below: pinned by test_low_speed_damping_option
        Fy = Fy - wv * abs(r.Kya) / sa_ * Vsy                           # E128 [R]
    st = SSState(u1, v1, phiM, 1.0, r.sigmax, r.sigmay, r.Mzphi, r.Mzphi_inf, tr)
    return Fx, Fy, r.Mx, r.My, r.Mz, kappa_t, alpha_t, r.Rl, st


class StretchedString(TransientModel):
    """First-order relaxation of kappa and alpha (and of the spin with turn slip).

    Parameters
    ----------
    params, n_wheels, turn_slip, preset, law
        See :class:`TransientModel`.
    low_speed_damping : bool
        Add the viscous low-speed forces of E128 (DAMP_VLOW) below VXLOW; off by default.
    """

    name = 'stretched_string'
    Const = SSConst
    initial = SSState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, NO_BLEND)
    update = staticmethod(ss_update)

    def __init__(self, params, n_wheels: int = 1, turn_slip: bool = False,
                 preset: str = 'mfeval', *, law=None, low_speed_damping: bool = False) -> None:
        self.low_speed_damping = bool(low_speed_damping)
        super().__init__(params, n_wheels, turn_slip, preset, law=law)

    def _const_values(self, P) -> SSConst:
        return SSConst(*base_const(P), 1.0 if self.low_speed_damping else 0.0,
                       float(P.DAMP_VLOW))

    def _invalidate(self, state: SSState) -> SSState:
        return state._replace(fresh=0.0)
