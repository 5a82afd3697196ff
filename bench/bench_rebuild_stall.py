# ruff: noqa: TID251  (a ROS benchmark: it runs the node in-process)
"""How long the step loop stalls during a live ``tir_file`` change (issue 12).

Runs the tire node in this process (4 wheels, 1 kHz, contact mass, EventsExecutor on the
main thread, inputs set directly at 100 Hz by a timer of the same executor), freezes the
start-up heap as ``tire_node`` does (``rebuild.freeze_heap``; ``--no-freeze`` to compare)
and records the time of every timer callback. It sets ``tir_file`` from a callback of the
executor thread (as the parameter service would) every ``--every`` seconds, cycling through
the test tires (test/data/tir, one new tire per change: each is a cold build, its
specialised kernels generated and compiled; ``--warm`` builds each once beforehand, then
measures the changes back to tires already used).

For each change: the longest interval between two timer callbacks from the request until
the new model is in (+ 0.1 s), in step periods. The baseline is measured in the same run,
interleaved: the callback intervals in the quiet windows between the changes (from 0.2 s
after a model is in to the next request) and before the first. Printed: the stall in
periods, its excess over the baseline maximum and its ratio to it. It also times what the
same change costs when done on the executor thread (read + build: the stall before the
builds moved off that thread) and a few light changes. ``--json PATH`` writes the numbers
(test/ros/test_node_stall.py). Target: <= 3 periods at 1 kHz. Not collected by pytest.
Example: ``python bench/bench_rebuild_stall.py``.
"""

import argparse
import json
import logging
import os
from pathlib import Path
import random
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TIRES = sorted(str(p) for p in (ROOT / 'test' / 'data' / 'tir').glob('*.tir'))
WHEELS = ['fl', 'fr', 'rl', 'rr']


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--baseline', type=float, default=3.0, help='quiet window first [s]')
    p.add_argument('--changes', type=int, default=len(TIRES), help='tir_file changes')
    p.add_argument('--every', type=float, default=1.0, help='interval of the changes [s]')
    p.add_argument('--model', default='contact_mass')
    p.add_argument('--warm', action='store_true',
                   help='build every tire once before measuring (changes to tires used before)')
    p.add_argument('--no-freeze', action='store_true', help='no rebuild.freeze_heap()')
    p.add_argument('--no-extras', action='store_true',
                   help='skip the on-thread and light-change timings')
    p.add_argument('--json', default=None, help='write the results here')
    return p


def _spin_until(ex, cond, timeout_s: float) -> bool:
    end = time.perf_counter() + timeout_s
    while time.perf_counter() < end:
        if cond():
            return True
        ex.spin_once(timeout_sec=0.01)
    return cond()


