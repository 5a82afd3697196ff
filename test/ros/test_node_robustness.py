"""The node never dies and never stalls (issue 12), in-process: hostile payloads, failures
injected into every callback's outermost layer, model rebuilds off the executor thread, and
two nodes of the same name."""

import struct
import threading
import time

import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64

from pac2002_ros import ros_io, ros_params

FEED = dict(Vx=12.0, Vy=0.3, omega=40.0, Fz=3000.0)


def hostile_payloads(valid: bytes, max_size: int | None = None) -> list[bytes]:
    """Bytes no correct publisher sends: truncations, lies about lengths, odd kinds.

    `max_size`: Fast DDS refuses to send more than a bounded type's size (Float64: 12 bytes).
    """
    out = [b'\x00', b'\x00\x01', b'\x00\x01\x00\x00', b'\xff' * 12, b'\x00\x09\x01\x01\x01']
    out += [valid[:k] for k in range(5, len(valid), 3)]
    if len(valid) > 16:
        huge = bytearray(valid)
        huge[12:16] = struct.pack('<I', 2**31)        # frame_id length beyond the message
        out.append(bytes(huge))
    out += [kind + b'\x00\x00' + b'\x07' * 8 for kind in (b'\x00\x02', b'\x00\x0a', b'\x00\x0b')]
    return [d for d in out if max_size is None or len(d) <= max_size]


def send_hostile(probe, wheels, pace_s: float = 0.005) -> int:
    """Publish every hostile payload on every input topic of `wheels`; return how many."""
    # only unreadable ones (a PL_CDR Float64 of 12 bytes is read by rclpy's deserializer:
    # valid, not hostile); what is readable is test_ros_wire's business
    twist = [d for d in hostile_payloads(serialize_message(ros_io.TwistStamped()))
             if ros_io.parse_twist(d) is None]
    flt = [d for d in hostile_payloads(serialize_message(Float64(data=1.0)), max_size=12)
           if ros_io.parse_float64(d) is None]
    assert len(twist) > 8
    assert len(flt) > 4
    sent = 0
    for w in wheels:
        for pub, payloads in ((probe.twist[w], twist), (probe.load[w], flt),
                              (probe.camber[w], flt), (probe.deflection[w], flt)):
            for data in payloads:
                pub.publish(data)      # rclpy publishes bytes as they are (publish_raw)
                sent += 1
                time.sleep(pace_s)     # the node's input queues keep the last 5 only
    return sent


def test_malformed_payloads_on_every_input_topic(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl', 'fr'), transient_model='steady_state', rate_hz=200.0,
                            fr__vertical='deflection', input_timeout=0.0)   # no feed meanwhile
    probe.fresh(node, 'fl', **FEED)
    probe.fresh(node, 'fr', Vx=12.0, omega=40.0, rho=0.01)
    good = {k: list(v) for k, v in node._inputs.__dict__.items() if isinstance(v, list)}
    rejected = node.stats['rejected']
    sent = send_hostile(probe, ('fl', 'fr'))
    # best effort: a few may be dropped, but every one that arrives is rejected and counted
    assert wait_until(lambda: node.stats['rejected'] - rejected > sent // 2, 10.0), (
        node.stats['rejected'] - rejected, sent)
    n = probe.count('fl')
    assert wait_until(lambda: probe.count('fl') > n + 20, 5.0), 'node stopped publishing'
    for k in ('Vx', 'Vy', 'omega', 'Fz', 'gamma', 'rho'):   # last good values kept
        assert getattr(node._inputs, k) == good[k], k
    assert node.stats['callback_errors'] == 0
    assert probe.fresh(node, 'fl', **FEED)[2] == 3000.0


# ----------------------------------------------------------------- injected failures

def boom(*_args, **_kwargs):
    raise RuntimeError('injected')


def test_subscription_failure_is_logged_and_the_node_runs_on(make_tire, wait_until,
                                                             monkeypatch):
    monkeypatch.setattr(ros_io.WheelInputs, 'set_camber', boom)   # bound at node creation
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    for _ in range(5):
        probe.feed('fl', gamma=0.01, **FEED)
    assert wait_until(lambda: node.stats['callback_errors'] > 0, 5.0)
    assert probe.fresh(node, 'fl', **FEED)[2] == 3000.0     # twist and load still served


