"""Hub input (W/odom): the node does the contact geometry; per-wheel side; diagnostics.

Expected values are worked by hand here (rotations about z and x, Rl = h/cos γ, r × F);
the node's road input, fed with those hand-computed inputs, is the reference for the tyre
forces.  Launch-free, as every test under test/ros.
"""

import math
from pathlib import Path
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
import pytest

from pac2002_ros.model.vertical import VerticalModel

TIR_DIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
R0 = 0.344    # UNLOADED_RADIUS of the packaged tire (asserted below)


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def qaxis(axis, angle):
    s = math.sin(angle / 2.0)
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2.0))


def rz(psi):
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rx(g):
    c, s = math.cos(g), math.sin(g)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def ry(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


class Pose:
    """A wheel posed by hand: heading psi, camber g, centre height z, velocities.

    Body rotation R = Rz(psi)·Rx(g)·Ry(theta) (theta: spin angle of a rotating wheel link).
    The centre moves at speed V with side slip beta relative to the heading; the wheel spins
    at Omega about its axle and the wheel plane yaws at r about the road normal.
    """

    def __init__(self, psi=0.0, g=0.0, z=0.3, V=12.0, beta=0.0, Omega=40.0, r=0.0,
                 theta=0.0, xy=(0.0, 0.0)):
        self.psi, self.g, self.z, self.V, self.beta = psi, g, z, V, beta
        self.Omega, self.r, self.theta, self.xy = Omega, r, theta, xy
        self.R = rz(psi) @ rx(g) @ ry(theta)
        self.q = qmul(qmul(qaxis((0, 0, 1), psi), qaxis((1, 0, 0), g)),
                      qaxis((0, 1, 0), theta))
        v_f = rz(psi) @ np.array([V * math.cos(beta), V * math.sin(beta), 0.0])
        axle = rz(psi) @ rx(g) @ np.array([0.0, 1.0, 0.0])
        w_f = np.array([0.0, 0.0, r]) + Omega * axle
        self.lin = self.R.T @ v_f      # body axes (nav_msgs twist convention)
        self.ang = self.R.T @ w_f
        self.pos = np.array([xy[0], xy[1], z])

    # the road inputs worked by hand
    @property
    def road(self):
        return dict(Vx=self.V * math.cos(self.beta), Vy=self.V * math.sin(self.beta),
                    omega=self.Omega, yaw_rate=self.r, gamma=self.g,
                    rho=R0 - self.z / math.cos(self.g))

    def to_fixed(self, w):
        """Contact-axes wrench at C -> road-on-wheel wrench at the centre, fixed frame."""
        A = rz(self.psi)
        F = A @ np.array(w[:3])
        Rl = self.z / math.cos(self.g)
        r = A @ np.array([0.0, Rl * math.sin(self.g), -Rl * math.cos(self.g)])   # C - P
        M = A @ np.array(w[3:6]) + np.cross(r, F)
        return np.concatenate([F, M])


class OdomFeeder:
    """Publishes W/odom for hub wheels; records /diagnostics."""

    def __init__(self, probe, wheels):
        self.pubs = {w: probe.create_publisher(Odometry, f'{w}/odom', 10) for w in wheels}
        self.diag: list[DiagnosticArray] = []
        self._lock = threading.Lock()
        self.sub = probe.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)

    def _on_diag(self, m):
        with self._lock:
            self.diag.append(m)

    def status(self, name):
        with self._lock:
            for m in reversed(self.diag):
                for s in m.status:
                    if s.name == name:
                        return s
        return None

    def send(self, w, pose=None, *, pos=None, q=None, lin=None, ang=None, frame='odom'):
        m = Odometry()
        m.header.frame_id = frame
        m.child_frame_id = f'{w}_wheel'
        p = pose.pos if pos is None else pos
        qq = pose.q if q is None else q
        li = pose.lin if lin is None else lin
        an = pose.ang if ang is None else ang
        pp, o = m.pose.pose.position, m.pose.pose.orientation
        pp.x, pp.y, pp.z = (float(x) for x in p)
        o.x, o.y, o.z, o.w = (float(x) for x in qq)
        t = m.twist.twist
        t.linear.x, t.linear.y, t.linear.z = (float(x) for x in li)
        t.angular.x, t.angular.y, t.angular.z = (float(x) for x in an)
        self.pubs[w].publish(m)


