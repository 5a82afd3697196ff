# ruff: noqa: TID251  (a ROS benchmark: it drives the node over DDS, like bench_node.py)
"""Soak of the tire node: a long run under hostile, changing conditions (issue 12).

Starts ``python -m pac2002_ros.node`` (4 wheels, 1 kHz, contact mass) in a child process and,
from this process:

* feeds W/twist, W/load, W/camber of every wheel at ``--feed-hz`` (100 Hz);
* every 0.5 s a random *valid* parameter change (scaling.*, W.mu, max_catchup,
  slip_decimation, output_point, and now and then a tir_file or transient_model swap),
  which must be accepted; every 2 s an *invalid* one, which must be rejected;
* every 1 s (``--malformed-hz``) a malformed payload on a random input topic (raw bytes:
  truncated, lying string lengths, foreign encapsulations), from a DDS participant of its own
  (a second rclpy context) with best-effort, keep-last-1 writers: what a hostile or broken
  process on the domain sends. The valid feed and the parameter requests never share a
  writer or a participant with it, and every malformed payload is as long as a valid
  message can be or shorter (no raw publish the writer must refuse);
* every 10 s a stale/recover cycle: wheel ``rr`` is not fed for 1.5 x input_timeout, must
  publish zero wrenches meanwhile, then non-zero ones again.

Prints the child's RSS over time (and its slope), the achieved step rate (all and slowest
10 s window), the arrival period of the ``fl`` wrenches (p50, p99.9, max; also the longest
within 1 s after each tir_file change: the "stall" of a live tire swap), the parameter
request counts, the stale cycles, the node's rejected-input count over time (from its
/diagnostics: it must rise by about one per malformed payload to the end) and whether the
child crashed. ``--json PATH`` writes the
numbers for the test suite (test/ros/test_soak.py). Targets: RSS growth <= 2 MB over 30 min,
rate >= 99.5 %, no crash.

Not collected by pytest. Example: ``python bench/soak_node.py --minutes 30``.
"""

import argparse
from array import array
import json
import math
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
WHEELS = ('fl', 'fr', 'rl', 'rr')
TIRES = [str(ROOT / 'test' / 'data' / 'tir' / n) for n in (
    'MagicFormula52_Parameters.tir', 'HMMWV_Pac02Tire.tir', 'pac2002_235_60R16.tir')]
SWAP_MODELS = ('contact_mass', 'stretched_string')
TIMEOUT_S = 0.5
TARGETS = {'rss_growth_mb_per_30min': 2.0, 'rate': 0.995}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--minutes', type=float, default=30.0, help='soak duration [min]')
    p.add_argument('--seconds', type=float, default=None, help='duration [s] (overrides)')
    p.add_argument('--warmup', type=float, default=5.0, help='ignored start [s]')
    p.add_argument('--rate-hz', type=float, default=1000.0)
    p.add_argument('--feed-hz', type=float, default=100.0)
    p.add_argument('--model', default='contact_mass')
    p.add_argument('--executor', default='events', choices=('events', 'single'))
    p.add_argument('--no-swaps', action='store_true', help='no tir_file/transient_model swaps')
    p.add_argument('--no-warm', action='store_true',
                   help='no warm-up build of every tire x model before the measured window')
    p.add_argument('--no-malformed', action='store_true', help='no malformed payloads')
    p.add_argument('--malformed-hz', type=float, default=1.0,
                   help='malformed payloads per second (default 1)')
    p.add_argument('--rss-from', type=float, default=60.0,
                   help='RSS slope and growth from this time on [s] (at most half the run): '
                   'the first minute holds one-off growth (first build of every tire and model '
                   'the soak swaps in, lazy imports)')
    p.add_argument('--starve', type=float, default=None, metavar='FRACTION',
                   help='let the node run only this fraction of the time (SIGSTOP/SIGCONT, '
                   '10 cycles/s): an oversubscribed CPU without loading the machine')
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--json', default=None, help='write the results here')
    return p