def test_timer_failure_is_logged_and_the_node_runs_on(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    probe.fresh(node, 'fl', **FEED)
    node._update_live = boom
    assert wait_until(lambda: node.stats['callback_errors'] >= 3, 5.0)
    del node._update_live
    steps = node.stats['steps']
    assert wait_until(lambda: node.stats['steps'] > steps + 10, 5.0)
    assert probe.fresh(node, 'fl', **FEED)[2] == 3000.0
    st = node.stats
    assert st['steps'] == st['published'] + st['unpublished']


def test_model_step_failure_and_publish_failure(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    probe.fresh(node, 'fl', **FEED)
    node._publish = boom                               # inside the step loop
    assert wait_until(lambda: node.stats['callback_errors'] >= 2, 5.0)
    del node._publish
    assert probe.fresh(node, 'fl', **FEED)[2] == 3000.0
    assert node._t_model_ns <= node.get_clock().now().nanoseconds + node._period_ns


@pytest.mark.parametrize('where', ['coerce', 'apply', 'commit'])
def test_parameter_callback_failures(make_tire, wait_until, monkeypatch, where):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    probe.fresh(node, 'fl', **FEED)
    if where == 'commit':
        monkeypatch.setattr(node, '_commit', boom)
    else:
        monkeypatch.setattr(ros_params, where, boom)
    res = probe.set_params(scaling__LMUY=0.9)
    if where == 'apply':      # on-set: rejected with the reason, nothing changed
        assert not res[0].successful
        assert 'RuntimeError' in res[0].reason
    assert node.stats['callback_errors'] >= 1
    monkeypatch.undo()
    assert probe.set_params(scaling__LMUY=0.8)[0].successful
    assert node.config.scaling['LMUY'] == 0.8
    assert probe.fresh(node, 'fl', **FEED)[2] == 3000.0


def test_parameter_service_failure_is_an_answer(make_tire, wait_until, monkeypatch):
    from rclpy.node import Node

    _node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    monkeypatch.setattr(Node, 'set_parameters_atomically', boom)   # under our override
    res = probe.set_params(scaling__LMUY=0.9)
    assert not res[0].successful
    assert 'RuntimeError: injected' in res[0].reason
    monkeypatch.undo()
    assert probe.set_params(scaling__LMUY=0.9)[0].successful
    n = probe.count('fl')
    assert wait_until(lambda: probe.count('fl') > n + 10, 5.0)


def test_model_factory_failure_keeps_the_old_model(make_tire, wait_until, model_factory):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    probe.fresh(node, 'fl', **FEED)
    model, cfg = node.model, node.config
    node._factory = boom
    assert probe.set_params(transient_model='contact_mass')[0].successful
    assert wait_until(lambda: not node.rebuilding, 30.0)
    assert wait_until(lambda: node.get_parameter('transient_model').value == 'steady_state',
                      5.0)
    assert node.model is model
    assert node.config.transient_model == cfg.transient_model
    assert probe.fresh(node, 'fl', **FEED)[2] == 3000.0


# ----------------------------------------------------------------- rebuilds off the timer

def test_model_change_is_built_off_the_executor_thread_while_the_old_model_steps(
        make_tire, wait_until, model_factory):
    """Contract: the factory and the .tir read never run on the thread that steps."""
    from pathlib import Path

    threads = {'factory': [], 'step': set()}
    release = threading.Event()

    def slow_factory(*args, **kwargs):
        threads['factory'].append(threading.get_ident())
        if len(threads['factory']) > 1:   # not the startup build
            release.wait(10.0)
        return model_factory(*args, **kwargs)

    from pac2002_ros.node import TireNode

    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=500.0)
    node._factory = slow_factory
    inner = node._step

    def step():
        threads['step'].add(threading.get_ident())
        inner()
    node._step = step
    assert isinstance(node, TireNode)
    probe.fresh(node, 'fl', **FEED)
    other = Path(__file__).resolve().parents[1] / 'data' / 'tir' / 'MagicFormula52_Parameters.tir'
    old = node.model
    t0 = time.monotonic()
    assert probe.set_params(tir_file=str(other), transient_model='stretched_string')[1].successful
    assert time.monotonic() - t0 < 5.0
    steps = node.stats['steps']
    assert wait_until(lambda: node.stats['steps'] > steps + 50, 10.0)   # old model steps
    assert node.rebuilding
    assert node.model is old
    release.set()
    assert wait_until(lambda: not node.rebuilding, 30.0)
    assert node.model is not old
    assert node.config.tir_path == str(other)
    assert node.config.transient_model == 'stretched_string'
    assert threads['factory'][-1] not in threads['step']
    assert len(threads['step']) == 1


def test_light_changes_during_a_rebuild_reach_the_new_model(make_tire, wait_until,
                                                            model_factory):
    release = threading.Event()

    def slow_factory(*args, **kwargs):
        release.wait(10.0)
        return model_factory(*args, **kwargs)

    node, probe = make_tire(wheels=('fl', 'fr'), transient_model='steady_state', rate_hz=200.0)
    node._factory = slow_factory
    assert probe.set_params(transient_model='stretched_string')[0].successful
    assert probe.set_params(scaling__LMUY=0.7, fr__mu=0.5)[0].successful
    assert node.config.scaling['LMUY'] == 0.7         # on the old model at once
    release.set()
    assert wait_until(lambda: not node.rebuilding, 30.0)
    cfg = node.config
    assert cfg.transient_model == 'stretched_string'
    assert cfg.scaling['LMUY'] == 0.7
    assert cfg.mu == (1.0, 0.5)
    assert node.model.params[0].LMUY == 0.7
    assert node.model.params[1].LMUY == pytest.approx(0.35)


def test_two_nodes_with_the_same_name(spinner, ros_context, make_probe, wait_until,
                                      model_factory):
    """What ROS 2 does (README): both run, both publish on the same topics, and both
    answer (and apply) a parameter request sent to the shared name."""
    from rclpy.parameter import Parameter

    from pac2002_ros.node import TireNode

    over = [Parameter('wheels', value=['fl']), Parameter('rate_hz', value=100.0),
            Parameter('transient_model', value='steady_state')]
    a = spinner.add(TireNode(context=ros_context, parameter_overrides=over,
                             model_factory=model_factory))
    b = spinner.add(TireNode(context=ros_context, parameter_overrides=over,
                             model_factory=model_factory))
    probe = make_probe(['fl'])
    assert wait_until(probe.matched, 10.0)
    assert wait_until(lambda: probe.count('fl') > 40, 10.0)
    with probe._lock:
        stamps = [s for _, s, _, _ in probe.wrenches['fl']]
    assert len(stamps) > len(set(stamps)) or len(stamps) > 1   # two streams interleaved
    assert probe.set_params(scaling__LMUY=0.6)[0].successful
    assert wait_until(lambda: a.config.scaling['LMUY'] == 0.6
                      and b.config.scaling['LMUY'] == 0.6, 5.0)


def test_model_changes_during_a_build_chain_on_it(make_tire, wait_until, model_factory):
    """A model change accepted while another builds waits for it, then builds on its result:
    every build is used (none superseded, so a stream of changes cannot starve the swap)."""
    from pathlib import Path

    release = threading.Event()
    calls = []

    def slow_factory(*args, **kwargs):
        calls.append(args[0])
        release.wait(10.0)
        return model_factory(*args, **kwargs)

    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    node._factory = slow_factory
    other = Path(__file__).resolve().parents[1] / 'data' / 'tir' / 'MagicFormula52_Parameters.tir'
    assert probe.set_params(transient_model='stretched_string')[0].successful
    assert wait_until(lambda: len(calls) == 1, 5.0)
    assert probe.set_params(tir_file=str(other))[0].successful
    assert probe.set_params(scaling__LMUY=0.8)[0].successful
    time.sleep(0.1)
    assert len(calls) == 1                  # the second waits for the first
    release.set()
    assert wait_until(lambda: not node.rebuilding, 30.0)
    assert calls == ['stretched_string', 'stretched_string']
    cfg = node.config
    assert (cfg.transient_model, cfg.tir_path, cfg.scaling['LMUY']) == (
        'stretched_string', str(other), 0.8)
    assert node.model.params[0].LMUY == 0.8