def settled(node, probe, wait_until, feeds, n_after=30, timeout_s=10.0):
    """Feed every wheel (callables) until each has a wrench computed after the feeds held."""
    def live():
        for f in feeds.values():
            f()
        return all(node._live[node.config.wheels.index(w)] for w in feeds)
    assert wait_until(live, timeout_s), 'inputs not received'
    t_ns = node.get_clock().now().nanoseconds + n_after * node._period_ns

    def done():
        for f in feeds.values():
            f()
        return all(probe.after(w, t_ns) is not None for w in feeds)
    assert wait_until(done, timeout_s)
    return {w: np.array(probe.after(w, t_ns)) for w in feeds}


@pytest.fixture
def hub_tire(spinner, ros_context, model_factory, make_probe, wait_until):
    """``hub_tire(wheels, **params)`` -> (TireNode, Probe, OdomFeeder), all spinning."""
    from rclpy.parameter import Parameter

    from pac2002_ros.node import TireNode

    def make(wheels, **params):
        overrides = [Parameter('wheels', value=list(wheels))]
        overrides += [Parameter(k.replace('__', '.'), value=v) for k, v in params.items()]
        node = spinner.add(TireNode(context=ros_context, parameter_overrides=overrides,
                                    model_factory=model_factory))
        probe = make_probe(wheels)
        feeder = OdomFeeder(probe, wheels)
        hub = set(w for w in wheels if params.get(f'{w}__input') == 'hub')

        def matched():
            pubs = [feeder.pubs[w] if w in hub else probe.twist[w] for w in wheels]
            return all(p.get_subscription_count() > 0 for p in pubs) and all(
                s.get_publisher_count() > 0 for s in probe.wrench_subs)
        assert wait_until(matched, 10.0), 'discovery did not match the probe and the node'
        return node, probe, feeder
    return make


def test_packaged_radius(tire_params):
    assert tire_params.UNLOADED_RADIUS == pytest.approx(R0)


def test_hub_equals_road_input_with_hand_computed_inputs(hub_tire, wait_until, tire_params):
    pose = Pose(psi=0.6, g=0.03, z=0.331, V=12.0, beta=0.05, Omega=1.01 * 12.0 / 0.335,
                r=0.1, xy=(3.0, -2.0))
    node, probe, feeder = hub_tire(('hub', 'road'), transient_model='steady_state',
                                   rate_hz=200.0, hub__input='hub', road__vertical='deflection')
    road = pose.road
    got = settled(node, probe, wait_until, {
        'hub': lambda: feeder.send('hub', pose),
        'road': lambda: probe.feed('road', **road)})
    ref = got['road']
    assert ref[2] > 1000.0
    assert ref[1] < 0.0                             # alpha > 0: Fy < 0 (ISO-W)
    Fz_hand = VerticalModel(tire_params, 'mfeval').force(road['rho'], 0.0, road['gamma'],
                                                         road['omega'], ref[0], ref[1])
    assert ref[2] == pytest.approx(Fz_hand, rel=1e-9)
    expected = pose.to_fixed(ref)
    scale = np.array([1, 1, 1, R0, R0, R0]) * ref[2]
    assert np.all(np.abs(got['hub'] - expected) <= 1e-8 * scale), (got['hub'], expected)
    with probe._lock:
        assert probe.wrenches['hub'][-1][3] == 'odom'   # header.frame_id = the odom's