def _rss_mb(pid: int) -> float:
    """Resident set size [MB] of process `pid` (Linux /proc)."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return math.nan


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(ROOT), env.get('PYTHONPATH')) if p)
    return env


def _valid_change(rng: random.Random, swaps: bool) -> dict:
    r = rng.random()
    if swaps and r < 0.06:
        return {'tir_file': rng.choice(TIRES)}
    if swaps and r < 0.09:
        return {'transient_model': rng.choice(SWAP_MODELS)}
    if r < 0.4:
        return {rng.choice(['scaling.LMUY', 'scaling.LMUX', 'scaling.LKY']):
                round(rng.uniform(0.5, 1.5), 3)}
    if r < 0.7:
        return {f'{rng.choice(WHEELS)}.mu': round(rng.uniform(0.3, 1.2), 3)}
    if r < 0.8:
        return {'max_catchup': round(rng.uniform(0.05, 0.2), 3)}
    if r < 0.9:
        return {'slip_decimation': rng.choice([1, 5, 10, 20])}
    return {'output_point': rng.choice(['contact', 'wheel_center'])}


INVALID = [{'scaling.LMUY': -1.0}, {'scaling.LMUY': math.nan}, {'fl.mu': 50.0},
           {'transient_model': 'magic'}, {'tir_file': '/nonexistent/tyre.tir'},
           {'rate_hz': 10.0}, {'no_such_parameter': 1.0}, {'max_catchup': math.inf},
           {'scaling.LMUX': 'a lot'}]


def _malformed(rng: random.Random, valid_twist: bytes) -> tuple[str, bytes]:
    topic = rng.choice(['twist', 'load', 'camber'])
    if topic == 'twist':
        k = rng.randrange(1, len(valid_twist))
        data = rng.choice([valid_twist[:k], b'\x00\x01\x00\x00' + b'\xff' * rng.randrange(8),
                           b'\x00\x0b\x00\x00\x01'])
    else:
        data = rng.choice([b'\x00\x01\x00\x00\x01', b'\x00\x01', b'\xff' * 12,
                           b'\x00\x01\x00\x00' + bytes(rng.randrange(8))])
    return topic, data


def run(args: argparse.Namespace) -> dict:
    """Run the soak; return the results."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rcl_interfaces.srv import SetParameters
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message

    from pac2002_ros import ros_io, ros_wire

    duration = args.seconds if args.seconds is not None else 60.0 * args.minutes
    rng = random.Random(args.seed)
    env = _env()
    cmd = [sys.executable, '-m', 'pac2002_ros.node', '--executor', args.executor,
           '--ros-args', '--log-level', 'warn',
           '-p', f'wheels:=[{",".join(WHEELS)}]', '-p', f'rate_hz:={args.rate_hz}',
           '-p', f'transient_model:={args.model}', '-p', f'input_timeout:={TIMEOUT_S}']
    # the child's log goes to a file, never to a pipe read only at the end: a full pipe
    # (64 KiB of warnings, ~400 s of one malformed payload a second) blocks the node's
    # executor thread inside a log call, and its event queue then grows (issue 12 soak)
    log = tempfile.TemporaryFile(mode='w+')
    child = subprocess.Popen(cmd, env=env, cwd=ROOT, stderr=log, text=True)
    os.environ['ROS_DOMAIN_ID'] = env['ROS_DOMAIN_ID']
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    rclpy.init()
    node = rclpy.create_node('soak')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    pubs = {w: (node.create_publisher(ros_io.TwistStamped, f'{w}/twist', 10),
                node.create_publisher(ros_io.Float64, f'{w}/load', 10),
                node.create_publisher(ros_io.Float64, f'{w}/camber', 10)) for w in WHEELS}
    # plain double arrays (not lists of floats/tuples): millions of entries in a long soak
    # must not slow this process down with garbage-collector passes
    arrivals = {w: array('d') for w in ('fl', 'rr')}
    rr_fz = array('d')      # Fz of the rr wrenches, in arrival order (times: arrivals['rr'])
    clock = time.monotonic

    def on_wrench(w):
        def cb(data: bytes) -> None:
            arrivals[w].append(clock())
            if w == 'rr':
                v = ros_wire.parse_wrench(data)
                rr_fz.append(v[4] if v else math.nan)
        return cb
    for w in arrivals:
        node.create_subscription(ros_io.WrenchStamped, f'{w}/wrench', on_wrench(w),
                                 ros_io.OUTPUT_QOS, raw=True)
    rejected: list[tuple[float, int]] = []   # (time, the node's rejected inputs, all wheels)

    def on_diagnostics(msg: DiagnosticArray) -> None:
        n = [int(v.value) for s in msg.status for v in s.values if v.key == 'rejected']
        if n:
            rejected.append((clock(), sum(n)))
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)
    client = node.create_client(SetParameters, '/tire_node/set_parameters')
    # the hostile sender: a participant of its own, best effort, keep last 1 (never blocks,
    # never keeps a history); publishing needs no executor
    bad_ctx = rclpy.Context()
    rclpy.init(context=bad_ctx)
    bad_node = rclpy.create_node('soak_malformed', context=bad_ctx)
    bad_qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.BEST_EFFORT)
    bad_pubs = {w: tuple(bad_node.create_publisher(t, f'{w}/{name}', bad_qos) for t, name in (
        (ros_io.TwistStamped, 'twist'), (ros_io.Float64, 'load'), (ros_io.Float64, 'camber')))
        for w in WHEELS}
    twist = ros_io.TwistStamped()
    twist.twist.linear.x, twist.twist.linear.y, twist.twist.angular.y = 15.0, 0.3, 50.0
    valid_twist = serialize_message(twist)
    res = {'crash': None, 'valid_sent': 0, 'valid_ok': 0, 'invalid_sent': 0,
           'invalid_rejected': 0, 'unanswered': 0, 'malformed_sent': 0, 'stale_cycles': 0,
           'stale_ok': 0, 'swaps': 0, 'rss': []}
    futures: list[tuple[object, bool, float]] = []
    swap_times: list[float] = []

    def spin_for(s: float) -> None:
        end = time.monotonic() + s
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=max(0.0, min(0.005, end - time.monotonic())))

    def feed_for(s: float) -> None:
        end = time.monotonic() + s
        while time.monotonic() < end:
            for w in WHEELS:
                pubs[w][0].publish(valid_twist)
                pubs[w][1].publish(ros_io.Float64(data=3500.0))
            spin_for(0.01)

    def warm_swaps() -> None:
        """Build every tire x model of the swaps once, before the measured window.

        Each first build loads that model's compiled step and law kernels (a bounded,
        one-off growth of the RSS, ~1-3 MB per kernel module); the soak measures what
        comes after.
        """
        for tire in TIRES:
            for model in SWAP_MODELS:
                req = SetParameters.Request()
                req.parameters = [Parameter(k, value=v).to_parameter_msg()
                                  for k, v in (('tir_file', tire), ('transient_model', model))]
                fut = client.call_async(req)
                end = time.monotonic() + 60.0
                while not fut.done() and time.monotonic() < end:
                    feed_for(0.05)
                feed_for(1.5)        # the build runs off the executor thread, then swaps

    t0 = time.monotonic()
    try:
        t_start = time.monotonic()
        while not arrivals['fl']:   # the child's start (model build, discovery)
            if child.poll() is not None:
                raise RuntimeError('the node exited at startup')
            if time.monotonic() - t_start > 120:
                raise RuntimeError('no wrench within 120 s')
            for w in WHEELS:
                for p in pubs[w][:2]:
                    p.publish(valid_twist if p is pubs[w][0] else ros_io.Float64(data=3500.0))
            spin_for(0.05)
        assert client.wait_for_service(timeout_sec=30.0)
        if not args.no_swaps and not args.no_warm:
            warm_swaps()
        t0 = time.monotonic()
        t_end = t0 + args.warmup + duration
        period = 1.0 / args.feed_hz
        nxt = dict(feed=t0, valid=t0 + 0.5, invalid=t0 + 2.0, bad=t0 + 1.0, rss=t0,
                   stale=t0 + args.warmup + 10.0)
        stale_until = -1.0
        if args.starve is not None:
            nxt['starve'] = t0
            stopped = False
        while time.monotonic() < t_end:
            now = time.monotonic()
            if child.poll() is not None:
                res['crash'] = f'exit code {child.returncode}'
                break
            if now >= nxt['feed']:
                nxt['feed'] += period
                for w in WHEELS:
                    if w == 'rr' and now < stale_until:
                        continue
                    pubs[w][0].publish(valid_twist)
                    pubs[w][1].publish(ros_io.Float64(data=3500.0))
                    pubs[w][2].publish(ros_io.Float64(data=0.01))
            if now >= nxt['valid']:
                nxt['valid'] += 0.5
                change = _valid_change(rng, not args.no_swaps)
                if 'tir_file' in change or 'transient_model' in change:
                    res['swaps'] += 1
                    swap_times.append(now)
                req = SetParameters.Request()
                req.parameters = [Parameter(k, value=v).to_parameter_msg()
                                  for k, v in change.items()]
                futures.append((client.call_async(req), True, now))
                res['valid_sent'] += 1
            if now >= nxt['invalid']:
                nxt['invalid'] += 2.0
                req = SetParameters.Request()
                bad = rng.choice(INVALID)
                req.parameters = [Parameter(k, value=v).to_parameter_msg()
                                  for k, v in bad.items()]
                futures.append((client.call_async(req), False, now))
                res['invalid_sent'] += 1
            if now >= nxt['bad']:
                nxt['bad'] += 1.0 / args.malformed_hz if not args.no_malformed else math.inf
                topic, data = _malformed(rng, valid_twist)
                w = rng.choice(WHEELS)
                bad_pubs[w][('twist', 'load', 'camber').index(topic)].publish(data)
                res['malformed_sent'] += 1
            if now >= nxt['rss']:
                nxt['rss'] += 5.0
                res['rss'].append((now - t0, _rss_mb(child.pid), res['malformed_sent'],
                                   rejected[-1][1] if rejected else 0))
            if now >= nxt['stale']:
                nxt['stale'] += 10.0
                stale_until = now + 3.0 * TIMEOUT_S
                res['stale_cycles'] += 1
                res.setdefault('stale_windows', []).append((now, stale_until))
            if args.starve is not None and now >= nxt['starve']:
                stopped = not stopped
                child.send_signal(signal.SIGSTOP if stopped else signal.SIGCONT)
                nxt['starve'] = now + 0.1 * ((1.0 - args.starve) if stopped else args.starve)
            spin_for(max(0.0, min(nxt.values()) - time.monotonic()))
        spin_for(1.0)   # the last answers and wrenches
    except Exception as err:
        res['crash'] = res['crash'] or f'{type(err).__name__}: {err}'
    finally:
        for fut, valid, _ in futures:
            if not fut.done():
                res['unanswered'] += 1
                continue
            ok = all(r.successful for r in fut.result().results)
            if valid and ok:
                res['valid_ok'] += 1
            elif not valid and not ok:
                res['invalid_rejected'] += 1
        if args.starve is not None and child.poll() is None:
            child.send_signal(signal.SIGCONT)
        alive = child.poll() is None
        if alive:
            child.send_signal(signal.SIGINT)
        try:
            child.wait(timeout=30)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        log.seek(0)
        err_text = log.read()
        log.close()
        res['stderr_lines'] = err_text.count('\n')
        if not alive and res['crash'] is None:
            res['crash'] = f'exit code {child.returncode}'
        res['exit_code'] = child.returncode
        res['traceback'] = 'Traceback' in err_text
        res['unreadable_logged'] = 'unreadable' in err_text
        res['stderr_tail'] = err_text[-2000:]
        node.destroy_node()
        bad_node.destroy_node()
        rclpy.try_shutdown(context=bad_ctx)
        rclpy.try_shutdown()
    res['rejected'] = [(t - t0, k) for t, k in rejected]
    n = min(len(arrivals['rr']), len(rr_fz))
    rr = np.column_stack([np.frombuffer(arrivals['rr'], dtype=float)[:n],
                          np.frombuffer(rr_fz, dtype=float)[:n]])
    _summarise(res, arrivals, rr, swap_times, t0 + args.warmup, args)
    return res


