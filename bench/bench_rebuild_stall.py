# ruff: noqa: TID251  (a ROS benchmark: it runs the node in-process)
"""How long the step loop stalls during a live ``tir_file`` change (issue 12).

Runs the tire node in this process (4 wheels, 1 kHz, contact mass, EventsExecutor on the
main thread, inputs set directly at 100 Hz by a timer of the same executor) and records the
time of every timer callback. After a quiet baseline window, it sets ``tir_file`` from a
callback of the executor thread (as the parameter service would) every ``--every`` seconds,
alternating between two tires, and reports for each change the longest interval between two
timer callbacks from the request until the new model is in (+ 0.1 s), in step periods, next
to the baseline's p99.9 and maximum. It also times, for comparison, what the same change
costs when done on the executor thread (read the file + build the model): the stall the
node had before the builds moved off that thread. Target: <= 3 periods at 1 kHz on a quiet
machine. Not collected by pytest. Example: ``python bench/bench_rebuild_stall.py``.
"""

import argparse
import os
from pathlib import Path
import random
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TIRES = [str(ROOT / 'test' / 'data' / 'tir' / n) for n in (
    'MagicFormula52_Parameters.tir', 'HMMWV_Pac02Tire.tir')]
WHEELS = ['fl', 'fr', 'rl', 'rr']


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--baseline', type=float, default=3.0, help='quiet window [s]')
    p.add_argument('--changes', type=int, default=8, help='number of tir_file changes')
    p.add_argument('--every', type=float, default=1.0, help='interval of the changes [s]')
    p.add_argument('--model', default='contact_mass')
    p.add_argument('--pause-gc', type=int, default=None, help='Builder pause_gc (0/1)')
    p.add_argument('--switch', type=float, default=None, help='Builder switch interval [s]')
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the measurement and print it."""
    args = _parser().parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter

    from pac2002_ros import ros_params
    from pac2002_ros.node import TireNode

    rclpy.init()
    node = TireNode(parameter_overrides=[
        Parameter('wheels', value=WHEELS), Parameter('transient_model', value=args.model),
        Parameter('input_timeout', value=0.0)])
    node.get_logger().set_level(40)   # errors only
    if args.pause_gc is not None:
        node._builder._pause_gc = bool(args.pause_gc)
    if args.switch is not None:
        node._builder._switch = args.switch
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
        if state['asked'] is not None:
            return
        if state['k'] >= args.changes or time.perf_counter() < t_first:
            return
        state['asked'] = time.perf_counter()
        node.set_parameters([Parameter('tir_file', value=TIRES[state['k'] % 2])])
        state['k'] += 1
    ex = EventsExecutor()
    ex.add_node(node)
    t0 = time.perf_counter()
    t_first = t0 + args.baseline
    node.create_timer(args.every, change)
    end = t_first + args.every * (args.changes + 2) + 5.0
    while time.perf_counter() < end and (len(changes) < args.changes):
        ex.spin_once(timeout_sec=0.1)
    t = np.array(times)
    h = node._period_ns * 1e-9
    base = np.diff(t[(t > t0 + 1.0) & (t < t_first)])
    print(f'{len(WHEELS)} wheels, {node.config.rate_hz:g} Hz, {args.model}; period {h * 1e3:g} '
          f'ms')
    print(f'baseline ({base.size} callbacks): callback interval p99.9 '
          f'{np.percentile(base, 99.9) / h:.2f} periods, max {base.max() / h:.2f} periods')
    worst = []
    for asked, done in changes:
        sel = np.diff(t[(t >= asked) & (t <= done + 0.1)])
        worst.append(sel.max() / h if sel.size else 0.0)   # no callback in between: none late
        print(f'  tir_file change: model in after {(done - asked) * 1e3:7.1f} ms, longest '
              f'callback interval meanwhile {worst[-1]:.2f} periods')
    print(f'longest interval during a live tir_file change: median {np.median(worst):.2f}, '
          f'max {np.max(worst):.2f} periods (target <= 3)')
    # what the change costs on the executor thread (the node before issue 12)
    cfg = node.config
    costs = []
    for k in range(3):
        s = time.perf_counter()
        cand = ros_params.apply(cfg, [Parameter('tir_file', value=TIRES[k % 2])])
        node._build_model(cand)
        costs.append((time.perf_counter() - s) / h)
    print(f'the same change on the executor thread: read + build {np.median(costs):.1f} '
          f'periods (median of 3)')
    # a light change (scaling.*, W.mu) is applied on the executor thread: its whole cost
    for name, values in (('scaling.LMUY', (0.8, 0.9)), ('fl.mu', (0.5, 0.7)),
                         ('scaling.LKY', (1.1, 0.9))):
        cost = []
        for k in range(20):
            s = time.perf_counter()
            node.set_parameters([Parameter(name, value=values[k % 2])])
            cost.append((time.perf_counter() - s) * 1e3)
        print(f'live {name} change on the executor thread (whole set_parameters): median '
              f'{np.median(cost):.2f} ms, max {np.max(cost):.2f} ms')
    ex.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