def main(argv: list[str] | None = None) -> int:
    """Run the measurement and print it."""
    args = _parser().parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    logging.getLogger('pac2002_ros').setLevel(logging.ERROR)   # .tir default-key warnings
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from pac2002_ros import ros_params
    from pac2002_ros.node import TireNode
    from pac2002_ros.rebuild import freeze_heap

    rclpy.init()
    node = TireNode(parameter_overrides=[
        Parameter('wheels', value=WHEELS), Parameter('transient_model', value=args.model),
        Parameter('input_timeout', value=0.0)])
    node.get_logger().set_level(40)   # errors only
    ex = EventsExecutor()
    ex.add_node(node)
    tires = [TIRES[k % len(TIRES)] for k in range(args.changes)]
    if args.warm:   # every tire built once: its kernels cached (not measured)
        for path in dict.fromkeys(tires):
            node.set_parameters([Parameter('tir_file', value=path)])
            assert _spin_until(ex, lambda: not node.rebuilding, 120.0)
    frozen = 0 if args.no_freeze else freeze_heap()
    times: list[float] = []
    changes: list[tuple[float, float]] = []     # (request time, model in)
    state = {'k': 0, 'asked': None}
    inner = node._step

    def step() -> None:
        now = time.perf_counter()
        times.append(now)
        if state['asked'] is not None and not node.rebuilding:
            changes.append((state['asked'], now))
            state['asked'] = None
        inner()
    node._step = step

    def feed() -> None:
        inp = node._inputs
        for i in range(len(WHEELS)):
            inp.set_twist(i, 15.0, 0.3, 50.0, 0.0, node._rx_ns)
            inp.set_load(i, 3500.0, node._rx_ns)
    node.create_timer(0.01, feed)

    def change() -> None:
        if state['asked'] is not None or state['k'] >= len(tires):
            return
        if time.perf_counter() < t_first:
            return
        state['asked'] = time.perf_counter()
        node.set_parameters([Parameter('tir_file', value=tires[state['k']])])
        state['k'] += 1
    t0 = time.perf_counter()
    t_first = t0 + args.baseline
    node.create_timer(args.every, change)
    end = t_first + args.every * (len(tires) + 2) + 60.0
    while time.perf_counter() < end and len(changes) < len(tires):
        ex.spin_once(timeout_sec=0.1)
    _spin_until(ex, lambda: False, 0.3)   # the last window
    t = np.array(times)
    h = node._period_ns * 1e-9
    iv = np.diff(t) / h                       # interval ending at t[1:] [periods]
    quiet = (t[1:] > t0 + 1.0) & (t[1:] < t_first)
    for k, (_, done) in enumerate(changes):
        nxt = changes[k + 1][0] if k + 1 < len(changes) else t[-1]
        quiet |= (t[1:] > done + 0.2) & (t[1:] < nxt)
    base = iv[quiet]
    res = {'periods_ms': h * 1e3, 'wheels': len(WHEELS), 'model': args.model,
           'warm': args.warm, 'frozen_objects': frozen, 'baseline_n': int(base.size),
           'baseline_p999': float(np.percentile(base, 99.9)), 'baseline_max': float(base.max()),
           'changes': []}
    print(f'{len(WHEELS)} wheels, {node.config.rate_hz:g} Hz, {args.model}; period '
          f'{h * 1e3:g} ms; {"warm" if args.warm else "cold"} tires; start-up heap '
          f'{"not frozen" if args.no_freeze else f"frozen ({frozen} objects)"}')
    print(f"baseline, same run ({base.size} callback intervals in the quiet windows): p99.9 "
          f"{res['baseline_p999']:.2f} periods, max {res['baseline_max']:.2f} periods")
    for (asked, done), path in zip(changes, tires, strict=False):
        sel = iv[(t[1:] > asked) & (t[1:] <= done + 0.1)]
        worst = float(sel.max()) if sel.size else 0.0   # no callback in between: none late
        res['changes'].append({'tire': Path(path).name, 'build_ms': (done - asked) * 1e3,
                               'stall': worst})
        print(f'  -> {Path(path).name:36s} model in after {(done - asked) * 1e3:7.1f} ms, '
              f'longest interval {worst:6.2f} periods')
    stalls = np.array([c['stall'] for c in res['changes']])
    res['stall_max'] = float(stalls.max())
    res['stall_median'] = float(np.median(stalls))
    res['excess_max'] = res['stall_max'] - res['baseline_max']
    res['ratio_max'] = res['stall_max'] / res['baseline_max']
    print(f"longest interval during a live tir_file change: median {res['stall_median']:.2f}, "
          f"max {res['stall_max']:.2f} periods (target <= 3); baseline max "
          f"{res['baseline_max']:.2f}: excess {res['excess_max']:+.2f} periods, ratio "
          f"{res['ratio_max']:.2f}")
    if not args.no_extras:
        _extras(node, ros_params, Parameter, h)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))
    ex.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def _extras(node, ros_params, Parameter, h: float) -> None:
    """Print what a tir_file change costs on the executor thread, and light changes."""
    cfg = node.config
    costs = []
    for k in range(3):
        s = time.perf_counter()
        cand = ros_params.apply(cfg, [Parameter('tir_file', value=TIRES[k % 2])])
        node._build_model(cand)
        costs.append((time.perf_counter() - s) / h)
    print(f'the same change on the executor thread (a tire used before): read + build '
          f'{np.median(costs):.1f} periods (median of 3)')
    for name, values in (('scaling.LMUY', (0.8, 0.9)), ('fl.mu', (0.5, 0.7)),
                         ('scaling.LKY', (1.1, 0.9))):
        cost = []
        for k in range(20):
            s = time.perf_counter()
            node.set_parameters([Parameter(name, value=values[k % 2])])
            cost.append((time.perf_counter() - s) * 1e3)
        print(f'live {name} change on the executor thread (whole set_parameters): median '
              f'{np.median(cost):.2f} ms, max {np.max(cost):.2f} ms')


if __name__ == '__main__':
    sys.exit(main())
