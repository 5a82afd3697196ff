"""Benchmark of the tire node: 4 wheels at 1 kHz over real DDS, fed by a publisher.

Starts ``python -m pac2002_ros.node`` in a child process (its own CPU account), feeds it from
this process (W/twist, W/load and W/camber of every wheel at ``--feed-hz``) and records the
wrenches.
Prints, over the measuring window (after ``--warmup``):

* achieved step rate: wrenches per second of wheel ``fl`` / rate_hz (the node publishes one
  wrench per wheel per model step, stamped on the step grid);
* step-period jitter: p50 / p99 / max of the intervals between the arrivals of consecutive
  ``fl`` wrenches here (timer jitter plus delivery; a late timer callback shows as a long
  interval followed by a catch-up burst of short ones);
* node CPU: user + system time of the child process (/proc/<pid>/stat) / wall time;
* input -> wrench latency p50 / p99: each load message carries a distinct Fz; the latency is
  the time from its publication to the arrival of the first wrench with that Fz (it includes
  the wait for the next step, 0..1/rate_hz).

Targets (issue 4): rate >= 99.5 %, CPU <= 30 % of one core, latency p99 <= 2 ms.

Also printed: the start time (child spawned -> first wrench here; with ``--fresh-cache`` the
compiled kernels start from an empty cache: the first start of a machine).

``--compare`` (issue 9) runs the node and then the ``--baseline`` node in the same run and
prints the issue-9 targets as differences to that baseline: node CPU - baseline CPU <= 8 % of
one core, rate >= 99.5 %, latency p99 <= baseline p99 + 1 ms.  ``--mu-every S`` changes
``W.mu`` of all wheels every S seconds through the parameter service during the window
(road transitions running all the time).  ``--together`` runs each pair at the same time
instead (the baseline in the namespace ``/base``, both fed the same messages by one feeder):
on a shared machine both then see the same load, and the paired differences scatter far
less than alternating runs (+8.5..+10.2 % against -2..+11 % in this session's runs); the
latencies include the feeder serving both.  ``--profile`` runs the node with its callbacks
timed from outside (the TireNode methods wrapped at run time in the child; node.py is not
modified) and prints where the node's CPU goes: model step, publish, timer glue (the timer
callback minus those two), take/parse (subscription callbacks) and the rest (rclpy's C++
executor, timer dispatch, DDS, GC); the timing itself costs a little CPU.

``--baseline`` runs, instead of the tire node, a bare rclpy node with the same topics, QoS,
executor and 1 kHz timer that publishes the wrenches without any model or node logic (the
load echoed in Fz): the rclpy / DDS floor on this machine, to compare the node's CPU with.
Not collected by pytest. Example: ``python bench/bench_node.py --duration 10``.
"""

import argparse
import os
from pathlib import Path
import random
import subprocess
import sys
import time

import numpy as np