def _summarise(res: dict, arrivals: dict, rr_fz: np.ndarray, swap_times: list, t_meas: float,
               args: argparse.Namespace) -> None:
    """Derive rates, periods, stale checks and the RSS slope (into `res`)."""
    a = np.frombuffer(arrivals['fl'], dtype=float)
    a = a[a >= t_meas]
    if a.size > 2:
        span = a[-1] - a[0]
        res['rate'] = (a.size - 1) / span / args.rate_hz
        win = [np.sum((a >= s) & (a < s + 10.0)) / 10.0 / args.rate_hz
               for s in np.arange(a[0], a[-1] - 10.0, 5.0)]
        res['rate_min_10s'] = float(min(win)) if win else res['rate']
        d = np.diff(a) * 1e3
        res['period_ms'] = {'p50': float(np.percentile(d, 50)),
                            'p99.9': float(np.percentile(d, 99.9)), 'max': float(d.max())}
        stalls = [float(d[(a[1:] >= s) & (a[1:] < s + 1.0)].max(initial=0.0))
                  for s in swap_times if s >= t_meas]
        res['swap_stall_ms'] = {'n': len(stalls), 'max': max(stalls, default=0.0),
                                'median': float(np.median(stalls)) if stalls else 0.0}
    fz = rr_fz
    for start, end in res.pop('stale_windows', []):
        during = fz[(fz[:, 0] > start + 2 * TIMEOUT_S) & (fz[:, 0] < end), 1]
        after = fz[(fz[:, 0] > end + 0.5) & (fz[:, 0] < end + 2.0), 1]
        if during.size and after.size and np.all(during == 0.0) and np.any(after > 0.0):
            res['stale_ok'] += 1
    _summarise_rejected(res, args)
    duration = args.seconds if args.seconds is not None else 60.0 * args.minutes
    t_from = max(args.warmup, min(args.rss_from, args.warmup + duration / 2.0))
    rss = [(t, m) for t, m, *_ in res['rss'] if t >= t_from]
    if len(rss) >= 2:
        t, m = np.array(rss).T
        slope = float(np.polyfit(t, m, 1)[0]) * 60.0 if len(rss) > 2 else (
            (m[-1] - m[0]) / (t[-1] - t[0]) * 60.0)
        res['rss_mb'] = {'from_s': float(t[0]), 'first': float(m[0]), 'last': float(m[-1]),
                         'max': float(m.max()), 'growth': float(m[-1] - m[0]),
                         'slope_mb_per_min': slope}


