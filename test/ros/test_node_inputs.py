"""Missing, stale, NaN/Inf and out-of-range inputs behave as README "ROS 2 node" documents."""

import math
import time

import numpy as np
import pytest

from pac2002_ros import ros_io

VX, FZ = 12.0, 3500.0
ZERO = (0.0,) * 6


def all_finite(probe, w):
    with probe._lock:
        return all(all(map(math.isfinite, v)) for _, _, v, _ in probe.wrenches[w])


def test_missing_load_gives_zero_wrench(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='stretched_string', rate_hz=200.0)
    # twist only, no load ever received: a zero wrench after the twist arrived
    assert probe.fresh(node, 'fl', n_after=10, Vx=VX, Vy=0.5, omega=40.0) == ZERO
    got = probe.fresh(node, 'fl', n_after=3, Vx=VX, Vy=0.5, omega=40.0, Fz=FZ)
    assert got[2] == FZ
    assert got[1] < 0.0


def test_nan_and_inf_inputs_keep_last_good_values(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    good = probe.fresh(node, 'fl', Vx=VX, Vy=0.5, omega=40.0, Fz=FZ, gamma=0.01)
    for bad in (dict(Vx=math.nan, Vy=0.5, omega=40.0, Fz=FZ),
                dict(Vx=VX, Vy=math.inf, omega=40.0, Fz=math.nan),
                dict(Vx=VX, Vy=0.5, omega=-math.inf, Fz=math.inf, gamma=math.nan),
                dict(Vx=5e3, Vy=0.5, omega=40.0, Fz=1e9, gamma=3.0)):    # out of range
        rejected = node.stats['rejected']
        probe.feed('fl', **bad)
        assert wait_until(lambda r=rejected: node.stats['rejected'] > r, 5.0)
        t_ns = node.get_clock().now().nanoseconds
        assert wait_until(lambda t=t_ns: probe.after('fl', t) is not None, 5.0)
        assert probe.after('fl', t_ns) == good   # zero-order hold of the last good message
    assert all_finite(probe, 'fl')


def test_negative_load_is_a_lifted_wheel(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='contact_mass', rate_hz=200.0)
    probe.fresh(node, 'fl', n_after=20, Vx=VX, Vy=0.5, omega=40.0, Fz=FZ)
    rejected = node.stats['rejected']
    lifted = probe.fresh(node, 'fl', n_after=2, Vx=VX, Vy=0.5, omega=40.0, Fz=-200.0)
    assert lifted == ZERO or np.allclose(lifted, 0.0, atol=1e-12)
    assert node.stats['rejected'] == rejected     # accepted (as 0 N), not an error


def test_stale_inputs_give_zero_then_recover(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl', 'fr'), transient_model='stretched_string',
                            rate_hz=200.0, input_timeout=0.2)
    feed = dict(Vx=VX, Vy=0.5, omega=40.0, Fz=FZ)
    start = probe.count('fr')

    def relaxed():
        probe.feed('fl', **feed)
        probe.feed('fr', **feed)
        return probe.count('fr') >= start + 100      # 0.5 s: steady values
    assert wait_until(relaxed, 5.0, interval_s=0.01)
    live = probe.last('fr')
    assert live != ZERO
    # fl keeps being fed, fr stops: after input_timeout fr publishes zeros, fl is unaffected
    t_stop = time.monotonic()

    def fr_zero():
        probe.feed('fl', **feed)
        return probe.last('fr') == ZERO
    assert wait_until(fr_zero, 3.0, interval_s=0.01)
    assert time.monotonic() - t_stop >= 0.15
    assert probe.last('fl') != ZERO
    # still published at the rate while stale
    n = probe.count('fr')
    assert wait_until(lambda: probe.count('fr') > n + 20, 3.0)
    # inputs resume: forces return (states restarted from zero, then relax again)
    back = probe.fresh(node, 'fr', n_after=100, **feed)
    np.testing.assert_allclose(back, live, rtol=1e-3, atol=1e-6)
    assert all_finite(probe, 'fl')
    assert all_finite(probe, 'fr')


def test_nonfinite_model_output_never_published(make_tire, wait_until, model_factory):
    # a model that returns NaN: the node's last guard publishes zeros and resets it
    class NaNModel:
        def __init__(self, inner):
            self.inner, self.resets = inner, 0

        def step(self, dt, wheel):
            out = self.inner.step(dt, wheel)
            return out._replace(Fy=np.full_like(out.Fy, math.nan))

        def set_params(self, i, p):
            self.inner.set_params(i, p)

        def reset(self, mask=None):
            self.resets += 1
            self.inner.reset(mask)

    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    node._model = NaNModel(node.model)
    got = probe.fresh(node, 'fl', n_after=10, Vx=VX, Vy=0.5, omega=40.0, Fz=FZ)
    assert got == ZERO
    assert all_finite(probe, 'fl')
    assert node.stats['nonfinite'] > 0
    assert node.model.resets > 0


def test_model_exception_does_not_stop_the_node(make_tire, wait_until):
    class Failing:
        def __init__(self, inner):
            self.inner, self.calls = inner, 0

        def step(self, dt, wheel):
            self.calls += 1
            if self.calls % 2:
                raise ValueError('boom')
            return self.inner.step(dt, wheel)

        def set_params(self, i, p):
            self.inner.set_params(i, p)

        def reset(self, mask=None):
            self.inner.reset(mask)

    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    node._model = Failing(node.model)
    probe.fresh(node, 'fl', n_after=10, Vx=VX, Vy=0.5, omega=40.0, Fz=FZ)
    assert node.stats['errors'] > 0
    assert all_finite(probe, 'fl')
    with probe._lock:
        values = [v for _, _, v, _ in probe.wrenches['fl']]
    assert ZERO in values
    assert any(v[2] == FZ for v in values)


def test_plausibility_limits_documented():
    # the numbers README "ROS 2 node" quotes
    assert (ros_io.MAX_SPEED, ros_io.MAX_SPIN, ros_io.MAX_YAW_RATE) == (1000.0, 1.0e4, 1.0e3)
    assert ros_io.MAX_LOAD == 1.0e7
    assert ros_io.MAX_CAMBER == 0.5 * math.pi


@pytest.mark.parametrize('model', ['stretched_string', 'contact_mass'])
def test_edge_kinematics_stay_finite(make_tire, wait_until, model):
    node, probe = make_tire(wheels=('fl',), transient_model=model, rate_hz=500.0,
                            turn_slip=True)
    for Vx, Vy, omega, yaw in ((0.0, 0.0, 0.0, 0.0), (0.0, 0.4, 0.0, 1.0), (-5.0, 0.2, -16.0, 0.0),
                               (30.0, 30.0, 0.0, 0.0), (0.01, 0.0, 80.0, -2.0)):
        got = probe.fresh(node, 'fl', n_after=25, Vx=Vx, Vy=Vy, omega=omega, yaw_rate=yaw,
                          Fz=FZ, gamma=0.05)
        assert all(map(math.isfinite, got)), (Vx, Vy, omega, got)
        assert got[2] == FZ
    assert all_finite(probe, 'fl')
    assert node.stats['nonfinite'] == 0
    assert node.stats['errors'] == 0
