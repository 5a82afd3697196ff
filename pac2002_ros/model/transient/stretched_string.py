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

from pac2002_ros.model import backend
from pac2002_ros.model.common import low_speed_alpha
from pac2002_ros.model.kinematics import eps_gamma_at_load
from pac2002_ros.model.transient.base import (
    I_FX,
    I_FY,
    I_KXK,
    I_KYA,
    I_MX,
    I_MY,
    I_MZ,
    I_MZPHI,
    I_MZPHI_INF,
    I_RL,
    I_SX,
    I_SY,
    SIGMA_MIN,
    SLIP_MAX,
    TransientModel,
    WheelConst,
)
from pac2002_ros.model.transient.spin import advance_spin, low_speed_weight, relax, spin_forcing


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

    def __init__(self, params, n_wheels: int = 1, turn_slip: bool = False,
                 preset: str = 'mfeval', *, law=None, low_speed_damping: bool = False) -> None:
        self.low_speed_damping = bool(low_speed_damping)
        super().__init__(params, n_wheels, turn_slip, preset, law=law)

    def _initial_state(self, c: WheelConst):
        return (0.0, 0.0, 0.0, None)      # u1 [m], v1 [m], phi_M [1/m], cached law outputs

    def _invalidate(self, state):
        return (*state[:3], None)

    def _update(self, c, state, dt, u, sl):
        Vx, _Vy, omega, yaw_rate, gamma, Fz = u
        u1, v1, phiM, aux = state
        P = c.P
        if aux is None:          # no previous evaluation: sigma at this load, zero slip
            r = self._row(c, Fz, 0.0, 0.0, gamma, phiM, Vx, omega, phiM)
            aux = (r[I_SX], r[I_SY], r[I_MZPHI], r[I_MZPHI_INF])
        sk, sa, Mzphi, Mzphi_inf = aux
        w = abs(Vx)
        # [R] below: pinned by test_converges_to_steady_state
        s = -1.0 if Vx < 0.0 else 1.0                                   # sgn⁺ (E125) [R]
        if sk >= SIGMA_MIN:
            e, phi1 = relax(w / sk, dt)
            u1 = e * u1 - phi1 * sl.Vsx                                 # E124 [S 39], exact ZOH
            lim = SLIP_MAX * sk
            u1 = lim if u1 > lim else (-lim if u1 < -lim else u1)
            kappa_t = u1 / sk * s                                       # E125 [S 40]
        else:
            # [R] below: pinned by test_no_relaxation_data_means_no_lag
            u1, kappa_t = 0.0, sl.kappa                                 # no relaxation [R]
        if sa >= SIGMA_MIN:
            e, phi1 = relax(w / sa, dt)
            v1 = e * v1 + phi1 * sl.Vsy                                 # E123 [S 38], exact ZOH
            lim = SLIP_MAX * sa
            v1 = lim if v1 > lim else (-lim if v1 < -lim else v1)
            alpha_t = math.atan(v1 / sa)                                # E126 [S 41]
        else:
            v1 = 0.0
            # [R] below: pinned by test_no_relaxation_data_means_no_lag
            alpha_t = low_speed_alpha(backend.PY, sl.alpha, Vx, sl.Vsy, c.VXLOW)  # [R]
        if c.turn_slip:
            if sa >= SIGMA_MIN:                                         # sigma_phi = sigma_alpha
                eps_g = eps_gamma_at_load(backend.PY, P, Fz)            # E9
                b = spin_forcing(yaw_rate, omega, gamma, eps_g, Vx)     # E141
                phiM = advance_spin(phiM, b, w, sa, dt, Mzphi, Mzphi_inf, c.VXLOW, c.R0)
            else:
                phiM = sl.phi
            phit = phi = phiM                                           # E144
        else:
            phit, phi = sl.phit, None
        if c.transition is None:
            r = c.row(Fz, kappa_t, alpha_t, gamma, phit, Vx, omega, phi)  # E127
        # [R] below: pinned by test_stretched_string_blend_is_the_exponential_in_travel
        else:                                                           # road change [R]
            self._advance_transition(c, dt, Vx, sk, sa)
            r = self._row(c, Fz, kappa_t, alpha_t, gamma, phit, Vx, omega, phi)  # E127
        Fx, Fy = r[I_FX], r[I_FY]
        if self.low_speed_damping and w < c.VXLOW:
            wv = low_speed_weight(w, c.VXLOW) * P.DAMP_VLOW
            sk_ = sk if sk >= SIGMA_MIN else SIGMA_MIN
            sa_ = sa if sa >= SIGMA_MIN else SIGMA_MIN
            # [R] below: pinned by test_low_speed_damping_option
            Fx -= wv * r[I_KXK] / sk_ * sl.Vsx                          # E128 [R]
            # [R] below: pinned by test_low_speed_damping_option
            Fy -= wv * abs(r[I_KYA]) / sa_ * sl.Vsy                     # E128 [R]
        state = (u1, v1, phiM, (r[I_SX], r[I_SY], r[I_MZPHI], r[I_MZPHI_INF]))
        return (Fx, Fy, r[I_MX], r[I_MY], r[I_MZ], kappa_t, alpha_t, r[I_RL]), state

