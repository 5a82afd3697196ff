"""Hub (wheel-body) kinematics and the road wrench: hand-computed geometry, invariances, edges.

Expected values come from the geometry worked by hand in each test (rotation of a unit
vector, Rl = h/cos γ, r × F), never from hub.py itself.
"""

import math

import numpy as np
import pytest

from pac2002_ros.model.hub import (
    QUAT_TOL,
    hub_kinematics,
    hub_kinematics_one,
    road_wrench,
    road_wrench_one,
)

R0 = 0.32


def qmul(a, b):
    """Hamilton product of quaternions (x, y, z, w)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def qaxis(axis, angle):
    s = math.sin(angle / 2.0)
    x, y, z = axis
    return (x * s, y * s, z * s, math.cos(angle / 2.0))


def rot_z(v, psi):
    c, s = math.cos(psi), math.sin(psi)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


def rot_y_t(v, th):
    """R_y(th)^T v: a body-axes vector seen from a body turned by th about its y axis."""
    c, s = math.cos(th), math.sin(th)
    return (c * v[0] - s * v[2], v[1], s * v[0] + c * v[2])


def test_upright_wheel_by_hand():
    k = hub_kinematics_one((1.0, 2.0, 0.3), (0, 0, 0, 1), (10.0, 0.5, -0.1), (0.0, 30.0, 0.2),
                           0.0, R0)
    assert k.valid
    assert not k.lifted
    assert k.gamma == pytest.approx(0.0, abs=1e-15)
    assert k.Rl == pytest.approx(0.3)
    assert k.rho == pytest.approx(0.02)
    assert k.rho_dot == pytest.approx(0.1)          # centre moving down at 0.1 m/s
    assert (k.Vx, k.Vy) == pytest.approx((10.0, 0.5))
    assert k.omega == pytest.approx(30.0)
    assert k.yaw_rate == pytest.approx(0.2)
    assert k.contact == pytest.approx((1.0, 2.0, 0.0))
    assert np.allclose(k.axes, np.eye(3))


def test_heading_90deg_by_hand():
    # body x -> F +y, body y -> F -x: the wheel heads along +y
    k = hub_kinematics_one((0, 0, 0.31), qaxis((0, 0, 1), math.pi / 2), (8.0, -0.4, 0.0),
                           (0.0, 25.0, 0.0), 0.0, R0)
    assert np.allclose(np.array(k.axes)[:, 0], (0, 1, 0))      # x_W
    assert np.allclose(np.array(k.axes)[:, 1], (-1, 0, 0))     # y_W = spin axis
    assert (k.Vx, k.Vy) == pytest.approx((8.0, -0.4))
    assert k.omega == pytest.approx(25.0)
    assert k.rho == pytest.approx(0.01)


def test_camber_by_hand():
    g = 0.1
    q = qaxis((1, 0, 0), g)                   # spin axis a = (0, cos g, sin g)
    spin = 40.0
    k = hub_kinematics_one((0, 0, 0.3), q, (5.0, 0, 0), (0, spin, 0), 0.0, R0)
    assert k.gamma == pytest.approx(g)        # right-hand about x_W: spec §1.1
    assert k.Rl == pytest.approx(0.3 / math.cos(g))
    assert k.contact == pytest.approx((0.0, 0.3 * math.tan(g), 0.0))
    assert k.omega == pytest.approx(spin)     # pure spin about the axle ...
    assert k.yaw_rate == pytest.approx(0.0, abs=1e-12)   # ... is no yaw of the wheel plane
    assert k.gamma_rate == pytest.approx(0.0, abs=1e-12)
    # a pure yaw r about the road normal, in body axes (0, r sin g, r cos g)
    r = 0.7
    k = hub_kinematics_one((0, 0, 0.3), q, (5.0, 0, 0),
                           (0, r * math.sin(g), r * math.cos(g)), 0.0, R0)
    assert k.omega == pytest.approx(0.0, abs=1e-12)
    assert k.yaw_rate == pytest.approx(r)


def test_negative_camber_and_side_slip_by_hand():
    # camber -0.05 rad, centre velocity with a lateral part in body axes (x_W = body x here)
    g = -0.05
    k = hub_kinematics_one((3, -1, 0.29), qaxis((1, 0, 0), g), (20.0, 1.0, 0.0),
                           (0, 60.0, 0), 0.0, R0)
    assert k.gamma == pytest.approx(g)
    # v in F = (20, cos g, sin g); y_W = (0, 1, 0)
    assert (k.Vx, k.Vy) == pytest.approx((20.0, math.cos(g)))
    # rho_dot = -(v·n)/cos g with v·n = sin g (no camber rate)
    assert k.rho_dot == pytest.approx(-math.sin(g) / math.cos(g))


def test_rho_dot_matches_finite_difference_of_rl():
    g, gdot, vz = 0.08, 1.5, -0.2
    q = qaxis((1, 0, 0), g)
    k = hub_kinematics_one((0, 0, 0.3), q, (0, vz * math.sin(g), vz * math.cos(g)),
                           (gdot, 0, 0), 0.0, R0)
    dt = 1e-6
    rl = lambda z, gg: z / math.cos(gg)     # noqa: E731  Rl·cos γ = z (by hand)
    expected = -(rl(0.3 + vz * dt, g + gdot * dt) - rl(0.3 - vz * dt, g - gdot * dt)) / (2 * dt)
    assert k.gamma_rate == pytest.approx(gdot)
    assert k.rho_dot == pytest.approx(expected, rel=1e-6)


def test_wrench_reduction_by_hand():
    k = hub_kinematics_one((0, 0, 0.3), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0.0, R0)
    F, M = road_wrench_one(k.axes, k.contact, (0, 0, 0.3), (100, 200, 3000), (10, 20, 30))
    assert F == pytest.approx((100, 200, 3000))
    # (C - P) = (0, 0, -0.3): r × F = (0.3·200, -0.3·100, 0)
    assert M == pytest.approx((70, -10, 30))
    k = hub_kinematics_one((0, 0, 0.3), qaxis((0, 0, 1), math.pi / 2), (0, 0, 0), (0, 0, 0),
                           0.0, R0)
    F, M = road_wrench_one(k.axes, k.contact, (0, 0, 0.3), (100, 200, 3000), (10, 20, 30))
    assert F == pytest.approx((-200, 100, 3000))
    assert M == pytest.approx((10, 70, 30))


def test_braking_force_spins_wheel_up():
    # Fx < 0 at the contact point below the centre accelerates the forward spin (+y)
    k = hub_kinematics_one((0, 0, 0.3), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0.0, R0)
    _, M = road_wrench_one(k.axes, k.contact, (0, 0, 0.3), (-1000, 0, 3000), (0, 0, 0))
    assert M[1] == pytest.approx(300.0)


def _pose_set():
    rng = np.random.default_rng(3)
    rows = []
    for _ in range(12):
        q = qmul(qaxis((0, 0, 1), rng.uniform(-3, 3)),
                 qmul(qaxis((1, 0, 0), rng.uniform(-0.2, 0.2)),
                      qaxis((0, 1, 0), rng.uniform(-3, 3))))
        rows.append(((rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0.25, 0.33)), q,
                     tuple(rng.uniform(-10, 10, 3)), tuple(rng.uniform(-40, 40, 3))))
    return rows


@pytest.mark.parametrize('psi', [0.3, -2.0, math.pi])
def test_invariant_under_rotation_about_normal(psi):
    qz = qaxis((0, 0, 1), psi)
    for p, q, v, w in _pose_set():
        a = hub_kinematics_one(p, q, v, w, 0.0, R0)
        b = hub_kinematics_one(rot_z(p, psi), qmul(qz, q), v, w, 0.0, R0)
        for name in ('gamma', 'gamma_rate', 'Rl', 'rho', 'rho_dot', 'Vx', 'Vy', 'omega',
                     'yaw_rate'):
            assert getattr(b, name) == pytest.approx(getattr(a, name), abs=1e-9), name
        assert b.contact == pytest.approx(rot_z(a.contact, psi), abs=1e-12)
        Fa, Ma = road_wrench_one(a.axes, a.contact, p, (1e3, -2e3, 4e3), (50, -60, 70))
        Fb, Mb = road_wrench_one(b.axes, b.contact, rot_z(p, psi), (1e3, -2e3, 4e3),
                                 (50, -60, 70))
        assert Fb == pytest.approx(rot_z(Fa, psi), abs=1e-8)
        assert Mb == pytest.approx(rot_z(Ma, psi), abs=1e-8)


@pytest.mark.parametrize('theta', [0.5, 2.0, -2.9])
def test_invariant_under_spin_angle(theta):
    qy = qaxis((0, 1, 0), theta)
    for p, q, v, w in _pose_set():
        a = hub_kinematics_one(p, q, v, w, 0.0, R0)
        # the same physical body turned by theta about its axle: body-axes twist changes
        b = hub_kinematics_one(p, qmul(q, qy), rot_y_t(v, theta), rot_y_t(w, theta), 0.0, R0)
        for name in ('gamma', 'gamma_rate', 'Rl', 'rho', 'rho_dot', 'Vx', 'Vy', 'omega',
                     'yaw_rate'):
            assert getattr(b, name) == pytest.approx(getattr(a, name), abs=1e-9), name
        assert np.allclose(b.axes, a.axes, atol=1e-12)
        assert b.contact == pytest.approx(a.contact, abs=1e-12)


def test_vector_path_equals_float_path():
    rows = _pose_set()
    rows.append(((0, 0, float('nan')), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0)))
    rows.append(((0, 0, 5.0), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0)))           # lifted
    rows.append(((0, 0, 0.3), (0, 0, 0, 0), (0, 0, 0), (0, 0, 0)))           # rejected
    P, Q, V, W = (np.array([r[i] for r in rows]) for i in range(4))
    kv = hub_kinematics(P, Q, V, W, 0.0, R0)
    for i, r in enumerate(rows):
        k1 = hub_kinematics_one(*r, 0.0, R0)
        assert bool(kv.valid[i]) == k1.valid
        assert bool(kv.lifted[i]) == k1.lifted
        for name in ('gamma', 'Rl', 'rho', 'rho_dot', 'Vx', 'Vy', 'omega', 'yaw_rate'):
            assert getattr(kv, name)[i] == pytest.approx(getattr(k1, name), abs=1e-12)
        assert np.allclose(kv.contact[i], k1.contact)
        assert np.allclose(kv.axes[i], k1.axes)
    fw, mw = np.tile((1e3, 2e3, 3e3), (len(rows), 1)), np.tile((4, 5, 6), (len(rows), 1))
    F, M = road_wrench(kv.axes, kv.contact, P, fw, mw)
    F1, M1 = road_wrench_one(kv.axes[0].tolist(), kv.contact[0], P[0], fw[0], mw[0])
    assert np.allclose(F[0], F1)
    assert np.allclose(M[0], M1)


# -- edges: the documented behaviour ----------------------------------------------------------

def test_lifted_and_far_heights():
    for z in (0.32, 0.5, 1e9, 1e300):
        k = hub_kinematics_one((0, 0, z), (0, 0, 0, 1), (3, 0, 0), (0, 10, 0), 0.0, R0)
        assert k.valid
        assert k.lifted
        assert (k.rho, k.rho_dot, k.Rl) == (0.0, 0.0, R0)
        assert k.Vx == pytest.approx(3.0)
        assert k.omega == pytest.approx(10.0)
    k = hub_kinematics_one((0, 0, 1e9 + 0.3), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 1e9, R0)
    assert not k.lifted
    assert k.rho == pytest.approx(0.02, abs=1e-6)


def test_centre_below_road_clamped():
    k = hub_kinematics_one((0, 0, -0.5), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0.0, R0)
    assert k.valid
    assert not k.lifted
    assert (k.Rl, k.rho) == (0.0, R0)


def test_wheel_lying_flat_is_lifted():
    k = hub_kinematics_one((0, 0, 0.1), qaxis((1, 0, 0), math.pi / 2), (1, 0, 0), (0, 0, 0),
                           0.0, R0)
    assert k.valid
    assert k.lifted
    assert k.rho == 0.0


@pytest.mark.parametrize('scale', [1.0 + 0.9 * QUAT_TOL, 1.0 - 0.9 * QUAT_TOL])
def test_near_unit_quaternion_normalised(scale):
    q = tuple(scale * x for x in qaxis((0, 0, 1), 0.4))
    a = hub_kinematics_one((0, 0, 0.3), q, (5, 0.2, 0), (0, 20, 0), 0.0, R0)
    b = hub_kinematics_one((0, 0, 0.3), qaxis((0, 0, 1), 0.4), (5, 0.2, 0), (0, 20, 0), 0.0,
                           R0)
    assert a.valid
    assert a._replace(contact=0, axes=0) == pytest.approx(b._replace(contact=0, axes=0))


@pytest.mark.parametrize('bad', [
    dict(q=(0, 0, 0, 0)), dict(q=(0, 0, 0, 2.0)), dict(q=(0, 0, float('nan'), 1)),
    dict(p=(0, float('inf'), 0.3)), dict(v=(float('nan'), 0, 0)), dict(w=(0, 0, float('inf'))),
    dict(h=float('nan')), dict(R0=0.0), dict(R0=-1.0),
    dict(v=(1.5e308, 1.5e308, 0), q=qaxis((0, 0, 1), math.pi / 4)),        # overflows
])
def test_rejected_inputs(bad):
    args = dict(p=(0, 0, 0.3), q=(0, 0, 0, 1), v=(1, 0, 0), w=(0, 1, 0), h=0.0, R0=R0)
    args.update(bad)
    k = hub_kinematics_one(args['p'], args['q'], args['v'], args['w'], args['h'], args['R0'])
    assert not k.valid
    assert k.lifted
    assert all(math.isfinite(x) for x in k[2:11])
    kv = hub_kinematics([args['p']], [args['q']], [args['v']], [args['w']], args['h'],
                        args['R0'])
    assert not kv.valid[0]
    assert kv.lifted[0]
    assert all(np.isfinite(x).all() for x in kv[2:])


def test_garbage_types_rejected_not_raised():
    k = hub_kinematics_one(('a', 0, 0), (0, 0, 0, 1), (0, 0, 0), (0, 0, 0), 0.0, R0)
    assert not k.valid


def test_readme_worked_example_geometry():
    # README "Wiring a simulator": heading 30°, camber 2°, centre (2, 1, 0.325), 20 m/s with
    # 2° side slip, 60 rad/s spin; the body twist as the README lists it (rounded there)
    psi, g, beta = math.radians(30.0), math.radians(2.0), math.radians(2.0)
    q = qmul(qaxis((0, 0, 1), psi), qaxis((1, 0, 0), g))
    assert q == pytest.approx((0.01686, 0.00452, 0.25878, 0.96578), abs=5e-6)
    lin = (20 * math.cos(beta), 20 * math.sin(beta) * math.cos(g),
           -20 * math.sin(beta) * math.sin(g))                       # Rx(g)^T (Vx, Vy, 0)
    assert lin == pytest.approx((19.9878, 0.6976, -0.0244), abs=5e-5)
    k = hub_kinematics_one((2.0, 1.0, 0.325), q, lin, (0, 60.0, 0), 0.0, 0.344)
    assert k.Rl == pytest.approx(0.325 / math.cos(g))
    assert k.Rl == pytest.approx(0.325198, abs=5e-7)
    assert k.rho == pytest.approx(0.018802, abs=5e-7)
    # C = P + Rl·u, u = Rz(psi)·(0, sin g, -cos g)
    u = (-math.sin(psi) * math.sin(g), math.cos(psi) * math.sin(g), -math.cos(g))
    assert k.contact == pytest.approx(tuple(p + k.Rl * c for p, c in
                                            zip((2.0, 1.0, 0.325), u, strict=True)), abs=1e-12)
    assert k.contact == pytest.approx((1.99433, 1.00983, 0.0), abs=5e-6)
    assert (k.Vx, k.Vy, k.omega) == pytest.approx((19.9878, 0.6980, 60.0), abs=5e-5)
    assert k.yaw_rate == pytest.approx(0.0, abs=1e-12)
    F, M = road_wrench_one(k.axes, k.contact, (2.0, 1.0, 0.325), (221.6, -2394.2, 3948.4),
                           (0.0, -13.58, 38.02))
    assert F == pytest.approx((1389.0, -1962.6, 3948.4), abs=0.1)
    assert M == pytest.approx((-592.3, -440.8, 35.5), abs=0.1)
