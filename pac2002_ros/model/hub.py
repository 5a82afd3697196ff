"""Wheel-body (hub) kinematics on a flat road, and the road's wrench on the wheel.

A rigid-body simulator knows a wheel as a body: its pose and twist.  This module does the
tyre's contact geometry from them (as Adams and Chrono do inside their tyres), so that the
tyre model gets its ISO-W inputs (spec §1.1-§1.3) and the simulator gets back a wrench it can
apply to the wheel body as it is.  Pure functions, no ROS; numpy arrays over N wheels
(:func:`hub_kinematics`, :func:`road_wrench`) and plain floats for one wheel
(:func:`hub_kinematics_one`, :func:`road_wrench_one`, the node's path) from ONE
implementation written component-wise against a backend ``xp`` (STYLE §3.4).

API (for simulators; SI units, right-handed frames)
---------------------------------------------------
``hub_kinematics(position, orientation, linear, angular, road_height, R0) -> HubKinematics``

* ``position`` (N, 3) [m]: wheel centre in a fixed frame F in which the road is the plane
  ``z = road_height`` with normal +z;
* ``orientation`` (N, 4): unit quaternion **x, y, z, w** (ROS order) of the wheel body in F.
  The body **y axis is the spin axis**, pointing to the vehicle's left when the wheel is
  upright (x forward), for left and right wheels alike.  The body may carry the spin angle
  (a rotating wheel link) or not (a spindle frame): only the axis and the velocities count;
* ``linear`` (N, 3) [m/s], ``angular`` (N, 3) [rad/s]: velocity of the wheel centre and
  angular velocity of the wheel body, **in body axes** (nav_msgs/Odometry twist convention);
* ``road_height`` [m] scalar or (N,), ``R0`` [m] scalar or (N,): the tyre's UNLOADED_RADIUS.

Returns :class:`HubKinematics`: (N,) arrays ``valid lifted gamma gamma_rate Rl rho rho_dot Vx
Vy omega yaw_rate``, ``contact`` (N, 3) and ``axes`` (N, 3, 3) (column j = axis j of the
contact frame, x_W y_W z_W, in F: the rotation contact -> F).

``road_wrench(axes, contact, position, force_w, moment_w) -> (force, moment)``: the tyre's
forces/moments at C in ISO-W contact axes (N, 3) each (Fx Fy Fz, Mx My Mz, as the model
gives them) -> the force and the moment about the wheel centre that the road exerts on the
wheel, in F, (N, 3) each.

The ``*_one`` variants take sequences of 3 / 4 floats and return floats and tuples
(``contact`` a 3-tuple, ``axes`` a row-major 3x3 tuple of tuples, ``axes[i][j]`` as above).
For a few wheels call them per wheel: about 5 µs (kinematics) + 1 µs (wrench) per wheel,
against about 170 µs + 20 µs for a numpy call on 4 wheels (numpy's per-call overhead).

Typical use, per wheel and physics step::

    k = hub_kinematics_one(p, q, v_body, w_body, road_height, P.UNLOADED_RADIUS)
    Fz = 0.0 if k.lifted else VerticalModel(P).force(k.rho, k.rho_dot, k.gamma, k.omega)
    out = model.step_rows(dt, WheelState([k.Vx], [k.Vy], [k.omega], [k.yaw_rate],
                                         [k.gamma], [Fz]))[0]
    F, M = road_wrench_one(k.axes, k.contact, p, out[0:3], out[3:6])   # apply to the body

Geometry [B §4.3.1, Fig. 4.1; spec §1.1]
----------------------------------------
With a = body y axis in F, n = (0, 0, 1) the road normal, c = |a × n|:

* ``x_W = (a × n)/c`` (road plane ∩ wheel plane, forward), ``z_W = n``, ``y_W = n × x_W``;
* camber: a = cos γ·y_W + sin γ·n (the wheel plane turned by γ about x_W, spec §1.1 sign), so
  ``γ = atan2(a·n, c)`` ∈ [-π/2, π/2], cos γ = c;
* contact point C: where the wheel plane's radial line ``u = a × x_W`` (in the wheel plane,
  normal to x_W, pointing down) from the centre P meets the road:
  ``C = P + Rl·u`` with the loaded radius ``Rl = (P_z - road_height)/cos γ`` (the distance
  P -> C in the wheel plane [B Fig. 4.1]); deflection ``ρ = R0 - Rl`` (E1);
* velocities in F: v = R·linear, ω = R·angular (R from the quaternion).  The wheel's angular
  velocity is decomposed on the (independent) axes of the wheel-plane frame and the axle,
  ``ω = ψ̇·n + γ̇·x_W + Ω·a`` [B §4.3.1: ψ̇ the yaw rate of the wheel plane, Ω the wheel
  speed of revolution]: ``γ̇ = ω·x_W``, ``Ω = (ω·y_W)/cos γ``, ``ψ̇ = ω·n - Ω·sin γ``.
  (ω·a would count ψ̇·sin γ as spin and ω·n would count Ω·sin γ as yaw: at γ = 5° and
  Ω = 100 rad/s that is 8.7 rad/s of false yaw rate.)  The spin φ of E8 then sees the
  contact patch's rotation ψ̇ + (1 - εγ)·Ω·sin γ (kinematics.py);
* ``Vx = v·x_W``, ``Vy = v·y_W``: the wheel-centre velocity in the contact frame (the
  WheelState convention; MFeval assumes V_x = V_cx [B 7.4]).  The point C itself moves at
  v + Ṙl·u + Rl·(ψ̇·n + γ̇·x_W) × u, i.e. it differs by -Rl·ψ̇·sin γ in Vx and by
  Rl·γ̇·cos γ + Ṙl·sin γ in Vy: small for a wheel that rolls without rolling over;
* ``ρ̇ = -dRl/dt = -(v·n + Rl·sin γ·γ̇)/cos γ`` (differentiating Rl·cos γ = P_z - h);
  > 0 compressing (vertical.py).

Wrench: the model's Fx, Fy, Fz, Mx, My, Mz act on the tyre at C along/about x_W, y_W, z_W
(spec §1.1), i.e. they are the road's action on the wheel.  In F:
``F = Fx·x_W + Fy·y_W + Fz·n``, ``M_C = Mx·x_W + My·y_W + Mz·n``, and reduced to the wheel
centre ``M_P = M_C + (C - P) × F`` [rigid-body statics].

Documented behaviour at the edges
---------------------------------
* Quaternion: normalised when finite with ``| |q| - 1 | <= QUAT_TOL`` (float32 round-off and
  integrator drift); otherwise (zero quaternion of an unset message, NaN, |q| far from 1)
  the wheel is **rejected**: ``valid = False``.
* Any non-finite input, or an output that overflows (absurd magnitudes, e.g. 1e200 m/s):
  ``valid = False``.  A rejected wheel has ``lifted = True`` and zero kinematics, so it
  yields no force; the caller decides to hold its previous input (the node does).
* ``lifted`` (no road contact): ``Rl >= R0`` (ρ <= 0), or the spin axis within ``AXIS_MIN``
  of the road normal (a wheel lying flat: no contact frame; ``axes`` = F's axes there).  A
  lifted wheel reports ``rho = rho_dot = 0``, ``Rl = R0``, ``contact`` = the lowest point of
  the free tyre (P + R0·u), and its velocities, γ and Ω as computed.
* A centre below the road (``Rl < 0``) is clamped to ``Rl = 0`` (ρ = R0): the road cannot
  pass the wheel centre [R] (test_hub.py::test_centre_below_road_clamped).
* Far heights (1e9 m above the road) are merely lifted; all outputs of a valid wheel are
  finite.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from pac2002_ros.model import backend

Array = npt.NDArray[np.float64]

QUAT_TOL = 0.05     # accepted | |q| - 1 | before normalising; beyond: rejected [R]
AXIS_MIN = 1e-6     # cos γ below this: spin axis along the road normal, lifted [R]


class HubKinematics(NamedTuple):
    """Tyre inputs derived from a wheel body's pose and twist (see the module docstring).

    numpy path: (N,) arrays, ``contact`` (N, 3), ``axes`` (N, 3, 3); float path: floats,
    a 3-tuple and a 3x3 tuple.  SI units, ISO-W contact frame.
    """

    valid: Any       # bool: input accepted (finite, quaternion normalisable)
    lifted: Any      # bool: no road contact (ρ <= 0, axis along the normal, or rejected)
    gamma: Any       # inclination angle γ [rad] (spec §1.1 sign)
    gamma_rate: Any  # γ̇ = ω·x_W [rad/s]
    Rl: Any          # loaded radius [m] (R0 when lifted)
    rho: Any         # deflection R0 - Rl [m] (E1), 0 when lifted
    rho_dot: Any     # deflection rate [m/s] (> 0 compressing), 0 when lifted
    Vx: Any          # wheel-centre velocity along x_W [m/s]
    Vy: Any          # wheel-centre velocity along y_W [m/s]
    omega: Any       # spin Ω about the axle, relative to the wheel-plane frame [rad/s]
    yaw_rate: Any    # ψ̇ of the wheel plane about the road normal (+z) [rad/s]
    contact: Any     # contact point C in F [m]
    axes: Any        # contact frame: axes[..., i, j] = component i of axis j (x_W y_W z_W)


def _core(xp, px, py, pz, qx, qy, qz, qw, vx, vy, vz, wx, wy, wz, h, R0):
    """Compute the module docstring's geometry, component-wise (finite inputs, |q| = 1)."""
    # rotation matrix of the unit quaternion (x, y, z, w), body -> F [Shuster 1993]
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - qz * qw)
    r02 = 2.0 * (qx * qz + qy * qw)
    r10 = 2.0 * (qx * qy + qz * qw)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - qx * qw)
    r20 = 2.0 * (qx * qz - qy * qw)
    r21 = 2.0 * (qy * qz + qx * qw)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    ax, ay, az = r01, r11, r21                        # spin axis a = body y in F
    Vfx = r00 * vx + r01 * vy + r02 * vz              # v = R·linear
    Vfy = r10 * vx + r11 * vy + r12 * vz
    Vfz = r20 * vx + r21 * vy + r22 * vz
    Wfx = r00 * wx + r01 * wy + r02 * wz              # ω = R·angular
    Wfy = r10 * wx + r11 * wy + r12 * wz
    Wfz = r20 * wx + r21 * wy + r22 * wz

    c = xp.sqrt(ax * ax + ay * ay)                    # |a × n| = cos γ
    flat = c < AXIS_MIN                               # axis along the normal: no frame [R]
    cs = xp.where(flat, 1.0, c)
    xWx = xp.where(flat, 1.0, ay / cs)                # x_W = (a × n)/c     [B Fig. 4.1]
    xWy = xp.where(flat, 0.0, -ax / cs)
    yWx, yWy = -xWy, xWx                              # y_W = n × x_W
    sg = az                                           # sin γ = a·n
    gamma = _atan2(xp, sg, c)                         # spec §1.1: a = cos γ·y_W + sin γ·n
    ux = xp.where(flat, 0.0, ax * az / cs)            # u = a × x_W (radial, downwards)
    uy = xp.where(flat, 0.0, ay * az / cs)
    uz = xp.where(flat, -1.0, -c)

    Rl_raw = (pz - h) / cs                            # Rl·cos γ = P_z - h  [B Fig. 4.1]
    lifted = flat | (Rl_raw >= R0) if xp is backend.NP else (flat or Rl_raw >= R0)
    Rl = xp.where(lifted, R0, xp.where(Rl_raw > 0.0, Rl_raw, 0.0))   # clamp Rl >= 0 [R]
    rho = R0 - Rl                                     # E1 [S 7]

    Vx = Vfx * xWx + Vfy * xWy                        # v·x_W
    Vy = Vfx * yWx + Vfy * yWy                        # v·y_W
    gamma_rate = Wfx * xWx + Wfy * xWy                # γ̇ = ω·x_W
    omega = (Wfx * yWx + Wfy * yWy) / cs              # Ω = (ω·y_W)/cos γ  [B §4.3.1]
    yaw_rate = Wfz - omega * sg                       # ψ̇ = ω·n - Ω·sin γ
    rho_dot = xp.where(lifted, 0.0, -(Vfz + Rl * sg * gamma_rate) / cs)   # -dRl/dt

    cx, cy, cz = px + Rl * ux, py + Rl * uy, pz + Rl * uz                 # C = P + Rl·u
    axes = ((xWx, yWx, 0.0), (xWy, yWy, 0.0), (0.0, 0.0, 1.0))
    return (lifted, gamma, gamma_rate, Rl, rho, rho_dot, Vx, Vy, omega, yaw_rate,
            (cx, cy, cz), axes)


