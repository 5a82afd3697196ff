"""The executables: `python -m pac2002_ros.node` (clean shutdown, exit codes) and the demo."""

import itertools
from pathlib import Path
import signal
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize('executor', ['events', 'single'])
def test_node_process_runs_and_stops_cleanly(child_env, make_probe, wait_until, executor):
    probe = make_probe(['fl', 'fr'])
    cmd = [sys.executable, '-m', 'pac2002_ros.node', '--executor', executor, '--ros-args',
           '-p', 'wheels:=[fl, fr]', '-p', 'rate_hz:=200', '-p', 'transient_model:=steady_state']
    proc = subprocess.Popen(cmd, env=child_env, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        def fed():
            probe.feed('fl', Vx=10.0, Vy=0.4, omega=33.0, Fz=3000.0)
            last = probe.last('fl')
            return last is not None and last[2] == 3000.0
        assert wait_until(fed, 20.0, interval_s=0.02), 'no wrench from the node process'
        # a parameter set through the service of the other process (events: the executor
        # thread serves it; only calls from another thread of the same process hang)
        res = probe.set_params(scaling__LMUY=1, fr__mu=0.5)
        assert all(r.successful for r in res), [r.reason for r in res]
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert 'Traceback' not in err, err
    assert 'terminate called' not in err, err


@pytest.mark.parametrize(('args', 'text'), [
    (['-p', 'transient_model:=magic'], 'transient_model'),
    (['-p', 'tir_file:=/nonexistent.tir'], 'tir_file'),
    (['-p', 'wheels:=[a, a]'], 'wheels'),
])
def test_node_process_bad_startup_parameter(child_env, args, text):
    cmd = [sys.executable, '-m', 'pac2002_ros.node', '--ros-args', *args]
    proc = subprocess.run(cmd, env=child_env, cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert f'tire_node: error: {text}' in proc.stderr
    assert 'Traceback' not in proc.stderr


def test_demo_runs_and_ends_by_itself(child_env, tmp_path):
    png = tmp_path / 'demo.png'
    cmd = [sys.executable, '-m', 'pac2002_ros.demo', '--duration', '3', '--rate-hz', '500',
           '--plot', str(png)]
    proc = subprocess.run(cmd, env=child_env, cwd=ROOT,
                          capture_output=True, text=True, timeout=90)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert 'summary' in proc.stdout
    assert 'Fx [N]' in proc.stdout
    for w in ('fl', 'fr', 'rl', 'rr'):
        assert f'\n  {w} ' in proc.stdout
    pytest.importorskip('matplotlib')
    assert png.is_file()
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(('name', 'wheels'), [('default', ('wheel',)),
                                              ('four_wheel', ('fl', 'fr', 'rl', 'rr'))])
def test_config_files(ros_context, model_factory, name, wheels):
    from pac2002_ros import resources, ros_params
    from pac2002_ros.node import TireNode
    from pac2002_ros.ros_params import GLOBAL_SPECS

    path = resources.config_path(name)
    assert path == ROOT / 'config' / f'{name}.yaml' or path.name == f'{name}.yaml'
    node = TireNode(context=ros_context, model_factory=model_factory,
                    cli_args=['--ros-args', '--params-file', str(path)])
    try:
        cfg = node.config
        assert cfg.wheels == wheels
        assert ros_params.frame_ids(cfg) == tuple(f'{w}_contact' for w in wheels)
        assert cfg.mu == (1.0,) * len(wheels)
        # the files state the built-in defaults
        for spec in GLOBAL_SPECS:
            assert node.get_parameter(spec.name).value == spec.default, spec.name
    finally:
        node.destroy_node()


def test_node_process_sim_time_events_executor(child_env, make_probe, wait_until):
    # the production path: EventsExecutor, /clock and inputs from another process
    probe = make_probe(['fl'])
    cmd = [sys.executable, '-m', 'pac2002_ros.node', '--ros-args', '-p', 'wheels:=[fl]',
           '-p', 'use_sim_time:=true', '-p', 'transient_model:=steady_state']
    proc = subprocess.Popen(cmd, env=child_env, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = 50 * 1_000_000_000
    try:
        assert wait_until(lambda: probe.clock_pub.get_subscription_count() > 0, 20.0)
        k = [0]

        def tick():
            k[0] += 1
            probe.feed('fl', Vx=10.0, omega=33.0, Fz=3000.0)
            probe.publish_clock(t0 + k[0] * 5_000_000)        # 200 Hz clock, 5 ms steps
            last = probe.last('fl')
            return last is not None and last[2] == 3000.0
        assert wait_until(tick, 20.0, interval_s=0.01)
        n = probe.count('fl')
        assert wait_until(lambda: (tick(), probe.count('fl') > n + 20)[1], 10.0, interval_s=0.01)
        with probe._lock:
            stamps = [s for _, s, _, _ in probe.wrenches['fl']]
        # one wrench per 1 ms model step, on the simulated clock
        assert [b - a for a, b in itertools.pairwise(stamps[-5:])] == [1_000_000] * 4
        assert stamps[-1] <= t0 + k[0] * 5_000_000
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
