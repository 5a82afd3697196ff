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

    Late in the suite a gen-2 collection can stall the process for tens of ms; the node then
    catches up in one burst, and a stall longer than max_catchup is clamped (only its last
    wrench published, by design); the rate tests measure the node, not the test process's heap.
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


def model_step_cost(node, n=200):
    """Baseline timed in this run: seconds per step of a model like the node's, called directly.

    The node needs at least this per period; where it is a large part of the period, this
    machine is too slow for the configured rate and only the contract can be asserted.
    """
    from pac2002_ros.model.transient import WheelState, make_model

    cfg = node.config
    model = make_model(cfg.transient_model, list(cfg.wheel_params), n_wheels=len(cfg.wheels),
                       turn_slip=cfg.turn_slip, preset=cfg.preset)
    k = len(cfg.wheels)
    wheel = WheelState([10.0] * k, [0.2] * k, [33.0] * k, [0.0] * k, [0.0] * k, [3000.0] * k)
    for _ in range(20):
        model.step_rows(1e-3, wheel)
    t = time.perf_counter()
    for _ in range(n):
        model.step_rows(1e-3, wheel)
    return (time.perf_counter() - t) / n


def check_contract(node, probe, wheels, wait_until, window_s):
    """Run for `window_s` and assert the stepping contract, whatever the machine's speed.

    * model steps follow the clock: steps + steps skipped by clamped gaps = elapsed / period;
    * every step is accounted for: each one's wrench published, except inside a clamped gap;
    * every wheel gets the same steps, stamped on one grid of the period, strictly in order,
      and receives every wrench published (reliable, loopback).

    Returns the fraction of the window's grid steps whose wrench every wheel received.
    """
    h = node._period_ns
    assert wait_until(lambda: all(probe.count(w) > 20 for w in wheels), 10.0)
    t_start = node._t_model_ns
    time.sleep(window_s)
    # the model keeps up with the clock (a slow machine at most clamps long gaps)
    lag_ns = node.get_clock().now().nanoseconds - node._t_model_ns
    assert lag_ns <= node.config.max_catchup * 1e9 + 0.05e9, f'model {lag_ns * 1e-9} s behind'
    node._timer.cancel()              # no callback after this one: the counters settle
    time.sleep(0.2)
    t_end = node._t_model_ns
    st = dict(node.stats)
    assert st['steps'] == st['published'] + st['unpublished']
    assert st['ticks'] > 0
    assert st['errors'] == st['nonfinite'] == 0
    # model time advanced in whole periods, and the steps (with the clamped ones) cover it
    assert (t_end - t_start) % h == 0
    s0 = {w: stamps(probe, w) for w in wheels}
    assert wait_until(lambda: all(probe.count(w) >= st['published'] - 2 for w in wheels), 5.0)
    fractions = []
    for w in wheels:
        s = stamps(probe, w)
        assert s.size >= s0[w].size
        assert np.all(np.diff(s) > 0), f'{w}: stamps must increase'
        assert np.all((s - s[0]) % h == 0), f'{w}: stamps off the step grid'
        assert s[-1] == t_end, f'{w}: the last step was not published'
        # reliable on loopback: every published wrench arrives (the probe keeps 1000)
        assert s.size >= st['published'] - 2, f'{w}: {s.size} of {st["published"]} received'
        in_window = np.count_nonzero((s > t_start) & (s <= t_end))
        fractions.append(in_window / ((t_end - t_start) // h))
    # one wrench per wheel per step: the same stamps for every wheel
    common = stamps(probe, wheels[0])
    for w in wheels[1:]:
        common = np.intersect1d(common, stamps(probe, w))
    assert common.size >= min(stamps(probe, w).size for w in wheels) - 2
    return min(fractions), st


def assert_rate(node, fraction, stats, cost_s):
    """The rate itself, where the baseline says the machine can hold it."""
    rate = node.config.rate_hz
    load = cost_s * rate          # share of a core the model alone needs at this rate
    if load < 0.25:
        assert stats['clamped'] == 0, f'model load {load:.0%} of a core, yet gaps clamped'
        assert fraction >= 0.98, f'{fraction:.1%} of the steps published ({load:.0%} load)'


def test_rate_per_wheel_with_integer_literal(make_tire, wait_until):
    # rate_hz given as an INTEGER (what `-p rate_hz:=500` sends): accepted as 500.0 Hz
    node, probe = make_tire(wheels=('a', 'b'), rate_hz=500, transient_model='steady_state')
    assert node.get_parameter('rate_hz').value == 500
    assert node.config.rate_hz == 500.0
    assert node._period_ns == 2_000_000
    cost = model_step_cost(node)
    fraction, stats = check_contract(node, probe, ('a', 'b'), wait_until, WINDOW_S)
    assert_rate(node, fraction, stats, cost)


def test_default_rate_1khz(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',))
    assert node.config.rate_hz == 1000.0
    assert node.config.transient_model == 'contact_mass'
    assert node._period_ns == 1_000_000
    cost = model_step_cost(node)
    fraction, stats = check_contract(node, probe, ('fl',), wait_until, 2.0)
    assert_rate(node, fraction, stats, cost)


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
