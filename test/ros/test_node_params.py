"""Live parameters through the real rcl_interfaces/srv/SetParameters service."""

import math

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.parameter import Parameter

VX, FZ = 12.0, 3500.0
ALPHAS = np.linspace(0.01, 0.40, 40)       # pure lateral slip sweep [rad]


def hold(probe, wait_until, wheels, n_new=3, **feed):
    """Feed the same inputs to `wheels` (every 10 ms) until `n_new` more wrenches came in."""
    start = {w: probe.count(w) for w in wheels}

    def done():
        for w in wheels:
            probe.feed(w, **feed)
        return all(probe.count(w) >= start[w] + n_new for w in wheels)
    assert wait_until(done, 5.0, interval_s=0.01)
    return {w: probe.last(w) for w in wheels}


def sweep_fy(node, probe, wait_until, wheels, omega):
    """|Fy| over the slip-angle sweep, per wheel (steady-state model: no lag).

    For each angle: feed until the node's W/slip reports it (from then on every step uses
    it), then take a wrench stamped later than that moment.
    """
    out = {w: [] for w in wheels}
    for a in ALPHAS:
        feed = dict(Vx=VX, Vy=VX * math.tan(a), omega=omega, Fz=FZ)

        def reported(a=a, feed=feed):
            for w in wheels:
                probe.feed(w, **feed)
            with probe._lock:
                return all(probe.slips[w] and abs(probe.slips[w][-1][1][1] - a) < 1e-9
                           for w in wheels)
        assert wait_until(reported, 5.0, interval_s=0.005)
        t_ns = node.get_clock().now().nanoseconds

        def fresh(feed=feed, t_ns=t_ns):
            for w in wheels:
                probe.feed(w, **feed)
            return all(probe.after(w, t_ns) is not None for w in wheels)
        assert wait_until(fresh, 5.0, interval_s=0.005)
        for w in wheels:
            out[w].append(abs(probe.after(w, t_ns)[1]))
    return {w: np.array(v) for w, v in out.items()}


def test_lmuy_and_wheel_mu_halve_the_peak_fy(make_tire, wait_until, tire_params,
                                              free_rolling_omega):
    node, probe = make_tire(wheels=('fl', 'fr'), transient_model='steady_state', rate_hz=500.0,
                            slip_decimation=1)
    omega = free_rolling_omega(tire_params, VX, FZ)   # kappa = 0: pure lateral slip
    base = sweep_fy(node, probe, wait_until, ('fl', 'fr'), omega)
    for w in ('fl', 'fr'):   # the sweep passes the peak (interior maximum)
        assert 0 < int(np.argmax(base[w])) < len(ALPHAS) - 1
    # peak |Fy| = |D + SVy|, both proportional to LMUY (E42-E49): exactly halved
    res = probe.set_params(scaling__LMUY=0.5)
    assert res[0].successful, res[0].reason
    half = sweep_fy(node, probe, wait_until, ('fl', 'fr'), omega)
    for w in ('fl', 'fr'):
        assert half[w].max() / base[w].max() == pytest.approx(0.5, rel=0.01)
    # back to LMUY = 1 with an integer literal (what `ros2 param set ... 1` sends), and
    # fr.mu = 0.5 in the same request: only fr is halved
    res = probe.set_params(scaling__LMUY=1, fr__mu=0.5)
    assert all(r.successful for r in res), [r.reason for r in res]
    assert node.get_parameter('scaling.LMUY').type_ == Parameter.Type.DOUBLE
    split = sweep_fy(node, probe, wait_until, ('fl', 'fr'), omega)
    assert split['fl'].max() / base['fl'].max() == pytest.approx(1.0, rel=1e-9)
    assert split['fr'].max() / base['fr'].max() == pytest.approx(0.5, rel=0.01)
    np.testing.assert_allclose(split['fl'], base['fl'], rtol=1e-9)


def test_scaling_change_keeps_transient_states(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='contact_mass', rate_hz=500.0)
    feed = dict(Vx=VX, Vy=VX * math.tan(0.05), omega=VX / 0.3, Fz=FZ)
    before = probe.fresh(node, 'fl', n_after=250, **feed)   # settled
    model = node.model
    assert probe.set_params(scaling__LMUY=0.6)[0].successful
    t_set = node.get_clock().now().nanoseconds
    after = probe.fresh(node, 'fl', n_after=250, **feed)
    assert node.model is model, 'a scaling change must not rebuild the model'
    with probe._lock:
        fy = np.array([v[1] for _, s, v, _ in probe.wrenches['fl'] if s > t_set])
    assert fy.size > 200
    # states kept: the force moves from the old to the new steady value without dropping to
    # the zero of re-initialised states
    lo = min(abs(before[1]), abs(after[1]))
    assert abs(after[1]) < abs(before[1])
    assert np.all(np.abs(fy) > 0.8 * lo), fy[:20]


