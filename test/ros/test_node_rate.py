"""One wrench per wheel per step at the configured rate; QoS; frames; the slip layout."""

import gc
import time

import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data

WINDOW_S = 3.0


@pytest.fixture(autouse=True)
def _no_gc_pauses():
    """Keep full garbage collections of the long test process out of the timed windows.

    Late in the suite a gen-2 collection can stall the process for tens of ms, longer than
    the node's MAX_BURST of steps, and the node then publishes only the last wrench of the
    burst (by design); the rate tests measure the node, not the test process's heap.
    """
    gc.collect()
    gc.freeze()
    gc.disable()
    yield
    gc.enable()
    gc.unfreeze()


def stamps(probe, w):
    with probe._lock:
        return np.array([s for _, s, _, _ in probe.wrenches[w]], dtype=np.int64)


def test_rate_per_wheel_with_integer_literal(make_tire, wait_until):
    # rate_hz given as an INTEGER (what `-p rate_hz:=500` sends): accepted as 500.0 Hz
    node, probe = make_tire(wheels=('a', 'b'), rate_hz=500, transient_model='steady_state')
    assert node.get_parameter('rate_hz').value == 500
    assert node.config.rate_hz == 500.0
    assert wait_until(lambda: probe.count('a') > 50 and probe.count('b') > 50, 5.0)
    t0 = node.get_clock().now().nanoseconds
    steps0 = node.stats['steps']
    time.sleep(WINDOW_S + 0.3)
    steps1, t1 = node.stats['steps'], node.get_clock().now().nanoseconds
    lo, hi = t0 + 100_000_000, t0 + 100_000_000 + int(WINDOW_S * 1e9)
    for w in ('a', 'b'):
        s = stamps(probe, w)
        n = int(np.count_nonzero((s >= lo) & (s < hi)))
        assert abs(n / WINDOW_S - 500.0) <= 0.02 * 500.0, f'{w}: {n / WINDOW_S:.1f} Hz'
        assert np.all(np.diff(s) > 0), 'stamps must increase'
    # the same steps for every wheel: one wrench per wheel per step
    sa, sb = stamps(probe, 'a'), stamps(probe, 'b')
    common = np.intersect1d(sa, sb)
    window = common[(common >= lo) & (common < hi)]
    assert window.size >= 0.98 * 500 * WINDOW_S
    # model steps follow the clock exactly (sub-steps catch up on late ticks)
    assert (steps1 - steps0) == pytest.approx((t1 - t0) * 1e-9 * 500.0, abs=3)


def test_default_rate_1khz(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',))
    assert node.config.rate_hz == 1000.0
    assert node.config.transient_model == 'contact_mass'
    assert wait_until(lambda: probe.count('fl') > 100, 5.0)
    t0 = node.get_clock().now().nanoseconds
    time.sleep(2.2)
    s = stamps(probe, 'fl')
    n = np.count_nonzero((s >= t0 + 100_000_000) & (s < t0 + 2_100_000_000))
    assert abs(n / 2.0 - 1000.0) <= 20.0, f'{n / 2.0:.1f} Hz'


@pytest.mark.parametrize('kind', ['reliable', 'sensor_data'])
def test_inputs_from_either_publisher_qos(make_tire, wait_until, kind):
    qos = qos_profile_sensor_data if kind == 'sensor_data' else None
    node, probe = make_tire(wheels=('fl',), probe_qos=qos, transient_model='steady_state',
                            rate_hz=200.0)
    # a best-effort (sensor data) reader of the output matches the reliable writer too
    got = []
    from geometry_msgs.msg import WrenchStamped
    probe.create_subscription(WrenchStamped, 'fl/wrench', got.append, qos_profile_sensor_data)

    def fed():
        probe.feed('fl', Vx=10.0, omega=10.0 / 0.3, Fz=3000.0)
        last = probe.last('fl')
        return last is not None and last[2] == 3000.0
    assert wait_until(fed, 10.0, interval_s=0.02), 'inputs not received'
    assert wait_until(lambda: len(got) > 10, 5.0)
    assert node.stats['rejected'] == 0


def test_frames_slip_and_zero_until_inputs(make_tire, wait_until):
    _node, probe = make_tire(wheels=('fl', 'rr'), rr__frame_id='base_rr', rate_hz=200.0,
                            slip_decimation=1)
    assert wait_until(lambda: probe.count('fl') > 5 and probe.count('rr') > 5, 5.0)
    with probe._lock:
        fl = list(probe.wrenches['fl'])
        rr = list(probe.wrenches['rr'])
        slip = list(probe.slips['fl'])
    assert {f for *_, f in fl} == {'fl_contact'}
    assert {f for *_, f in rr} == {'base_rr'}
    # no inputs yet: a zero wrench and zero slips, published at the rate anyway
    assert all(v == (0.0,) * 6 for _, _, v, _ in fl)
    assert wait_until(lambda: len(probe.slips['fl']) > 2, 5.0)
    with probe._lock:
        slip = list(probe.slips['fl'])
    assert slip[-1][2] == 'kappa,alpha,phit,kappa_t,alpha_t,Re,Rl'
    assert slip[-1][1] == (0.0,) * 7