WHEELS = ('fl', 'fr', 'rl', 'rr')
TARGETS = {'rate': 0.995, 'cpu': 30.0, 'latency_p99_ms': 2.0}


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time [s] of process `pid` (Linux /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--duration', type=float, default=30.0, help='measuring window [s]')
    p.add_argument('--warmup', type=float, default=3.0, help='ignored start [s]')
    p.add_argument('--rate-hz', type=float, default=1000.0, help='node rate_hz')
    p.add_argument('--feed-hz', type=float, default=1000.0, help='input publish rate [Hz]')
    p.add_argument('--model', default='contact_mass', help='transient_model')
    p.add_argument('--tir', default='', help='tir_file (default: the packaged tire)')
    p.add_argument('--executor', default='events', choices=('events', 'single'))
    p.add_argument('--slip-decimation', type=int, default=None,
                   help='node slip_decimation (default: the node default)')
    p.add_argument('--baseline', action='store_true',
                   help='measure a bare rclpy node with the same topics instead (the floor)')
    p.add_argument('--compare', action='store_true',
                   help='node, then baseline, in one run: print the issue-9 differences')
    p.add_argument('--together', action='store_true',
                   help='as --compare, but node and baseline run at the same time (the '
                        'baseline in /base, fed the same messages): both see the same '
                        'machine load')
    p.add_argument('--repeat', type=int, default=1,
                   help='with --compare / --together: this many node/baseline pairs, median '
                        'difference')
    p.add_argument('--mu-every', type=float, default=0.0,
                   help='set W.mu of every wheel every this many seconds (0: never)')
    p.add_argument('--fresh-cache', action='store_true',
                   help='empty compiled-kernel cache for the node (first-start time)')
    p.add_argument('--profile', action='store_true',
                   help='sample where the node spends its time (adds overhead)')
    p.add_argument('--turn-slip', action='store_true', help='node turn_slip:=true')
    p.add_argument('--serve-baseline', action='store_true', help=argparse.SUPPRESS)
    p.add_argument('--namespace', default='', help=argparse.SUPPRESS)
    p.add_argument('--serve-profiled', default='', help=argparse.SUPPRESS)
    return p


_TIMED = {'_on_timer': 'timer', '_step_rows': 'model', '_publish': 'publish'}
_TAKE = ('_twist_cb', '_load_cb', '_camber_cb', '_deflection_cb')


def _serve_profiled(out_path: str, node_argv: list[str]) -> int:
    """Run the tire node here with its callbacks timed from outside (CPU time of the thread).

    Wraps, on the TireNode class (node.py is not modified), the timer callback, the model
    step, the publishing and the subscription callbacks (message take + parse + hold) with
    ``time.thread_time`` counters, written to ``out_path`` as JSON every 500 timer ticks.
    Methods that do not exist (a renamed node) are skipped.
    """
    import functools
    import json

    from pac2002_ros import node as tire_node

    cpu = dict.fromkeys((*_TIMED.values(), 'take'), 0.0)
    calls = {'ticks': 0}
    clock = time.thread_time

    def timed(fn, key):
        @functools.wraps(fn)
        def wrapper(*a, **k):
            t0 = clock()
            try:
                return fn(*a, **k)
            finally:
                cpu[key] += clock() - t0
                if key == 'timer':
                    calls['ticks'] += 1
                    calls.setdefault('t_first', time.monotonic())
                    calls['t_last'] = time.monotonic()
                    if calls['ticks'] % 500 == 0:
                        Path(out_path).write_text(json.dumps({**cpu, **calls}))
        return wrapper

    def timed_factory(factory):
        @functools.wraps(factory)
        def make(self, *a, **k):
            return timed(factory(self, *a, **k), 'take')
        return make

    cls = tire_node.TireNode
    for name, key in _TIMED.items():
        if hasattr(cls, name):
            setattr(cls, name, timed(getattr(cls, name), key))
    for name in _TAKE:
        if hasattr(cls, name):
            setattr(cls, name, timed_factory(getattr(cls, name)))
    try:
        return tire_node.main(['tire_node', *node_argv])
    finally:
        Path(out_path).write_text(json.dumps({**cpu, **calls}))


def _serve_baseline(rate_hz: float, namespace: str = '') -> int:
    """Serve the --baseline child: same subscriptions, timer and publishers, no model or logic."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node

    from pac2002_ros import ros_io

    rclpy.init()
    node = Node('tire_node', namespace=namespace or None)
    out = ros_io.WheelOutputs([f'{w}_contact' for w in WHEELS])
    fz = [0.0] * len(WHEELS)
    pubs = [node.create_publisher(ros_io.WrenchStamped, f'{w}/wrench', ros_io.OUTPUT_QOS)
            for w in WHEELS]

    def on_load(i):
        def cb(data: bytes) -> None:
            fz[i] = ros_io.parse_float64(data)
        return cb

    for i, w in enumerate(WHEELS):
        node.create_subscription(ros_io.TwistStamped, f'{w}/twist', ros_io.parse_twist,
                                 ros_io.INPUT_QOS, raw=True)
        node.create_subscription(ros_io.Float64, f'{w}/load', on_load(i), ros_io.INPUT_QOS,
                                 raw=True)
        node.create_subscription(ros_io.Float64, f'{w}/camber', ros_io.parse_float64,
                                 ros_io.INPUT_QOS, raw=True)

    def tick() -> None:
        sec, nsec = divmod(node.get_clock().now().nanoseconds, 1_000_000_000)
        for i, p in enumerate(pubs):
            p.publish(out.fill_wrench(i, sec, nsec, 0.0, 0.0, fz[i], 0.0, 0.0, 0.0))

    node.create_timer(1.0 / rate_hz, tick)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.5)
    except Exception:   # shutdown by SIGTERM / SIGINT
        pass
    return 0


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    return env


def _start_node(args: argparse.Namespace, env: dict[str, str], namespace: str = ''
                ) -> subprocess.Popen:
    if args.baseline:
        return subprocess.Popen([sys.executable, __file__, '--serve-baseline', '--rate-hz',
                                 str(args.rate_hz), '--namespace', namespace], env=env)
    if namespace:
        raise ValueError('the tire node runs at the root namespace here')
    node_args = ['--executor', args.executor, '--ros-args', '--log-level', 'warn',
           '-p', f'wheels:=[{",".join(WHEELS)}]', '-p', f'rate_hz:={args.rate_hz}',
           '-p', f'transient_model:={args.model}', '-p', 'input_timeout:=1.0']
    if args.tir:
        node_args += ['-p', f'tir_file:={args.tir}']
    if args.slip_decimation is not None:
        node_args += ['-p', f'slip_decimation:={args.slip_decimation}']
    if args.turn_slip:
        node_args += ['-p', 'turn_slip:=true']
    if args.profile:
        cmd = [sys.executable, __file__, '--serve-profiled', args.profile_out, '--', *node_args]
    else:
        cmd = [sys.executable, '-m', 'pac2002_ros.node', *node_args]
    return subprocess.Popen(cmd, env=env)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the numbers; 0 when every target is met, else 1."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--serve-profiled' in argv:           # the profiled child; after -- the node's args
        i = argv.index('--serve-profiled')
        return _serve_profiled(argv[i + 1], argv[argv.index('--') + 1:])
    args = _parser().parse_args(argv)
    if args.serve_baseline:
        return _serve_baseline(args.rate_hz, args.namespace)
    if args.compare or args.together:
        pairs = []
        base_args = argparse.Namespace(**{**vars(args), 'baseline': True, 'profile': False,
                                          'mu_every': 0.0})
        for _ in range(max(args.repeat, 1)):
            if args.together:                    # both at once, one feed: the same load
                node, base = _measure_all([args, base_args])
            else:                                # node and baseline alternate
                node, base = _measure(args), _measure(base_args)
            pairs.append((node, base))
        return _compare(pairs)
    return _measure(args)['code']


class _Target:
    """One node under measurement: its child process, topic prefix and what arrived from it."""

    def __init__(self, args: argparse.Namespace, child: subprocess.Popen, prefix: str) -> None:
        self.args, self.child, self.prefix = args, child, prefix
        self.sent: dict[float, float] = {}      # Fz value -> publish time (wheel fl)
        self.stamps: list[int] = []             # wrench stamps of wheel fl [ns]
        self.arrivals: list[float] = []         # their arrival times here [s]
        self.latency: list[float] = []
        self.seen: set[float] = set()
        self.start_s = float('nan')
        self.cpu = (0.0, 0.0)

    def on_wrench(self, t: float, stamp: int, fz: float) -> None:
        self.stamps.append(stamp)
        self.arrivals.append(t)
        if fz in self.sent and fz not in self.seen:
            self.seen.add(fz)
            self.latency.append(t - self.sent[fz])


def _measure(args: argparse.Namespace) -> dict:
    """One run of the node (or baseline) against the feeder; returns the measured numbers."""
    return _measure_all([args])[0]


def _measure_all(runs: list[argparse.Namespace]) -> list[dict]:
    """Run the nodes of `runs` at the same time against one feeder; their numbers, in order.

    The first runs at the root namespace; a second (the baseline of ``--together``) in
    ``/base``, fed the same messages at the same times.
    """
    import tempfile

    args = runs[0]
    for a in runs:
        a.profile_out = ''
    tmp = tempfile.TemporaryDirectory()
    if args.profile:
        args.profile_out = str(Path(tmp.name) / 'profile.json')
    env = _env()
    if args.fresh_cache:
        env['PAC2002_CACHE_DIR'] = str(Path(tmp.name) / 'kernels')
    os.environ.update({k: env[k] for k in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_DOMAIN_ID')})
    # A ROS client by nature (ruff.toml allows ROS only in the package's ROS modules).
    from geometry_msgs.msg import TwistStamped, WrenchStamped
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from std_msgs.msg import Float64

    t_spawn = time.monotonic()
    targets = [_Target(a, _start_node(a, env, ns), f'{ns}/' if ns else '')
               for a, ns in zip(runs, ('', 'base'), strict=False)]
    rclpy.init()
    node = Node('bench_feeder')
    pfx = [t.prefix for t in targets]
    twist_pubs = [node.create_publisher(TwistStamped, f'{p}{w}/twist', qos_profile_sensor_data)
                  for p in pfx for w in WHEELS]
    load_pubs = [node.create_publisher(Float64, f'{p}{w}/load', 10) for p in pfx for w in WHEELS]
    camber_pubs = [node.create_publisher(Float64, f'{p}{w}/camber', 10)
                   for p in pfx for w in WHEELS]
    camber = Float64()
    camber.data = 0.01
    state = {'k': 0, 'measure': False}
    twist = TwistStamped()
    twist.twist.linear.x, twist.twist.linear.y = 20.0, 0.4
    twist.twist.angular.y = 20.0 / 0.31
    load = Float64()

    def feed() -> None:
        k = state['k'] = state['k'] + 1
        fz = 4000.0 + 0.001 * (k % 1_000_000)
        twist.header.stamp = node.get_clock().now().to_msg()
        for p in twist_pubs:
            p.publish(twist)
        for p in camber_pubs:
            p.publish(camber)
        load.data = fz
        t = time.perf_counter()
        for p in load_pubs:
            p.publish(load)
        if state['measure']:
            for tg in targets:
                tg.sent[fz] = t

    def on_wrench(tg: _Target):
        def cb(m: WrenchStamped) -> None:
            t = time.perf_counter()
            if tg.start_s != tg.start_s:    # NaN: the first wrench
                tg.start_s = time.monotonic() - t_spawn
            if state['measure']:
                tg.on_wrench(t, m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec,
                             m.wrench.force.z)
        return cb

    for tg in targets:
        node.create_subscription(WrenchStamped, f'{tg.prefix}fl/wrench', on_wrench(tg), 100)
    node.create_timer(1.0 / args.feed_hz, feed)
    executor = EventsExecutor()
    executor.add_node(node)
    mu_client = None
    if args.mu_every > 0.0 and not args.baseline:
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters
        mu_client = node.create_client(SetParameters, '/tire_node/set_parameters')

        def change_mu() -> None:
            if not state['measure'] or not mu_client.service_is_ready():
                return
            state['mu'] = 0.7 if state.get('mu', 1.0) == 1.0 else 1.0
            req = SetParameters.Request()
            req.parameters = [Parameter(name=f'{w}.mu', value=ParameterValue(
                type=ParameterType.PARAMETER_DOUBLE, double_value=state['mu']))
                for w in WHEELS]
            mu_client.call_async(req)
            state['mu_changes'] = state.get('mu_changes', 0) + 1
        node.create_timer(args.mu_every, change_mu)

    def up(tg: _Target) -> bool:
        return (node.count_subscribers(f'{tg.prefix}fl/load') > 0
                and node.count_publishers(f'{tg.prefix}fl/wrench') > 0)

    try:
        end = time.monotonic() + 120.0      # a first start may compile kernels
        while not all(up(tg) for tg in targets):
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() > end or any(tg.child.poll() is not None for tg in targets):
                print('bench: the node did not come up', file=sys.stderr)
                return [{'code': 2}] * len(targets)
        t_end = time.monotonic() + args.warmup
        while time.monotonic() < t_end or any(tg.start_s != tg.start_s for tg in targets):
            if time.monotonic() > t_end + 120.0:
                print('bench: no wrench arrived', file=sys.stderr)
                return [{'code': 2}] * len(targets)
            executor.spin_once(timeout_sec=0.05)
        state['measure'] = True
        cpu0, wall0 = [_cpu_seconds(tg.child.pid) for tg in targets], time.monotonic()
        while time.monotonic() < wall0 + args.duration:
            executor.spin_once(timeout_sec=0.05)
        cpu1, wall1 = [_cpu_seconds(tg.child.pid) for tg in targets], time.monotonic()
        state['measure'] = False
    finally:
        for tg in targets:
            tg.child.terminate()
        for tg in targets:
            try:
                tg.child.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                tg.child.kill()   # rclpy may swallow SIGTERM
                tg.child.wait()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    out = []
    for tg, c0, c1 in zip(targets, cpu0, cpu1, strict=True):
        a = tg.args
        res = _report(a, np.array(tg.stamps, dtype=np.int64), np.array(tg.arrivals),
                      np.array(tg.latency), 100.0 * (c1 - c0) / (wall1 - wall0))
        res['start_s'] = tg.start_s
        print(f'  start           {res["start_s"]:9.2f} s  (spawn -> first wrench'
              f'{", empty kernel cache" if a.fresh_cache else ""})')
        if a.mu_every > 0.0 and not a.baseline:
            print(f'  W.mu changes    {state.get("mu_changes", 0):9d}  (every {a.mu_every:g} s)')
        if a.profile:
            _print_profile(a.profile_out, res.get('cpu', 0.0), a.rate_hz)
        out.append(res)
    tmp.cleanup()
    return out


def _print_profile(path: str, cpu_pct: float, rate_hz: float) -> None:
    import json

    try:
        c = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        print('  where           (no profile written)')
        return
    ticks = c.get('ticks', 0) or 1
    span = c.get('t_last', 0.0) - c.get('t_first', 0.0)
    span = span if span > 0.0 else ticks / rate_hz
    glue = c['timer'] - c['model'] - c['publish']

    def pct(x: float) -> str:
        return f'{100.0 * x / span:5.1f} %'
    rest = cpu_pct - 100.0 * (c['timer'] + c['take']) / span
    print(f'  where (CPU, % of one core, {ticks} timer ticks in {span:.1f} s): '
          f'model {pct(c["model"])}, '
          f'publish {pct(c["publish"])}, timer glue {pct(glue)}, take/parse '
          f'{pct(c["take"])}, rest (rclpy C++, executor, DDS, GC) {rest:5.1f} %; '
          f'model per tick {1e6 * c["model"] / ticks:.1f} us')


def _compare(pairs: list[tuple[dict, dict]]) -> int:
    """Print the issue-9 targets as differences to the baseline measured in the same run.

    With several (node, baseline) pairs (``--repeat``): the median of the paired differences
    (the CPU difference of one pair moves by several % of a core on a shared VM) and the
    worst rate.
    """
    if any(n['code'] == 2 or b['code'] == 2 for n, b in pairs):
        return 2
    d_cpus = [n['cpu'] - b['cpu'] for n, b in pairs]
    d_lats = [n['l99_ms'] - b['l99_ms'] for n, b in pairs]
    d_cpu, d_lat = float(np.median(d_cpus)), float(np.median(d_lats))
    frac = min(n['frac'] for n, _ in pairs)
    ok = d_cpu <= 8.0 and frac >= TARGETS['rate'] and d_lat <= 1.0
    runs = (f' (median of {len(pairs)} pairs: '
            + ', '.join(f'{d:+.1f}' for d in d_cpus) + ')') if len(pairs) > 1 else ''
    print('issue 9 (node vs baseline, same run; a shared machine adds noise):')
    print(f'  CPU node - baseline  {d_cpu:7.1f} % of one core  (target <= 8 %){runs}')
    print(f'  rate                 {100 * frac:7.2f} %  (target >= 99.5 %)')
    print(f'  latency p99 - base   {d_lat:7.3f} ms  (target <= 1 ms)')
    print('  issue 9 targets met' if ok else '  ISSUE 9 TARGET MISSED')
    return 0 if ok else 1


def _report(args: argparse.Namespace, stamps: np.ndarray, arrivals: np.ndarray,
            latency: np.ndarray, cpu: float) -> dict:
    if stamps.size < 3:
        print(f'bench: too few wrenches ({stamps.size})', file=sys.stderr)
        return {'code': 2}
    if latency.size == 0:   # no wrench carried a fed load (e.g. a model without Fz output)
        latency = np.array([np.inf])
    period = np.diff(arrivals)
    rate = (stamps.size - 1) / ((stamps[-1] - stamps[0]) * 1e-9)
    gaps = int(np.count_nonzero(np.diff(stamps) != round(1e9 / args.rate_hz)))
    frac = rate / args.rate_hz
    p50, p99, pmax = (np.percentile(period, 50), np.percentile(period, 99), period.max())
    l50, l99 = np.percentile(latency, 50), np.percentile(latency, 99)
    what = ('BASELINE (bare rclpy node, no model)' if args.baseline else
            f'model {args.model}, executor {args.executor}')
    print(f'tire node bench: {len(WHEELS)} wheels, rate_hz {args.rate_hz:g}, {what}, '
          f'feed {args.feed_hz:g} Hz, {args.duration:g} s')
    print(f'  step rate       {rate:9.2f} Hz  ({100 * frac:.2f} % of {args.rate_hz:g}; '
          f'target >= {100 * TARGETS["rate"]:.1f} %)')
    print(f'  step period     p50 {1e3 * p50:.3f} ms  p99 {1e3 * p99:.3f} ms  '
          f'max {1e3 * pmax:.3f} ms  (arrivals; {gaps} gaps in the stamp grid)')
    print(f'  node CPU        {cpu:9.1f} %  (target <= {TARGETS["cpu"]:g} %)')
    print(f'  input->wrench   p50 {1e3 * l50:.3f} ms  p99 {1e3 * l99:.3f} ms  '
          f'(target p99 <= {TARGETS["latency_p99_ms"]:g} ms; n = {latency.size})')
    ok = frac >= TARGETS['rate'] and cpu <= TARGETS['cpu'] and \
        1e3 * l99 <= TARGETS['latency_p99_ms']
    print('  all targets met' if ok else '  TARGET MISSED')
    return {'code': 0 if ok else 1, 'cpu': cpu, 'frac': frac, 'l99_ms': 1e3 * l99}


if __name__ == '__main__':
    sys.exit(main())
