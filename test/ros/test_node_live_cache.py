"""The timer redoes liveness and loads only when they can change, and still sees every change.

In-process node (real rclpy, nothing spinning): the test drives ``_on_timer`` on a fake clock
and feeds serialized messages through the node's own raw subscription callbacks. After every
tick the wheels' states and loads must be what ``Liveness.classify`` and the held inputs give
right now, computed here from the inputs, whatever the node skipped.
"""

import random

import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message

from pac2002_ros.liveness import LIFTED, LIVE, Liveness

WHEELS = ('fl', 'fr', 'rl')
PERIOD_NS = 1_000_000          # rate_hz 1000
TIMEOUT_S = 0.02


@pytest.fixture
def rig(ros_context):
    """(node, clock, feed): the node on a fake clock; feed(wheel, topic, value)."""
    from geometry_msgs.msg import TwistStamped
    from std_msgs.msg import Float64

    from pac2002_ros.node import TireNode

    over = [Parameter('wheels', value=list(WHEELS)), Parameter('rate_hz', value=1000.0),
            Parameter('transient_model', value='steady_state'),
            Parameter('input_timeout', value=TIMEOUT_S),
            Parameter('rl.vertical', value='deflection')]
    node = TireNode(context=ros_context, parameter_overrides=over)
    node._timer.cancel()
    clock = {'t': 10 * 1_000_000_000}
    node._now_ns = lambda: clock['t']
    cbs = {s.topic_name: s.callback for s in node.subscriptions}

    def feed(w: str, topic: str, value) -> None:
        if topic == 'twist':
            m = TwistStamped()
            m.twist.linear.x, m.twist.angular.y = value, value / 0.3
        else:
            m = Float64(data=float(value))
        cbs[f'/{w}/{topic}'](serialize_message(m))

    yield node, clock, feed
    node.destroy_node()


def _expected(node, now: int) -> tuple[list[str], list[float | None]]:
    """States and loads of the wheels at clock `now`, from the held inputs (None: any Fz)."""
    inp, cfg = node._inputs, node.config
    states, loads = [], []
    for i in range(len(WHEELS)):
        by_load = cfg.vertical[i] == 'load'
        vertical_ns = inp.load_ns[i] if by_load else inp.deflection_ns[i]
        contact = (inp.Fz[i] if by_load else inp.rho[i]) > 0.0
        st = Liveness.classify(now, round(cfg.input_timeout * 1e9), inp.twist_ns[i],
                               vertical_ns, contact)
        states.append(st)
        stepped = st in (LIVE, LIFTED)
        loads.append((inp.Fz[i] if by_load else None) if stepped else 0.0)
    return states, loads


def _tick(node, clock, dt_ns: int = PERIOD_NS) -> None:
    clock['t'] += dt_ns
    node._on_timer()
    states, loads = _expected(node, clock['t'])
    assert node._liveness.state == states, f"at {clock['t']}: {node._liveness.state}"
    for i, fz in enumerate(loads):
        if fz is not None:
            assert node._wheels.fz[i] == fz, f"wheel {WHEELS[i]} at {clock['t']}"
    assert node.stats['callback_errors'] == 0


def test_every_tick_sees_the_current_inputs_and_clock(rig):
    """Random feeds, silences longer than the timeout and clock jumps back, tick by tick."""
    node, clock, feed = rig
    rng = random.Random(9)
    for _ in range(5):
        _tick(node, clock)                      # nothing received yet: missing
    fed = 0
    for k in range(3000):
        r = rng.random()
        if r < 0.01:                            # a silence: the wheels go stale meanwhile
            for _ in range(rng.randint(15, 30)):
                _tick(node, clock)
            continue
        if r < 0.012:                           # the clock goes back (simulation restart)
            clock['t'] -= rng.randint(2, 50) * PERIOD_NS
            node._on_timer()
            continue
        if r < 0.4:
            w = rng.choice(WHEELS)
            topic = rng.choice(('twist', 'load', 'camber', 'deflection'))
            value = {'twist': rng.uniform(0.0, 30.0), 'camber': rng.uniform(-0.05, 0.05),
                     'deflection': rng.choice((-0.01, 0.0, 0.01, 0.02)),
                     'load': rng.choice((-100.0, 0.0, 2000.0, 4000.0 + k))}[topic]
            feed(w, topic, value)
            fed += 1
        _tick(node, clock, PERIOD_NS * rng.choice((1, 1, 1, 2, 3)))
    assert fed > 500
    st = node.stats
    assert st['steps'] == st['published'] + st['unpublished']


