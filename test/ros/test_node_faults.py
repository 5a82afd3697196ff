"""Process faults of `python -m pac2002_ros.node` (issue 12, 13): signals at random moments of
a fed step loop, hostile payloads from another process, SIGKILL and restart."""

from pathlib import Path
import random
import signal
import subprocess
import sys
import time

import pytest

ROOT = Path(__file__).resolve().parents[2]
WHEELS = ('fl', 'fr', 'rl', 'rr')
FEED = dict(Vx=15.0, Vy=0.3, omega=50.0, Fz=3500.0)
BAD_STDERR = ('Traceback', 'FATAL', "Exception in '", 'terminate called')


def start(env, *extra) -> subprocess.Popen:
    cmd = [sys.executable, '-m', 'pac2002_ros.node', '--ros-args',
           '-p', f'wheels:=[{", ".join(WHEELS)}]', '-p', 'rate_hz:=1000',
           '-p', 'transient_model:=contact_mass', *extra]
    return subprocess.Popen(cmd, env=env, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def fed(probe, w='fl', after_ns: int = 0) -> bool:
    """Feed every wheel; True once a wrench of `w` stamped after `after_ns` carries the load.

    `after_ns` (wall clock) keeps wrenches of an earlier process still in flight out.
    """
    for x in WHEELS:
        probe.feed(x, **FEED)
    last = probe.after(w, after_ns)
    return last is not None and last[2] == FEED['Fz']


def stop(proc, sig=signal.SIGINT, timeout_s=20.0) -> str:
    """Send `sig`, wait for the exit; return stderr (the process is killed if it hangs)."""
    try:
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return err


@pytest.mark.slow
@pytest.mark.timeout(400)
def test_signals_at_random_moments_of_the_step_loop(child_env, make_probe, wait_until):
    """No traceback on SIGINT/SIGTERM wherever the fed 4-wheel 1 kHz loop is (issue 13)."""
    probe = make_probe(list(WHEELS))
    rng = random.Random(12)
    for sig in (signal.SIGINT, signal.SIGINT, signal.SIGTERM, signal.SIGINT, signal.SIGTERM):
        t_start = time.time_ns()
        proc = start(child_env)
        try:
            assert wait_until(lambda t=t_start: fed(probe, after_ns=t), 30.0, interval_s=0.01), \
                'no wrench'
            end = time.monotonic() + rng.uniform(0.0, 0.6)
            while time.monotonic() < end:   # fed at 100 Hz up to the signal
                fed(probe)
                time.sleep(0.01)
        finally:
            err = stop(proc, sig)
        assert proc.returncode == 0, err[-3000:]
        for bad in BAD_STDERR:
            assert bad not in err, err[-3000:]


@pytest.mark.timeout(200)
def test_hostile_payloads_from_another_process_node_keeps_publishing(child_env, make_probe,
                                                                     wait_until):
    from rclpy.serialization import serialize_message

    from pac2002_ros import ros_io

    probe = make_probe(list(WHEELS))
    proc = start(child_env, '-p', 'fr.vertical:=deflection')
    try:
        assert wait_until(lambda: fed(probe), 30.0, interval_s=0.01), 'no wrench'
        valid = serialize_message(ros_io.TwistStamped())
        bad_twist = [valid[:k] for k in range(5, len(valid), 4)] + [b'\x00\x01\x00\x00\xff']
        bad_float = [b'\x00\x01\x00\x00\x01', b'\xff' * 12, b'\x00\x01', b'\x00\x0b\x00']
        for _ in range(3):
            for w in WHEELS:
                for d in bad_twist:
                    probe.twist[w].publish(d)
                for d in bad_float:
                    for pub in (probe.load[w], probe.camber[w], probe.deflection[w]):
                        pub.publish(d)
                time.sleep(0.01)
            fed(probe)
        n = probe.count('rr')
        assert wait_until(lambda: (fed(probe), probe.count('rr') > n + 100)[1], 10.0,
                          interval_s=0.01), 'the node stopped publishing'
        assert proc.poll() is None
    finally:
        err = stop(proc)
    assert proc.returncode == 0, err[-3000:]
    assert 'unreadable' in err
    for bad in BAD_STDERR:
        assert bad not in err, err[-3000:]


def first_wrench_s(child_env, probe, wait_until) -> tuple[subprocess.Popen, float]:
    """Start a node process; return it and the time to its first fed wrench [s]."""
    t_start = time.time_ns()
    t0 = time.monotonic()
    proc = start(child_env)
    ok = wait_until(lambda: fed(probe, after_ns=t_start), 60.0, interval_s=0.005)
    dt = time.monotonic() - t0
    if not ok:
        stop(proc)
        pytest.fail('no wrench from the node process')
    return proc, dt


@pytest.mark.timeout(300)
def test_sigkill_then_restart_publishes_promptly(child_env, make_probe, wait_until):
    """A node killed with SIGKILL and started again publishes within 3 s of its start (or,
    on a machine too loaded for that, not much later than a fresh start in the same run: the
    killed node's leftovers in DDS do not hold it up)."""
    probe = make_probe(list(WHEELS))
    proc, fresh = first_wrench_s(child_env, probe, wait_until)
    proc.kill()              # SIGKILL: no cleanup, its DDS participant left behind
    proc.communicate()
    proc, again = first_wrench_s(child_env, probe, wait_until)
    err = stop(proc)
    print(f'first wrench after start: fresh {fresh:.2f} s, after SIGKILL {again:.2f} s')
    assert proc.returncode == 0, err[-3000:]
    assert again <= max(3.0, 2.5 * fresh, fresh + 2.5), (fresh, again)