def _atan2(xp, y, x):
    return math.atan2(y, x) if xp is backend.PY else np.arctan2(y, x)


_INVALID_AXES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def hub_kinematics_one(position, orientation, linear, angular, road_height: float,
                       R0: float) -> HubKinematics:
    """Tyre inputs of one wheel from its pose and twist (float path; module docstring).

    Parameters
    ----------
    position : sequence of 3 float
        Wheel centre in the fixed frame F [m].
    orientation : sequence of 4 float
        Wheel-body quaternion x, y, z, w in F (body y = spin axis).
    linear : sequence of 3 float
        Wheel-centre velocity in body axes [m/s].
    angular : sequence of 3 float
        Wheel-body angular velocity in body axes [rad/s].
    road_height : float
        Height of the road plane z = road_height in F [m].
    R0 : float
        Unloaded radius [m] (> 0).

    Returns
    -------
    HubKinematics
        Floats; ``contact`` a 3-tuple, ``axes`` a 3x3 tuple.  ``valid = False`` (and lifted,
        zero kinematics) for a rejected input.
    """
    try:
        px, py, pz = (float(x) for x in position)
        qx, qy, qz, qw = (float(x) for x in orientation)
        vx, vy, vz = (float(x) for x in linear)
        wx, wy, wz = (float(x) for x in angular)
        h, R0 = float(road_height), float(R0)
        qn = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        ok = (math.isfinite(px + py + pz + vx + vy + vz + wx + wy + wz + h + R0 + qn)
              and abs(qn - 1.0) <= QUAT_TOL and R0 > 0.0)
    except (TypeError, ValueError, OverflowError):
        ok = False
    if ok:
        out = _core(backend.PY, px, py, pz, qx / qn, qy / qn, qz / qn, qw / qn,
                    vx, vy, vz, wx, wy, wz, h, R0)
        lifted, *vals, contact, axes = out
        ok = math.isfinite(sum(vals) + sum(contact))
        if ok:
            return HubKinematics(True, bool(lifted), *vals, contact, axes)
    return HubKinematics(False, True, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                         (0.0, 0.0, 0.0), _INVALID_AXES)