@pytest.mark.parametrize(('name', 'value', 'why'), [
    ('scaling.LMUY', -0.5, 'scaling.LMUY'),
    ('scaling.LMUY', math.nan, 'scaling.LMUY'),
    ('scaling.LMUY', 'a lot', 'number'),
    ('scaling.LMUY', [1.0, 2.0], 'number'),
    ('fl.mu', 50.0, 'fl.mu'),
    ('input_timeout', -1, 'input_timeout'),
    ('transient_model', 'magic', 'one of'),
    ('rate_hz', 100.0, 'read-only'),
    ('wheels', ['a', 'b'], 'read-only'),
    ('no_such_param', 1.0, 'no_such_param'),
    ('tir_file', '/nonexistent/tyre.tir', 'tir_file'),
], ids=lambda v: str(v)[:20])
def test_invalid_set_rejected_node_keeps_running(make_tire, wait_until, name, value, why):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    cfg, model = node.config, node.model
    before = node.get_parameter(name).value if node.has_parameter(name) else None
    res = probe.set_params(**{name.replace('.', '__'): value})
    assert len(res) == 1
    assert not res[0].successful
    assert why in res[0].reason, res[0].reason
    assert node.config is cfg
    assert node.model is model
    if before is not None:
        assert node.get_parameter(name).value == before
    n = probe.count('fl')
    assert wait_until(lambda: probe.count('fl') > n + 10, 5.0), 'node stopped publishing'


def test_undeclare_rejected(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    not_set = ParameterValue(type=ParameterType.PARAMETER_NOT_SET)
    msg = ParameterMsg(name='scaling.LMUX', value=not_set)
    res = probe.set_raw([msg])
    assert not res[0].successful
    assert 'scaling.LMUX' in res[0].reason
    assert node.has_parameter('scaling.LMUX')


def test_atomic_batch_is_all_or_nothing(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    client = probe.create_client(SetParametersAtomically, '/tire_node/set_parameters_atomically')
    assert client.wait_for_service(timeout_sec=10.0)
    lmux = node.config.scaling['LMUX']
    req = SetParametersAtomically.Request()
    req.parameters = [Parameter('scaling.LMUX', value=0.7).to_parameter_msg(),
                      Parameter('fl.mu', value=-1.0).to_parameter_msg()]
    fut = client.call_async(req)
    assert wait_until(fut.done, 10.0)
    assert not fut.result().result.successful
    assert 'fl.mu' in fut.result().result.reason
    assert node.config.scaling['LMUX'] == lmux
    assert node.get_parameter('scaling.LMUX').value == lmux


def test_transient_model_swap_at_runtime(make_tire, wait_until, direct, tire_params):
    node, probe = make_tire(wheels=('fl',), transient_model='contact_mass', rate_hz=500.0)
    feed = dict(Vx=VX, Vy=0.5, omega=VX / 0.3, Fz=FZ)
    hold(probe, wait_until, ('fl',), n_new=20, **feed)
    old = node.model
    res = probe.set_params(transient_model='steady_state')
    assert res[0].successful, res[0].reason
    # built off the executor thread while the old model steps, then swapped in whole
    assert wait_until(lambda: not node.rebuilding and node.model is not old, 10.0)
    assert node.model.name == 'steady_state'
    got = np.array(probe.fresh(node, 'fl', **feed))
    out = direct(tire_params, 'steady_state', 1, 2e-3, VX, 0.5, VX / 0.3, 0.0, 0.0, FZ)
    ref = np.array([out.Fx[0], out.Fy[0], out.Fz[0], out.Mx[0], out.My[0], out.Mz[0]])
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9)
    assert probe.set_params(transient_model='stretched_string', turn_slip=True)[0].successful
    assert wait_until(lambda: not node.rebuilding, 30.0)
    hold(probe, wait_until, ('fl',), n_new=5, **feed)
    assert node.model.name == 'stretched_string'
    assert node.config.turn_slip is True


def test_tir_file_swap_read_first_reverted_when_unreadable(make_tire, wait_until, tmp_path):
    from pathlib import Path
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0)
    feed = dict(Vx=VX, Vy=0.5, omega=VX / 0.3, Fz=FZ)
    first = probe.fresh(node, 'fl', **feed)
    # the file is read off the executor thread, after the request is accepted (it exists):
    # unreadable, the old tire and model stay and the parameter is set back
    bad = tmp_path / 'broken.tir'
    bad.write_text("[MODEL]\nPROPERTY_FILE_FORMAT = 'PAC2002'\n[DIMENSION]\nUNLOADED_RADIUS = x\n")
    cfg, model = node.config, node.model
    res = probe.set_params(tir_file=str(bad), scaling__LMUY=0.5)
    assert all(r.successful for r in res), [r.reason for r in res]
    assert wait_until(lambda: not node.rebuilding, 30.0)
    assert wait_until(lambda: node.get_parameter('tir_file').value == cfg.tir_file, 5.0)
    assert node.config.tir_path == cfg.tir_path
    assert node.model is model
    assert node.config.scaling['LMUY'] == 0.5     # SetParameters: one request per parameter
    other = Path(__file__).resolve().parents[1] / 'data' / 'tir' / 'MagicFormula52_Parameters.tir'
    assert probe.set_params(scaling__LMUY=1.0)[0].successful
    res = probe.set_params(tir_file=str(other))
    assert res[0].successful, res[0].reason
    assert wait_until(lambda: not node.rebuilding, 30.0)
    assert node.config.tir_path == str(other)
    assert node.get_parameter('tir_file').value == str(other)
    assert node.model is not model
    second = probe.fresh(node, 'fl', **feed)
    assert second[1] != first[1]
    assert all(map(math.isfinite, second))
