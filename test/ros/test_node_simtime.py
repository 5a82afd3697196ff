"""use_sim_time: dt from a test-published /clock, sub-steps of 1/rate_hz, pauses, jumps back."""

NS = 1_000_000_000
T0 = 100 * NS


def clock_matched(probe):
    return probe.clock_pub.get_subscription_count() > 0


def tick(probe, node, wait_until, t_ns, feed=True):
    """Publish /clock = t_ns (and inputs); wait until the node has stepped to it."""
    if feed:
        probe.feed('fl', Vx=10.0, Vy=0.3, omega=33.0, Fz=3000.0)
    probe.publish_clock(t_ns)
    return wait_until(lambda: node._t_model_ns is not None and node._t_model_ns >= t_ns - 1,
                      5.0)


def test_sim_time_substeps(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), use_sim_time=True, rate_hz=1000.0,
                            transient_model='stretched_string', input_timeout=0.0)
    assert wait_until(lambda: clock_matched(probe), 10.0)
    assert probe.count('fl') == 0, 'no clock yet: no steps'
    assert tick(probe, node, wait_until, T0)
    steps0, model_t0, n0 = node.stats['steps'], node.model.t, probe.count('fl')
    # a 100 Hz clock: each message advances 10 ms -> one callback, 10 sub-steps of 1 ms
    for k in range(1, 31):
        assert tick(probe, node, wait_until, T0 + k * 10_000_000)
    assert node.stats['steps'] - steps0 == 300
    assert abs(node.model.t - model_t0 - 0.3) < 1e-9   # 300 sub-steps of exactly 1 ms
    assert wait_until(lambda: probe.count('fl') >= n0 + 300, 5.0)
    with probe._lock:
        stamps = [s for _, s, _, _ in probe.wrenches['fl']][-300:]
    # one wrench per step, stamped with the simulated time of the step
    assert stamps == [T0 + k * 1_000_000 for k in range(1, 301)]
    assert probe.last('fl')[2] == 3000.0


def test_sim_time_pause_and_jump_back(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), use_sim_time=True, rate_hz=1000.0,
                            transient_model='steady_state', input_timeout=0.0, max_catchup=0.05)
    assert wait_until(lambda: clock_matched(probe), 10.0)
    assert tick(probe, node, wait_until, T0)
    steps0 = node.stats['steps']
    # a 5 s pause of the simulation: only max_catchup (50 steps) is integrated, and logged
    published = node.stats['published']
    assert tick(probe, node, wait_until, T0 + 5 * NS)
    assert node.stats['steps'] - steps0 == 50
    assert node.stats['clamped'] == 1
    assert node.stats['published'] == published + 1   # a burst of 50: only the last one
    # the clock goes back (simulation restart): states reset, stepping resumes from there
    resets = []
    inner_reset = node.model.reset
    node.model.reset = lambda mask=None: (resets.append(mask), inner_reset(mask))
    probe.publish_clock(T0)
    assert wait_until(lambda: node.get_clock().now().nanoseconds == T0, 5.0)
    probe.publish_clock(T0 + 2_000_000)   # the first callback after the jump: re-anchor, reset
    assert wait_until(lambda: node.stats['jumps_back'] == 1, 5.0)
    assert wait_until(lambda: node._t_model_ns in (T0, T0 + 2_000_000), 5.0)
    assert node.stats['steps'] - steps0 == 50
    assert resets == [None]
    anchor = node._t_model_ns
    published = probe.count('fl')
    assert tick(probe, node, wait_until, T0 + 4_000_000)
    assert wait_until(lambda: probe.count('fl') > published, 5.0)
    assert node.stats['steps'] - steps0 == 50 + (T0 + 4_000_000 - anchor) // 1_000_000


def test_sim_time_input_timeout_uses_sim_clock(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), use_sim_time=True, rate_hz=1000.0,
                            transient_model='steady_state', input_timeout=0.05)
    assert wait_until(lambda: clock_matched(probe), 10.0)
    assert tick(probe, node, wait_until, T0)
    assert tick(probe, node, wait_until, T0 + 10_000_000)
    assert wait_until(lambda: probe.last('fl') is not None and probe.last('fl')[2] == 3000.0,
                      5.0)
    # wall time passes, simulated time does not: inputs are not stale
    n = probe.count('fl')
    assert tick(probe, node, wait_until, T0 + 20_000_000, feed=False)
    assert wait_until(lambda: probe.count('fl') > n, 5.0)
    assert probe.last('fl')[2] == 3000.0
    # 60 ms of simulated time without inputs: stale
    assert tick(probe, node, wait_until, T0 + 90_000_000, feed=False)
    assert wait_until(lambda: probe.last('fl') == (0.0,) * 6, 5.0)