def test_invariance_scene_rotation_spin_angle_and_mirror(hub_tire, wait_until):
    base = dict(g=0.04, z=0.330, V=10.0, beta=0.06, Omega=1.02 * 10.0 / 0.335, r=0.2)
    psi0 = 1.1
    a = Pose(psi=0.0, xy=(1.0, 0.8), **base)
    b = Pose(psi=psi0, xy=tuple(rz(psi0)[:2, :2] @ np.array([1.0, 0.8])), **base)
    c = Pose(psi=0.0, xy=(1.0, 0.8), theta=2.3, **base)           # rotating wheel link
    # the mirror image of `a` about the vehicle's x-z plane, spin axis still to the left
    m_pos = a.pos * np.array([1, -1, 1])
    m_q = (-a.q[0], a.q[1], -a.q[2], a.q[3])
    m_lin = a.lin * np.array([1, -1, 1])
    m_ang = a.ang * np.array([-1, 1, -1])
    wheels = ('a', 'b', 'c', 'm', 'n')
    params = {f'{w}__input': 'hub' for w in wheels}
    params.update(a__side='left', m__side='right', n__side='left')
    node, probe, feeder = hub_tire(wheels, transient_model='steady_state', rate_hz=200.0,
                                   **params)
    assert node.config.mirror == (False, False, False, True, False)
    got = settled(node, probe, wait_until, {
        'a': lambda: feeder.send('a', a), 'b': lambda: feeder.send('b', b),
        'c': lambda: feeder.send('c', c),
        'm': lambda: feeder.send('m', pos=m_pos, q=m_q, lin=m_lin, ang=m_ang),
        'n': lambda: feeder.send('n', pos=m_pos, q=m_q, lin=m_lin, ang=m_ang)})
    wa = got['a']
    scale = np.array([1, 1, 1, R0, R0, R0]) * wa[2]
    R = rz(psi0)
    rot = np.concatenate([R @ wa[:3], R @ wa[3:]])
    assert np.all(np.abs(got['b'] - rot) <= 1e-8 * scale), (got['b'], rot)
    assert np.all(np.abs(got['c'] - wa) <= 1e-8 * scale), (got['c'], wa)
    mirror = wa * np.array([1, -1, 1, -1, 1, -1])            # Fy, Mx, Mz change sign
    assert np.all(np.abs(got['m'] - mirror) <= 1e-8 * scale), (got['m'], mirror)
    # without W.side = right the tire's asymmetry shows: not the mirror image
    assert np.max(np.abs(got['n'] - mirror) / scale) > 1e-4


def test_lifted_stale_nan_and_quaternions(hub_tire, wait_until):
    pose = Pose(g=0.02, z=0.332, V=8.0, beta=0.04, Omega=8.0 / 0.335)
    node, probe, feeder = hub_tire(('w',), transient_model='steady_state', rate_hz=200.0,
                                   w__input='hub', input_timeout=0.3)
    live = settled(node, probe, wait_until, {'w': lambda: feeder.send('w', pose)})['w']
    assert live[2] > 500.0
    rejected = node.stats['rejected']
    # NaN position, zero / far-from-unit quaternion: rejected, the last good pose is held
    for bad in (dict(pos=(0.0, math.nan, 0.332)), dict(q=(0.0, 0.0, 0.0, 0.0)),
                dict(q=tuple(2.0 * x for x in pose.q)), dict(lin=(math.inf, 0.0, 0.0))):
        n0 = node.stats['rejected']
        assert wait_until(lambda b=bad, n0=n0: (feeder.send('w', pose, **b),
                                                node.stats['rejected'] > n0)[1], 5.0)
    assert node.stats['rejected'] >= rejected + 4
    assert node._inputs.Vx[0] == pytest.approx(8.0 * math.cos(0.04))   # held
    # a slightly non-unit quaternion is normalised: the same wrench
    near = tuple(1.01 * x for x in pose.q)
    got = settled(node, probe, wait_until, {'w': lambda: feeder.send('w', pose, q=near)})['w']
    assert np.allclose(got, live, rtol=1e-6, atol=1e-6)
    # lifted (centre above R0, also very far above): zero wrench, states reset, no rejection
    for z in (0.5, 1e9):
        up = Pose(g=0.02, z=z, V=8.0, beta=0.04, Omega=8.0 / 0.335)
        n0 = node.stats['rejected']
        got = settled(node, probe, wait_until, {'w': lambda u=up: feeder.send('w', u)})['w']
        assert np.all(got == 0.0)
        assert node.stats['rejected'] == n0
    # stale: no more odom -> zero wrench after input_timeout
    settled(node, probe, wait_until, {'w': lambda: feeder.send('w', pose)})
    assert wait_until(lambda: not node._live[0], 5.0)
    t_ns = node.get_clock().now().nanoseconds
    assert wait_until(lambda: probe.after('w', t_ns) is not None, 5.0)
    assert np.all(np.array(probe.after('w', t_ns)) == 0.0)


