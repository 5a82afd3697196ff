"""wrench_decimation and the W.frame_id default following output_point (issues 9, 13)."""

import itertools

FEED = dict(Vx=12.0, Vy=0.3, omega=40.0, Fz=3000.0)


def test_wrench_decimation_publishes_every_nth_step(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=500.0,
                            wrench_decimation=5)
    probe.fresh(node, 'fl', **FEED)
    n = probe.count('fl')
    assert wait_until(lambda: probe.count('fl') > n + 30, 10.0)
    with probe._lock:
        stamps = [s for _, s, _, _ in probe.wrenches['fl']][-30:]
    # every 5th step of 2 ms: stamps 10 ms apart, on the step grid (no clamp in between)
    gaps = {b - a for a, b in itertools.pairwise(stamps)}
    assert gaps == {10_000_000}, gaps
    st = node.stats
    assert st['steps'] == st['published'] + st['unpublished']
    assert st['unpublished'] >= 4 * st['published'] - 4
    # live change: every step again
    assert probe.set_params(wrench_decimation=1)[0].successful
    t = node.get_clock().now().nanoseconds
    assert wait_until(lambda: probe.count('fl') > n + 80, 10.0)
    with probe._lock:
        late = [s for _, s, _, _ in probe.wrenches['fl'] if s > t + 20_000_000]
    assert {b - a for a, b in itertools.pairwise(late)} == {2_000_000}
    assert not probe.set_params(wrench_decimation=0)[0].successful


def test_frame_id_default_follows_output_point(make_tire, wait_until):
    _, probe = make_tire(wheels=('fl', 'fr'), transient_model='steady_state', rate_hz=200.0,
                         fr__frame_id='base_fr')

    def frames():
        probe.feed('fl', **FEED)
        probe.feed('fr', **FEED)
        with probe._lock:
            return (probe.wrenches['fl'][-1][3] if probe.wrenches['fl'] else None,
                    probe.wrenches['fr'][-1][3] if probe.wrenches['fr'] else None)
    assert wait_until(lambda: frames() == ('fl_contact', 'base_fr'), 5.0), frames()
    assert probe.set_params(output_point='wheel_center')[0].successful
    assert wait_until(lambda: frames() == ('fl_wheel', 'base_fr'), 5.0), frames()
    assert probe.set_params(fr__frame_id='')[0].successful
    assert wait_until(lambda: frames() == ('fl_wheel', 'fr_wheel'), 5.0), frames()
