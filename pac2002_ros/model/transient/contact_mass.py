"""Contact-mass model: a contact body on carcass springs, sliding under the slip forces.

Spec §5.2 (E129-E140, [S 45-56]); turn slip / parking with sigma_phi = sigma_c (E141-E144).
States per wheel: carcass deflections u, v [m] and yaw deflection beta [rad] of the body
relative to the rim; its sliding velocities Vcx, Vcy [m/s] and yaw rate r_c [rad/s]; the tread
slips kappa~ and q = tan(alpha') (E133-E134); phi_M [1/m] with turn slip.

Equations (rim-side slip velocities Vsx, Vsy, yaw rate of the wheel about z_W; w = |Vx|)::

    du/dt = Vcx - Vsx,  dv/dt = Vcy - Vsy,  dbeta/dt = r_c - yaw_rate                 E132
    m_c·(dVcx/dt - r_c·Vcy) = Fsx - c_x·u - k_x·du/dt                               E129
    m_c·(dVcy/dt + r_c·Vcx) = Fsy - c_y·v - k_y·dv/dt                               E130
    J_c·dr_c/dt = Msz - c_psi·beta - k_psi·dbeta/dt                                 E131
    sigma_c·dkappa~/dt + w·kappa~ = -Vcx                                            E134
    sigma_c·dq/dt + w·q = Vcy - Vx·(beta - beta_st),   beta_st = Msz/c_psi          E133, E135
    Fsx, Fsy, Msz = law(kappa' = kappa~·sgn⁺(Vx), alpha' = atan q)                  E139
    wheel forces: Fx = c_x·u + k_x·du/dt, Fy = c_y·v + k_y·dv/dt,
                  Mz = c_psi·beta + k_psi·dbeta/dt                                  E140

Reconstructions [R]: kappa' = kappa~·sgn⁺(Vx) (the sign convention of E125, so that kappa' is the
spec §1.2 slip -Vsx/Vx in reverse too); ``-Vx·(beta - beta_st)`` equals the seed's
``-Vx·beta + |Vx|·beta_st`` for Vx >= 0 and keeps the steady state exact for Vx < 0.

Integration (stiff, body modes ~100-300 Hz): linearly implicit (Rosenbrock-) Euler, L-stable,
on the subsystems (u, Vcx, kappa~) and (v, Vcy, q, beta, r_c), each solved in closed form.
The slip forces are linearised about the previous evaluation with secant slopes (the slope
of the chord from the origin, which for a concave Magic Formula curve lies between the tangent
and the initial stiffness Kxk, |Kya|/(1 + q²); see ``slope``), dMsz/dq = -t·dFsy/dq (kept
only where it stiffens yaw); the Coriolis terms are explicit.  The lateral slope was the
initial stiffness |Kya|/(1 + q²) before; in saturation (dFsy/dq ~ 0, sigma_c/|Vx| << dt) that
Jacobian error damped the body artificially at 1 ms: after a step of LMUY at 6 deg, 20 m/s the
travel to 90 % was 0.14 m against 0.040 m in the dt -> 0 limit; with the secant 0.080 m.
The 38 % overshoot of that step response (dt -> 0) is the model's own: in full sliding the
slip force does not damp the body, and the transmitted force c_y·v + k_y·dv/dt of a body with
zeta_c = 0.5 overshoots a step; a live friction change therefore goes through the road
transition of ``transition.py`` (spec §6 T4).
The fixed point is the exact steady state: Vcx = Vsx, Vcy = Vsy, beta = beta_st, so
kappa' = -Vsx/Vx, tan alpha' = Vsy/|Vx| and the wheel forces equal the law's forces.

Parameters (file value where present, else the proposals of spec §5.2, all [R])::

    c_x   = LONGITUDINAL_STIFFNESS·(1 + PCFX1·dfz + PCFX2·dfz²)·(1 + PCFX3·dpi) if in the file
            (E119), else Kxk/max(sigma_kappa - a, 0.5·sigma_kappa), else (no sigma_kappa)
            LONGITUDINAL_STIFFNESS (its §2.6 default)
    c_y   = same with LATERAL_STIFFNESS, PCFY*, |Kya|, sigma_alpha
    c_psi = YAW_STIFFNESS if in the file, else c_y·(a³/3 + a²·s + a·s²)/(a + s),
            s = max(sigma_alpha - a, 0)
    m_c   = m_tyre·2a/(2π·R0), m_tyre = MASS, else TIRE_MASS, else 9.3 kg
    J_c   = m_c·((2a)² + WIDTH²)/12
    k_x, k_y, k_psi = 2·zeta_c·sqrt(c·m) (J_c for psi), zeta_c = 0.5
    sigma_c = a·max(1 - theta·xi, 0.05),  theta = |Kya|/(3·|muy|·Fz),
    xi = sqrt(q² + (Kxk/Kya)²·kappa'²)/max(|1 + kappa'|, 0.05)                      E136-E138

[R] pinned by test_standstill_natural_frequency, test_t4_mu_step_progressive_spec.

[R] pinned by test_converges_to_steady_state (reverse-braking).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import backend
from pac2002_ros.model.common import TINY, fz0_prime, load_increment
from pac2002_ros.model.extras import carcass_stiffness
from pac2002_ros.model.steady_state import Forces
from pac2002_ros.model.transient.base import (
    SIGMA_MIN,
    SLIP_MAX,
    TransientModel,
    WheelConst,
    base_const,
    travel,
)
from pac2002_ros.model.transient.spin import advance_spin, spin_forcing
from pac2002_ros.model.transient.transition import NO_BLEND, Blend, advance_blend, law_at

# [R] below: pinned by test_standstill_natural_frequency
ZETA_C = 0.5        # damping ratio of the carcass dampers (spec §5.2 proposal) [R]
M_TYRE_DEFAULT = 9.3  # tyre mass when the file has none (MFeval default) [kg]
# [R] below: pinned by test_absurd_but_finite_inputs
A_MIN = 1e-3        # floor of the half contact length in the body parameters [m] [R]
# [R] below: pinned by test_absurd_but_finite_inputs
C_MIN = 1.0         # floor of the carcass stiffnesses [N/m] [R]
SIGC_FLOOR = 0.05   # sigma_c >= 0.05·a in full sliding (spec §5.2 guard)
KAPPA_DEN_MIN = 0.05  # |1 + kappa'| >= 0.05 in xi (spec §5.2 guard)
# [R] below: pinned by test_t4_mu_step_progressive_spec
SLIP_LIN = 0.02     # below this |slip| the slip-force slope is the initial stiffness [R]
# [R] below: pinned by test_t4_mu_step_progressive_spec
SLOPE_FLOOR = 1e-3  # slope >= 1e-3 x the initial stiffness in the linearisation [R]


def slope(F: float, x: float, K: float) -> float:
    """Slope used to linearise a slip force F(x) with initial stiffness K > 0 [R].

    The secant F/x: equal to K in the linear range, never below the tangent of a concave
    Magic Formula curve (so the linearly implicit step stays stable), ~0 in full sliding
    (so a slip that keeps growing at standstill does not fake a stiff tread).  K itself for
    |x| <= SLIP_LIN (offsets SHx, SVx would spoil the secant), floored at SLOPE_FLOOR·K.

    [R] pinned by test_t4_mu_step_progressive_spec.
    """
    if -SLIP_LIN <= x <= SLIP_LIN:
        return K
    sec = F / x
    lo = SLOPE_FLOOR * K
    return K if sec > K else (lo if sec < lo else sec)


class CMConst(NamedTuple):
    """Constants of a contact-mass wheel (``base.Const`` first; the spec §5.2 table's inputs)."""

    dpi: float
    VXLOW: float
    R0: float
    cx_file: float    # 1.0: LONGITUDINAL_STIFFNESS (and PCFX*) from the file (E119)
    cy_file: float    # 1.0: LATERAL_STIFFNESS (and PCFY*) from the file (E119)
    cpsi_file: float  # 1.0: YAW_STIFFNESS from the file
    c_long: float     # LONGITUDINAL_STIFFNESS [N/m] (file or its §2.6 default)
    c_lat: float      # LATERAL_STIFFNESS [N/m]
    c_yaw: float      # YAW_STIFFNESS [N m/rad]
    Fz0p: float       # Fz0' (E12) [N]
    m_per_a: float    # contact-body mass per half contact length, m_c = m_per_a·a [kg/m]
    W2: float         # WIDTH² [m²]
    z2: float         # 2·zeta_c of the carcass dampers


class BodyParams(NamedTuple):
    """Contact-body parameters at one operating point (spec §5.2 table), SI."""

    m: float
    J: float
    cx: float
    cy: float
    cpsi: float
    kx: float
    ky: float
    kpsi: float
    sigma_c: float


class CMState(NamedTuple):
    """State of a contact-mass wheel and the law outputs it keeps from the last step."""

    u: float          # carcass deflections [m] and yaw deflection [rad] (E132)
    v: float
    beta: float
    Vcx: float        # sliding velocities of the contact body [m/s] and its yaw rate (E129-E131)
    Vcy: float
    r_c: float
    kappa_tr: float   # tread slips kappa~ and q = tan(alpha') (E133-E134)
    q: float
    phiM: float       # transient spin [1/m] (E141-E144, with turn slip)
    fresh: float      # 1.0: aux is the last step's law evaluation; 0.0: none yet
    aux: Forces       # law outputs of the last step (one step lag of the coefficients)
    tr: Blend         # road transition (transition.py)


def cm_body(P, C: CMConst, aux: Forces, Fz: float, kappa_p: float, q: float) -> BodyParams:
    """Contact-body parameters from the law outputs ``aux`` (spec §5.2 table, E136-E138).

    ``kappa_p``: transient longitudinal slip kappa' (spec §1.2 sign); ``q``: tan alpha'.
    """
    Kxk, Kya, muy, a = aux.Kxk, aux.Kya, aux.muy, aux.a
    sk, sa = aux.sigmax, aux.sigmay
    a = a if a > A_MIN else A_MIN
    Kxk = -Kxk if Kxk < 0.0 else Kxk
    aKya = -Kya if Kya < 0.0 else Kya
    Cx_f = 0.0
    Cy_f = 0.0
    if C.cx_file > 0.0 or C.cy_file > 0.0:
        dfz = load_increment(backend.PY, Fz, C.Fz0p)                    # E13
        Cx_f, Cy_f = carcass_stiffness(P, dfz, C.dpi)                   # E119 [P 17, 18]
    if C.cx_file > 0.0:
        cx = Cx_f
    elif sk >= SIGMA_MIN:
        cx = Kxk / max(sk - a, 0.5 * sk)                                # §5.2 sk = a + Kxk/cx
    else:
        # [R] below: pinned by test_no_sigma_falls_back_to_default_carcass_stiffness
        cx = C.c_long                                                   # no sigma_kappa [R]
    if C.cy_file > 0.0:
        cy = Cy_f
    elif sa >= SIGMA_MIN:
        cy = aKya / max(sa - a, 0.5 * sa)                               # §5.2 sa = a + |Kya|/cy
    else:
        # [R] below: pinned by test_no_sigma_falls_back_to_default_carcass_stiffness
        cy = C.c_lat                                                    # no sigma_alpha [R]
    cx = cx if cx > C_MIN else C_MIN
    cy = cy if cy > C_MIN else C_MIN
    if C.cpsi_file > 0.0:
        cpsi = C.c_yaw
    else:
        s = sa - a if sa > a else 0.0
        # [R] below: pinned by test_yaw_body_at_standstill_carries_the_spin_moment
        cpsi = cy * (a * a * a / 3.0 + a * a * s + a * s * s) / (a + s)  # §5.2 statics [R]
    cpsi = cpsi if cpsi > C_MIN * a * a else C_MIN * a * a
    # [R] below: pinned by test_standstill_natural_frequency
    m = C.m_per_a * a                                                   # §5.2 arc mass [R]
    # [R] below: pinned by test_yaw_body_at_standstill_carries_the_spin_moment
    J = m * (4.0 * a * a + C.W2) / 12.0                                 # §5.2 patch [R]
    kx = C.z2 * math.sqrt(cx * m)
    ky = C.z2 * math.sqrt(cy * m)
    kpsi = C.z2 * math.sqrt(cpsi * J)
    den = 3.0 * abs(muy) * Fz
    theta = aKya / den if den > TINY else 0.0                           # E137 [S 55]
    ratio = Kxk / aKya if aKya > TINY else 0.0
    kd = abs(1.0 + kappa_p)
    kd = kd if kd > KAPPA_DEN_MIN else KAPPA_DEN_MIN
    # [R] below: pinned by test_t5_brake_cycle_contact_mass
    xi = math.sqrt(q * q + ratio * ratio * kappa_p * kappa_p) / kd      # E138 [S 56] [R]
    f = 1.0 - theta * xi
    sigma_c = a * (f if f > SIGC_FLOOR else SIGC_FLOOR)                 # E136 [S 54] + guard
    return BodyParams(m, J, cx, cy, cpsi, kx, ky, kpsi, sigma_c)


def cm_law(law, law_old, P, Po, M, tr: Blend, Fz, k, q, phiM, phit, Vx, omega, gamma):
    """Evaluate the law at the tread slips: ``(Forces, kappa', alpha')`` (E139, E144)."""
    sg = -1.0 if Vx < 0.0 else 1.0
    # [R] below: pinned by test_converges_to_steady_state
    kappa_p = k * sg                                                    # [R] sign of E125
    alpha_p = math.atan(q)                                              # E139
    if M.turn_slip:
        phit_l = phiM                                                   # E144
        phi_l = phiM
    else:
        phit_l = phit
        phi_l = None
    # [R] below: pinned by test_t4_mu_step_progressive_spec (road change: blended)
    r = law_at(law, law_old, P, Po, tr, Fz, kappa_p, alpha_p, gamma, phit_l, Vx, omega, phi_l)
    return r, kappa_p, alpha_p


def cm_update(law, law_old, P, Po, M, C, dt, Vx, omega, yaw_rate, gamma, Fz, eps_g, Vsx, Vsy,
              kappa, alpha, phit, phi, s):
    """One linearly implicit Euler step of the contact body (``base.wheel_step``'s ``update``)."""
    u0, v0, b0, U0, V0, r0, k0, q0, phiM = s.u, s.v, s.beta, s.Vcx, s.Vcy, s.r_c, s.kappa_tr, \
        s.q, s.phiM
    tr = s.tr
    if s.fresh > 0.0:
        aux = s.aux
    else:
        aux, _kp, _ap = cm_law(law, law_old, P, Po, M, tr, Fz, k0, q0, phiM, phit, Vx, omega,
                               gamma)
    Fsx, Fsy, Msz, Kxk, Kya = aux.Fx, aux.Fy, aux.Mz, aux.Kxk, aux.Kya
    t, Mzphi, Mzphi_inf = aux.t, aux.Mzphi, aux.Mzphi_inf
    h = dt
    w = abs(Vx)
    sg = -1.0 if Vx < 0.0 else 1.0
    bp = cm_body(P, C, aux, Fz, k0 * sg, q0)
    m, J, cx, cy, cpsi, kx, ky, kpsi, sc = bp.m, bp.J, bp.cx, bp.cy, bp.cpsi, bp.kx, bp.ky, \
        bp.kpsi, bp.sigma_c
    # longitudinal (u, Vcx, kappa~): linearly implicit Euler, closed form
    # [R] below: pinned by test_t4_mu_step_progressive_spec
    Cx = slope(Fsx, k0, abs(Kxk))                                       # dFsx/dkappa~ [R]
    a11 = m + h * kx + h * h * cx
    b1 = m * U0 + h * (Fsx - Cx * k0 - cx * u0 + (h * cx + kx) * Vsx + m * r0 * V0)
    dk = sc + h * w
    U = (b1 + h * Cx * sc * k0 / dk) / (a11 + h * h * Cx / dk)          # E129, E134
    k = (sc * k0 - h * U) / dk
    uu = u0 + h * (U - Vsx)                                             # E132
    # lateral + yaw (v, Vcy, q, beta, r_c)
    Cy = Kya / (1.0 + q0 * q0)                         # dFsy/dq: at most the linear-in-alpha'
    # [R] below: pinned by test_t4_mu_step_progressive_spec
    if not -SLIP_LIN <= q0 <= SLIP_LIN:                # slope, the secant Fsy/q [R] (slope)
        sec = Fsy / q0
        lo = SLOPE_FLOOR * Cy
        if Cy < 0.0:                                                    # Kya < 0 in ISO
            Cy = Cy if sec < Cy else (lo if sec > lo else sec)
        else:
            Cy = Cy if sec > Cy else (lo if sec < lo else sec)
    Cm = -t * Cy                                                        # dMsz/dq ~ -t·dFsy/dq
    if Vx * Cm < 0.0:
        Cm = 0.0                                                        # keep only if stiffening
    beta_st = Msz / cpsi                                                # E135 [S 53]
    l11 = m + h * ky + h * h * cy
    l13 = -h * Cy
    lb1 = m * V0 + h * (Fsy - Cy * q0 - cy * v0 + (h * cy + ky) * Vsy - m * r0 * U0)
    l22 = J + h * kpsi + h * h * cpsi
    l23 = -h * Cm
    lb2 = J * r0 + h * (Msz - Cm * q0 - cpsi * b0 + (h * cpsi + kpsi) * yaw_rate)
    l31 = -h
    l32 = h * h * Vx
    l33 = sc + h * w
    lb3 = sc * q0 - h * Vx * (b0 - h * yaw_rate - beta_st)
    den = l33 - l31 * l13 / l11 - l32 * l23 / l22
    q = (lb3 - l31 * lb1 / l11 - l32 * lb2 / l22) / den                 # E130, E131, E133
    V = (lb1 - l13 * q) / l11
    r = (lb2 - l23 * q) / l22
    v = v0 + h * (V - Vsy)                                              # E132
    beta = b0 + h * (r - yaw_rate)
    # [R] below: pinned by test_absurd_but_finite_inputs
    k = SLIP_MAX if k > SLIP_MAX else (-SLIP_MAX if k < -SLIP_MAX else k)  # bound [R]
    q = SLIP_MAX if q > SLIP_MAX else (-SLIP_MAX if q < -SLIP_MAX else q)
    if M.turn_slip:                                                     # sigma_phi = sigma_c
        b = spin_forcing(yaw_rate, omega, gamma, eps_g, Vx)             # E141
        phiM = advance_spin(phiM, b, w, sc, h, Mzphi, Mzphi_inf, C.VXLOW, C.R0)
    # [R] below: pinned by test_t4_mu_step_progressive_spec
    if tr.on > 0.0:                     # road change: tread + carcass length [R] §6 T4
        tr = advance_blend(tr, travel(Vx, C.VXLOW, h), sc + abs(Kxk) / cx, sc + abs(Kya) / cy)
    rr, kappa_p, alpha_p = cm_law(law, law_old, P, Po, M, tr, Fz, k, q, phiM, phit, Vx, omega,
                                  gamma)
    Fx = cx * uu + kx * (U - Vsx)                                       # E140
    Fy = cy * v + ky * (V - Vsy)
    Mz = cpsi * beta + kpsi * (r - yaw_rate)
    st = CMState(uu, v, beta, U, V, r, k, q, phiM, 1.0, rr, tr)
    return Fx, Fy, rr.Mx, rr.My, Mz, kappa_p, alpha_p, rr.Rl, st


_ZERO_LAW = Forces(*([0.0] * len(Forces._fields)))


class ContactMass(TransientModel):
    """Contact-mass transient model (PAC2002 USE_MODE 21-25).

    Parameters
    ----------
    params, n_wheels, turn_slip, preset, law
        See :class:`TransientModel`.
    damping_ratio : float
        zeta_c of the carcass dampers k = 2·zeta_c·sqrt(c·m) (default 0.5, spec §5.2).
    """

    name = 'contact_mass'
    Const = CMConst
    initial = CMState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, _ZERO_LAW, NO_BLEND)
    update = staticmethod(cm_update)

    def __init__(self, params, n_wheels: int = 1, turn_slip: bool = False,
                 preset: str = 'mfeval', *, law=None, damping_ratio: float = ZETA_C) -> None:
        if not (isinstance(damping_ratio, (int, float)) and 0.0 <= damping_ratio < math.inf):
            raise ModelInputError(f'damping_ratio must be finite and >= 0, got {damping_ratio!r}')
        self.damping_ratio = float(damping_ratio)
        super().__init__(params, n_wheels, turn_slip, preset, law=law)

    def _const_values(self, P) -> CMConst:
        used = set(getattr(P, 'defaults_used', ()))
        if 'MASS' not in used:
            m_tyre = P.MASS
        elif 'TIRE_MASS' not in used and getattr(P, 'TIRE_MASS', 0.0) > 0.0:
            m_tyre = P.TIRE_MASS
        else:
            m_tyre = M_TYRE_DEFAULT
        m_tyre = m_tyre if m_tyre > 0.0 else M_TYRE_DEFAULT
        R0 = P.UNLOADED_RADIUS
        return CMConst(*base_const(P), float('LONGITUDINAL_STIFFNESS' not in used),
                       float('LATERAL_STIFFNESS' not in used), float('YAW_STIFFNESS' not in used),
                       float(P.LONGITUDINAL_STIFFNESS), float(P.LATERAL_STIFFNESS),
                       float(P.YAW_STIFFNESS), fz0_prime(backend.PY, P),        # E12
                       m_tyre * 2.0 / (2.0 * math.pi * R0), P.WIDTH * P.WIDTH,
                       2.0 * self.damping_ratio)

    def body(self, c: WheelConst, aux: tuple, Fz: float, kappa_p: float, q: float) -> BodyParams:
        """Contact-body parameters of wheel constants ``c`` from the law outputs ``aux``.

        Parameters
        ----------
        c : WheelConst
            Wheel constants.
        aux : tuple
            Law outputs (the ``steady_state.Forces`` fields of the last evaluation).
        Fz : float
            Load [N].
        kappa_p : float
            Transient longitudinal slip kappa' (spec §1.2 sign).
        q : float
            tan of the transient slip angle.

        Returns
        -------
        BodyParams
            Masses, springs, dampers and the tread relaxation length sigma_c.
        """
        return cm_body(c.P, c.C, Forces(*aux), Fz, kappa_p, q)

    def _invalidate(self, state: CMState) -> CMState:
        return state._replace(fresh=0.0)