def hub_kinematics(position, orientation, linear, angular, road_height,
                   R0) -> HubKinematics:
    """Tyre inputs of N wheels from their poses and twists (numpy path; module docstring).

    Parameters
    ----------
    position : array_like, shape (N, 3)
        Wheel centres in the fixed frame F [m].
    orientation : array_like, shape (N, 4)
        Wheel-body quaternions x, y, z, w in F (body y = spin axis).
    linear : array_like, shape (N, 3)
        Wheel-centre velocities in body axes [m/s].
    angular : array_like, shape (N, 3)
        Wheel-body angular velocities in body axes [rad/s].
    road_height : float or array_like, shape (N,)
        Height of the road plane in F [m].
    R0 : float or array_like, shape (N,)
        Unloaded radii [m] (> 0).

    Returns
    -------
    HubKinematics
        (N,) arrays, ``contact`` (N, 3), ``axes`` (N, 3, 3); every value finite.
    """
    P = np.atleast_2d(np.asarray(position, dtype=float))
    n = P.shape[0]
    Q = np.asarray(orientation, dtype=float).reshape(n, 4)
    V = np.asarray(linear, dtype=float).reshape(n, 3)
    W = np.asarray(angular, dtype=float).reshape(n, 3)
    if P.shape != (n, 3):
        raise ValueError(f'position must have shape (N, 3), got {P.shape}')
    h = np.broadcast_to(np.asarray(road_height, dtype=float), (n,))
    R = np.broadcast_to(np.asarray(R0, dtype=float), (n,))
    with np.errstate(all='ignore'):
        qn = np.sqrt(np.sum(Q * Q, axis=1))
        ok = (np.isfinite(P).all(1) & np.isfinite(V).all(1) & np.isfinite(W).all(1)
              & np.isfinite(h) & np.isfinite(R) & (R > 0.0) & np.isfinite(qn)
              & (np.abs(qn - 1.0) <= QUAT_TOL))
        m = ok[:, None]
        P = np.where(m, P, 0.0)
        Q = np.where(m, Q / np.where(ok, qn, 1.0)[:, None], (0.0, 0.0, 0.0, 1.0))
        V = np.where(m, V, 0.0)
        W = np.where(m, W, 0.0)
        hh = np.where(ok, h, 0.0)
        RR = np.where(ok, R, 1.0)
        lifted, *vals, contact, axes = _core(backend.NP, *P.T, *Q.T, *V.T, *W.T, hh, RR)
        vals = [np.broadcast_to(v, (n,)).astype(float) for v in vals]
        C = np.stack(np.broadcast_arrays(*contact), axis=-1)
        A = np.empty((n, 3, 3))
        for i in range(3):
            for j in range(3):
                A[:, i, j] = axes[i][j]
        ok &= np.isfinite(C).all(1)
        for v in vals:
            ok &= np.isfinite(v)
    lifted = np.asarray(lifted, dtype=bool) | ~ok
    vals = [np.where(ok, v, 0.0) for v in vals]
    C = np.where(ok[:, None], C, 0.0)
    A = np.where(ok[:, None, None], A, np.eye(3))
    return HubKinematics(ok, lifted, *vals, C, A)