def test_diagnostics_follow_the_wheels(hub_tire, wait_until):
    pose = Pose(z=0.332, V=8.0, Omega=8.0 / 0.335)
    _node, probe, feeder = hub_tire(('h', 'r'), transient_model='steady_state', rate_hz=100.0,
                                   h__input='hub', input_timeout=0.4, h__side='right')

    def level(w, state):
        s = feeder.status(f'tire_node: {w}')
        return s is not None and dict((k.key, k.value) for k in s.values)['state'] == state

    assert wait_until(lambda: level('h', 'missing') and level('r', 'missing'), 5.0)
    s = feeder.status('tire_node: h')
    assert s.level == b'\x01'
    vals = {k.key: k.value for k in s.values}
    assert vals['side'] == 'right, mirrored'
    assert vals['input'] == 'hub'
    node_status = feeder.status('tire_node')
    assert node_status is not None
    assert {'achieved step rate [Hz]', 'late ticks', 'catch-up clamps',
            'step time p99 [ms]'} <= {k.key for k in node_status.values}

    def feed_live():
        feeder.send('h', pose)
        probe.feed('r', Vx=8.0, omega=8.0 / 0.335, Fz=3000.0)
        return level('h', 'live') and level('r', 'live')
    assert wait_until(feed_live, 8.0, 0.02)
    assert feeder.status('tire_node: h').level == b'\x00'

    def feed_some_bad():
        feed_live()
        feeder.send('h', pose, pos=(0.0, math.nan, 0.332))
        return level('h', 'rejected')
    assert wait_until(feed_some_bad, 8.0, 0.02)
    assert feeder.status('tire_node: h').level == b'\x01'
    assert level('r', 'live')
    up = Pose(z=0.6, V=8.0, Omega=8.0 / 0.335)

    def feed_lifted():
        feeder.send('h', up)
        probe.feed('r', Vx=8.0, omega=8.0 / 0.335, Fz=3000.0)
        return level('h', 'lifted')
    assert wait_until(feed_lifted, 8.0, 0.02)
    assert feeder.status('tire_node: h').level == b'\x01'
    with feeder._lock:
        feeder.diag.clear()
    time.sleep(0.5)   # inputs stop: stale
    assert wait_until(lambda: level('h', 'stale') and level('r', 'stale'), 5.0)