def _summarise_rejected(res: dict, args: argparse.Namespace) -> None:
    """Rejected inputs (the node's /diagnostics count) per half and per 30 s window.

    Every malformed payload must reach the node and be rejected: the count must rise in
    every window, to the end (a sender that stops delivering shows as a flat tail).
    """
    rej = [(t, k) for t, k in res['rejected'] if t >= args.warmup]
    if len(rej) < 2:
        return
    t, k = np.array(rej, dtype=float).T
    mid = (t[0] + t[-1]) / 2.0
    k_mid = float(np.interp(mid, t, k))
    edges = np.arange(t[0], t[-1] - 29.999, 30.0)
    win = [float(np.interp(e + 30.0, t, k) - np.interp(e, t, k)) for e in edges]
    res['rejected_counts'] = {
        'total': int(k[-1]), 'first_half': int(k_mid - k[0]), 'second_half': int(k[-1] - k_mid),
        'min_per_30s': min(win) if win else math.nan,
        'expected_per_30s': 0.0 if args.no_malformed else 30.0 * args.malformed_hz}


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print the numbers; 1 on a crash."""
    args = _parser().parse_args(argv)
    res = run(args)
    print(f"soak: {res['valid_sent']} valid changes ({res['valid_ok']} accepted, "
          f"{res['swaps']} tire/model swaps), {res['invalid_sent']} invalid "
          f"({res['invalid_rejected']} rejected), {res['unanswered']} unanswered, "
          f"{res['malformed_sent']} malformed payloads, stale cycles "
          f"{res['stale_ok']}/{res['stale_cycles']} ok")
    if 'rate' in res:
        p = res['period_ms']
        print(f"rate {res['rate']:.2%} (slowest 10 s: {res['rate_min_10s']:.2%}; target "
              f"{TARGETS['rate']:.1%}); fl wrench arrival period p50 {p['p50']:.2f} ms, "
              f"p99.9 {p['p99.9']:.2f} ms, max {p['max']:.2f} ms")
        s = res['swap_stall_ms']
        print(f"live tir_file/transient_model swaps: {s['n']}, longest arrival gap within 1 s "
              f"after one: median {s['median']:.2f} ms, max {s['max']:.2f} ms")
    every = max(1, len(res['rss']) // 60)   # at most ~60 lines
    for k, (t, m, sent, rej) in enumerate(res['rss']):
        if k % every == 0 or k == len(res['rss']) - 1:
            print(f'  t={t:7.1f} s  RSS {m:8.2f} MB  malformed sent {sent:6d}  rejected {rej:6d}')
    if 'rss_mb' in res:
        r = res['rss_mb']
        print(f"RSS from t={r['from_s']:.0f} s: {r['first']:.2f} -> {r['last']:.2f} MB "
              f"(growth {r['growth']:+.2f} MB, "
              f"slope {r['slope_mb_per_min']:+.4f} MB/min = "
              f"{r['slope_mb_per_min'] * 30:+.2f} MB/30 min; target "
              f"{TARGETS['rss_growth_mb_per_30min']} MB/30 min)")
    if 'rejected_counts' in res:
        r = res['rejected_counts']
        print(f"rejected inputs (node): {r['total']} in all, {r['first_half']} in the first half "
              f"and {r['second_half']} in the second half of the measurement, at least "
              f"{r['min_per_30s']:.0f} in every 30 s window ({r['expected_per_30s']:.0f} sent)")
    print(f"crash: {res['crash'] or 'none'}; exit code {res['exit_code']}; traceback in "
          f"stderr: {res['traceback']}; node log {res.get('stderr_lines', 0)} lines")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1, default=float))
    return 1 if res['crash'] or res['traceback'] else 0


if __name__ == '__main__':
    sys.exit(main())