def test_a_changed_load_is_used_at_the_next_step(rig):
    node, clock, feed = rig
    feed('fl', 'twist', 10.0)
    feed('fl', 'load', 3000.0)
    for _ in range(10):
        _tick(node, clock)
    assert node._liveness.state[0] == LIVE
    assert node._wheels.fz[0] == 3000.0
    feed('fl', 'load', 3500.0)
    _tick(node, clock)
    assert node._wheels.fz[0] == 3500.0
    feed('fl', 'load', -5.0)                    # lifted: Fz 0, still stepped
    _tick(node, clock)
    assert node._liveness.state[0] == LIFTED
    assert node._wheels.fz[0] == 0.0


def test_stale_exactly_when_the_timeout_passes_without_any_input(rig):
    node, clock, feed = rig
    feed('fl', 'twist', 10.0)
    feed('fl', 'load', 3000.0)
    _tick(node, clock)
    received = node._inputs.twist_ns[0]
    timeout_ns = round(TIMEOUT_S * 1e9)
    while clock['t'] + PERIOD_NS - received <= timeout_ns:
        _tick(node, clock)
        assert node._liveness.state[0] == LIVE
    _tick(node, clock)
    assert node._liveness.state[0] == 'stale'
    assert node._wheels.fz[0] == 0.0


def test_a_timeout_change_applies_at_the_next_step(rig):
    node, clock, feed = rig
    feed('fl', 'twist', 10.0)
    feed('fl', 'load', 3000.0)
    for _ in range(8):
        _tick(node, clock)
    assert node._liveness.state[0] == LIVE
    assert node.set_parameters([Parameter('input_timeout', value=0.005)])[0].successful
    _tick(node, clock)
    assert node._liveness.state[0] == 'stale'
    assert node.set_parameters([Parameter('input_timeout', value=0.0)])[0].successful
    _tick(node, clock)                          # 0: no timeout, live again
    assert node._liveness.state[0] == LIVE


def test_deflection_loads_follow_the_forces_every_step(rig, monkeypatch):
    """A wheel whose Fz comes from its deflection gets its load set before each step."""
    node, clock, feed = rig
    feed('rl', 'twist', 10.0)
    feed('rl', 'deflection', 0.02)
    _tick(node, clock)
    calls = []
    set_loads = node._wheels.set_loads
    monkeypatch.setattr(node._wheels, 'set_loads', lambda s: (calls.append(1), set_loads(s)))
    for _ in range(5):
        _tick(node, clock)
    assert len(calls) == 5
    assert node._wheels.fz[2] > 0.0


def test_only_held_loads_skip_the_work(rig, monkeypatch):
    """Load wheels only (a node setting): no input, no clock change -> nothing redone."""
    node, clock, feed = rig
    assert node.set_parameters([Parameter('rl.vertical', value='load')])[0].successful
    for w in WHEELS:
        feed(w, 'twist', 10.0)
        feed(w, 'load', 3000.0)
    _tick(node, clock)
    calls = []
    monkeypatch.setattr(node._wheels, 'set_loads', lambda s: calls.append(1))
    for _ in range(5):
        _tick(node, clock)
    assert calls == []
    feed('fr', 'camber', 0.01)                  # any accepted input: redone once
    _tick(node, clock)
    assert calls == [1]


def test_missing_wheels_are_warned_every_tick_through_the_throttle(rig, monkeypatch):
    node, clock, feed = rig
    warned = []
    monkeypatch.setattr(node, '_warn', lambda kind, i, text: warned.append((kind, i)))
    feed('fl', 'twist', 10.0)
    feed('fl', 'load', 3000.0)
    for _ in range(4):
        _tick(node, clock)
    assert warned.count(('missing', 1)) == warned.count(('missing', 2)) == 4
    assert ('missing', 0) not in warned