def test_per_wheel_tire_side_and_input_parameters(hub_tire, tire_params, wait_until):
    from rclpy.parameter import Parameter

    hmmwv = str(TIR_DIR / 'HMMWV_Pac02Tire.tir')
    node, probe, _ = hub_tire(('fl', 'fr'), fl__input='hub', fr__side='right',
                              fr__tir_file=hmmwv)
    cfg = node.config
    assert cfg.input == ('hub', 'road')
    assert cfg.mirror == (False, True)
    assert cfg.wheel_tires[0] is cfg.tire
    assert cfg.wheel_tires[1].UNLOADED_RADIUS != tire_params.UNLOADED_RADIUS
    assert cfg.wheel_params[1].FNOMIN == cfg.wheel_tires[1].FNOMIN
    model = node.model
    # a bad value anywhere rejects the whole batch, naming the parameter
    for bad, culprit in ((dict(fl__side='middle'), 'fl.side'),
                         (dict(fl__tir_file='/no/such.tir', fr__side='left'), 'fl.tir_file'),
                         (dict(fl__input='road'), 'fl.input'),
                         (dict(road_height=math.nan), 'road_height'),
                         (dict(road_height=1e7), 'road_height')):
        res = node.set_parameters_atomically(
            [Parameter(k.replace('__', '.'), value=v) for k, v in bad.items()])
        assert not res.successful, bad
        assert culprit in res.reason, res.reason
        assert node.config is cfg
    # accepted: the side flips, the right wheel goes back to the node's tire; new model
    res = probe.set_params(fl__side='right', fr__tir_file='', road_height=0.5)
    assert all(r.successful for r in res), [r.reason for r in res]
    # a new model is built off the executor thread, then swapped in whole
    assert wait_until(lambda: not node.rebuilding and node.config.mirror[0], 10.0)
    new = node.config
    assert new.mirror == (True, True)          # both right, both tires LEFT
    assert new.wheel_tires[1] is new.tire
    assert new.road_height == 0.5
    assert node.model is not model
    # mu alone keeps the model (states kept)
    model = node.model
    assert all(r.successful for r in probe.set_params(fr__mu=0.7))
    assert node.model is model
    assert node.config.wheel_params[1].LMUY == pytest.approx(0.7 * tire_params.LMUY)


def test_public_names():
    from pac2002_ros import node, ros_params

    assert node.TOPIC_ODOM == 'odom'
    assert node.TOPIC_DIAGNOSTICS == '/diagnostics'
    assert ros_params.INPUT_MODES == ('road', 'hub')
    assert ros_params.SIDES == ('', 'left', 'right')
    assert {'input', 'tir_file', 'side'} <= {s.name for s in ros_params.WHEEL_SPECS}
    assert 'road_height' in {s.name for s in ros_params.GLOBAL_SPECS}


def test_unreadable_odom_is_rejected_not_fatal(hub_tire, wait_until):
    node, probe, feeder = hub_tire(('w',), transient_model='steady_state', rate_hz=100.0,
                                   w__input='hub')
    pub = feeder.pubs['w']
    for junk in (b'\x00\x01\x00\x00' + b'\x07' * 9, b'\x00\x01\x00\x00', b'\x00\x01'):
        n0 = node.stats['rejected']
        assert wait_until(lambda j=junk, n0=n0: (pub.publish(j),
                                                 node.stats['rejected'] > n0)[1], 5.0)
    assert node._wheel_rejected[0] >= 3
    pose = Pose(z=0.332, V=8.0, Omega=8.0 / 0.335)
    got = settled(node, probe, wait_until, {'w': lambda: feeder.send('w', pose)})['w']
    assert got[2] > 500.0


def test_unreadable_wheel_tire_file_is_reverted(hub_tire, wait_until, tmp_path):
    node, probe, _ = hub_tire(('fl', 'fr'), transient_model='steady_state', rate_hz=200.0)
    bad = tmp_path / 'broken.tir'
    bad.write_text("[MODEL]\nPROPERTY_FILE_FORMAT = 'PAC2002'\n[DIMENSION]\nUNLOADED_RADIUS = x\n")
    cfg, model = node.config, node.model
    res = probe.set_params(fr__tir_file=str(bad))
    assert res[0].successful, res[0].reason          # the file exists: read off-thread
    assert wait_until(lambda: not node.rebuilding, 10.0)
    assert wait_until(lambda: node.get_parameter('fr.tir_file').value == '', 5.0)
    assert node.config.wheel_tires == cfg.wheel_tires
    assert node.model is model