def road_wrench_one(axes, contact, position, force_w, moment_w) -> tuple[tuple, tuple]:
    """Road-on-wheel force and moment about the wheel centre, in F (float path).

    Parameters
    ----------
    axes : 3x3 nested sequence
        Contact frame, ``axes[i][j]`` = component i of axis j in F (``HubKinematics.axes``).
    contact : sequence of 3 float
        Contact point C in F [m].
    position : sequence of 3 float
        Wheel centre P in F [m].
    force_w : sequence of 3 float
        Fx, Fy, Fz at C in contact axes [N] (ISO-W, on the tyre).
    moment_w : sequence of 3 float
        Mx, My, Mz about C in contact axes [N·m].

    Returns
    -------
    tuple
        ``((Fx, Fy, Fz), (Mx, My, Mz))`` in F [N], [N·m] about P.
    """
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = axes
    f0, f1, f2 = force_w
    m0, m1, m2 = moment_w
    Fx = a00 * f0 + a01 * f1 + a02 * f2               # F = Fx·x_W + Fy·y_W + Fz·z_W
    Fy = a10 * f0 + a11 * f1 + a12 * f2
    Fz = a20 * f0 + a21 * f1 + a22 * f2
    rx = contact[0] - position[0]                      # C - P
    ry = contact[1] - position[1]
    rz = contact[2] - position[2]
    Mx = a00 * m0 + a01 * m1 + a02 * m2 + ry * Fz - rz * Fy   # M_P = M_C + (C - P) × F
    My = a10 * m0 + a11 * m1 + a12 * m2 + rz * Fx - rx * Fz
    Mz = a20 * m0 + a21 * m1 + a22 * m2 + rx * Fy - ry * Fx
    return (Fx, Fy, Fz), (Mx, My, Mz)


def road_wrench(axes, contact, position, force_w, moment_w) -> tuple[Array, Array]:
    """Road-on-wheel force and moment about the wheel centres, in F (numpy path).

    Parameters
    ----------
    axes : array_like, shape (N, 3, 3)
        Contact frames (``HubKinematics.axes``).
    contact : array_like, shape (N, 3)
        Contact points in F [m].
    position : array_like, shape (N, 3)
        Wheel centres in F [m].
    force_w : array_like, shape (N, 3)
        Fx, Fy, Fz at C in contact axes [N].
    moment_w : array_like, shape (N, 3)
        Mx, My, Mz about C in contact axes [N·m].

    Returns
    -------
    tuple of ndarray
        ``(force, moment)``, each (N, 3), in F [N], [N·m] about the centre.
    """
    A = np.asarray(axes, dtype=float)
    F = np.einsum('nij,nj->ni', A, np.asarray(force_w, dtype=float))
    r = np.asarray(contact, dtype=float) - np.asarray(position, dtype=float)
    M = np.einsum('nij,nj->ni', A, np.asarray(moment_w, dtype=float)) + np.cross(r, F)
    return F, M
