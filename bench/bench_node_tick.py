"""Where the tire node's own Python goes, per timer tick and per input message (issue 9).

Builds a :class:`~pac2002_ros.node.TireNode` in this process (real rclpy, real publishers;
nothing spins: the timer and subscription callbacks are called here), on a fake clock that
advances one period per tick, fed like ``bench_node.py --feed-hz``: every wheel's W/twist,
W/load (a distinct Fz each time) and W/camber, as serialized bytes through the node's raw
subscription callbacks.  Prints, in µs per tick (best of ``--blocks`` blocks; a shared
machine only adds time):

* ``node tick``: the timer callback (``_on_timer``) and its parts: liveness + loads
  (``_update_live``), model step (``_step_rows``), publish (``_publish``; its rclpy publish
  calls are timed apart as ``rclpy publish``), the rest (clock, step clock, loop, stats);
* ``feed``: the input callbacks of one feed round, per tick (÷ ticks per round);
* ``baseline``: the same work of bench_node.py's ``--baseline`` node (clock read, 4 raw
  wrenches packed and published; the feed parsed), in this process;
* ``node - baseline``: the node's own Python beyond the rclpy / DDS floor, as µs per tick
  and % of one core at ``--rate-hz`` (the issue-9 target is <= 8 % measured over DDS by
  ``bench_node.py --compare``; this in-process figure leaves out DDS and the executor).

``--mu-every S`` sets ``W.mu`` of every wheel every S seconds of the fake clock (through
``set_parameters``: validation, commit, the road transition) and prints that call's cost
apart. Not collected by pytest. Example: ``python bench/bench_node_tick.py --turn-slip``.
"""

import argparse
import os
import random
import sys
import time

WHEELS = ('fl', 'fr', 'rl', 'rr')
_NS = 1_000_000_000


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--ticks', type=int, default=2000, help='timer ticks per block')
    p.add_argument('--blocks', type=int, default=5, help='blocks (the best one is printed)')
    p.add_argument('--rate-hz', type=float, default=1000.0, help='node rate_hz')
    p.add_argument('--feed-hz', type=float, default=100.0, help='input rounds per second')
    p.add_argument('--model', default='contact_mass', help='transient_model')
    p.add_argument('--turn-slip', action='store_true', help='turn_slip:=true')
    p.add_argument('--idle-us', type=float, default=0.0,
                   help='sleep this long between ticks (caches cool as in a real run)')
    p.add_argument('--mu-every', type=float, default=0.0,
                   help='set W.mu of every wheel every this many seconds (0: never)')
    return p


class _Timer:
    """Accumulated perf_counter seconds of wrapped callables, by key."""

    def __init__(self) -> None:
        self.t: dict[str, float] = {}

    def wrap(self, key: str, fn):
        self.t.setdefault(key, 0.0)
        clock, t = time.perf_counter, self.t

        def timed(*a, **k):
            t0 = clock()
            try:
                return fn(*a, **k)
            finally:
                t[key] += clock() - t0
        return timed

    def reset(self) -> None:
        for k in self.t:
            self.t[k] = 0.0


def _messages():
    from geometry_msgs.msg import TwistStamped
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    tw = TwistStamped()
    tw.header.frame_id = 'fl'
    tw.twist.linear.x, tw.twist.linear.y, tw.twist.angular.y = 20.0, 0.4, 20.0 / 0.31
    camber = Float64(data=0.01)
    loads = [serialize_message(Float64(data=4000.0 + 0.001 * k)) for k in range(64)]
    return serialize_message(tw), serialize_message(camber), loads


def _callbacks(node) -> dict[str, object]:
    """Return the node's subscription callbacks by topic name (``/fl/twist``, ...)."""
    return {s.topic_name: s.callback for s in node.subscriptions}


def _node(args, ctx):
    from rclpy.parameter import Parameter

    from pac2002_ros.node import TireNode

    over = [Parameter('wheels', value=list(WHEELS)), Parameter('rate_hz', value=args.rate_hz),
            Parameter('transient_model', value=args.model),
            Parameter('turn_slip', value=args.turn_slip),
            Parameter('input_timeout', value=1.0)]
    return TireNode(context=ctx, parameter_overrides=over)


def _baseline(node, n_ticks: int, feed_every: int, twist: bytes, camber: bytes,
              loads: list[bytes], idle: float) -> tuple[float, float]:
    """bench_node.py's baseline node's per-tick and feed work here: (tick s, feed s)."""
    from pac2002_ros import ros_io

    out = ros_io.WheelOutputs([f'{w}_contact' for w in WHEELS])
    pubs = node._wrench_pubs
    fz = [0.0] * len(WHEELS)
    clock = node.get_clock()
    t_tick = t_feed = 0.0
    for k in range(n_ticks):
        if k % feed_every == 0:
            t0 = time.perf_counter()
            data = loads[k % len(loads)]
            for i in range(len(WHEELS)):
                ros_io.parse_twist(twist)
                fz[i] = ros_io.parse_float64(data)
                ros_io.parse_float64(camber)
            t_feed += time.perf_counter() - t0
        if idle:
            time.sleep(idle)
        t0 = time.perf_counter()
        sec, nsec = divmod(clock.now().nanoseconds, _NS)
        for i, p in enumerate(pubs):
            p.publish(out.fill_wrench(i, sec, nsec, 0.0, 0.0, fz[i], 0.0, 0.0, 0.0))
        t_tick += time.perf_counter() - t0
    return t_tick, t_feed


def main(argv: list[str] | None = None) -> int:
    """Run the in-process timing and print it."""
    args = _parser().parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from rclpy.parameter import Parameter

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(os.environ.get('ROS_DOMAIN_ID',
                                                         random.randint(1, 100))))
    node = _node(args, ctx)
    try:
        return _run(args, node, Parameter)
    finally:
        node.destroy_node()
        ctx.try_shutdown()


def _run(args, node, Parameter) -> int:
    period = round(_NS / args.rate_hz)
    feed_every = max(1, round(args.rate_hz / args.feed_hz))
    mu_every = round(args.mu_every * args.rate_hz) if args.mu_every > 0 else 0
    clock = {'t': node.get_clock().now().nanoseconds}
    node._now_ns = lambda: clock['t']           # the fake clock: one period per tick
    node._timer.cancel()
    twist, camber, loads = _messages()
    cbs = _callbacks(node)
    feed = [(cbs[f'/{w}/twist'], cbs[f'/{w}/load'], cbs[f'/{w}/camber']) for w in WHEELS]
    tm = _Timer()
    for name, key in (('_update_live', 'liveness + loads'), ('_step_rows', 'model step'),
                      ('_publish', 'publish')):
        setattr(node, name, tm.wrap(key, getattr(node, name)))
    if hasattr(node, '_send_wrench'):            # the node's publish calls
        for key, sends in (('rclpy publish', node._send_wrench),
                           ('slip publish', node._send_slip)):
            sends[:] = [tm.wrap(key, f) for f in sends]
    else:                                        # an older node: its publishers' methods
        for key, pubs in (('rclpy publish', node._wrench_pubs),
                          ('slip publish', node._slip_pubs)):
            for p in pubs:
                p.publish = tm.wrap(key, p.publish)
    on_timer = node._on_timer
    mu = [1.0]
    idle = args.idle_us * 1e-6

    def block() -> tuple[float, float, float]:
        t_tick = t_feed = t_mu = 0.0
        tm.reset()
        for k in range(args.ticks):
            if k % feed_every == 0:
                t0 = time.perf_counter()
                data = loads[k % len(loads)]
                for cb_twist, cb_load, cb_camber in feed:
                    cb_twist(twist)
                    cb_load(data)
                    cb_camber(camber)
                t_feed += time.perf_counter() - t0
            if mu_every and k % mu_every == mu_every - 1:
                mu[0] = 0.7 if mu[0] == 1.0 else 1.0
                t0 = time.perf_counter()
                r = node.set_parameters([Parameter(f'{w}.mu', value=mu[0]) for w in WHEELS])
                t_mu += time.perf_counter() - t0
                assert all(x.successful for x in r), r
            clock['t'] += period
            if idle:
                time.sleep(idle)
            t0 = time.perf_counter()
            on_timer()
            t_tick += time.perf_counter() - t0
        return t_tick, t_feed, t_mu

    block()                                      # warm up: first steps, inputs live
    assert all(node._live), f'wheels not live: {node._liveness.state}'
    best = None
    for _ in range(args.blocks):
        t_tick, t_feed, t_mu = block()
        if best is None or t_tick + t_feed < best[0] + best[1]:
            best = (t_tick, t_feed, t_mu, dict(tm.t))
    base = min((_baseline(node, args.ticks, feed_every, twist, camber, loads, idle)
                for _ in range(args.blocks)), key=sum)
    st = node.stats
    assert st['errors'] == st['nonfinite'] == st['callback_errors'] == 0, st
    _print(args, best, base, feed_every, mu_every)
    return 0


def _print(args, best, base, feed_every: int, mu_every: int) -> None:
    t_tick, t_feed, t_mu, parts = best
    n = args.ticks
    us = 1e6 / n
    parts = {k: v * us for k, v in parts.items()}
    pub_py = parts['publish'] - parts['rclpy publish'] - parts['slip publish']
    rest = t_tick * us - parts['liveness + loads'] - parts['model step'] - parts['publish']
    node_us, base_us = (t_tick + t_feed) * us, sum(base) * us
    print(f'tire node in-process: {len(WHEELS)} wheels, {args.model}, turn_slip '
          f'{args.turn_slip}, {args.rate_hz:g} Hz, feed every {feed_every} ticks, '
          f'{n} ticks (best of {args.blocks} blocks), µs per tick')
    print(f'  node tick        {t_tick * us:7.1f}  = liveness + loads '
          f'{parts["liveness + loads"]:.1f} + model step {parts["model step"]:.1f} + publish '
          f'{parts["publish"]:.1f} (Python {pub_py:.1f}, rclpy publish: wrench '
          f'{parts["rclpy publish"]:.1f}, slip {parts["slip publish"]:.1f}) + rest {rest:.1f}')
    print(f'  feed             {t_feed * us:7.1f}  ({3 * len(WHEELS)} messages a round: '
          f'{t_feed * 1e6 / (n / feed_every) / (3 * len(WHEELS)):.2f} µs a message)')
    if mu_every:
        print(f'  W.mu changes     {t_mu * us:7.1f}  ({n // mu_every} changes: '
              f'{t_mu * 1e3 / max(1, n // mu_every):.2f} ms each; not in the totals)')
    print(f'  baseline         {base_us:7.1f}  (tick {base[0] * us:.1f}, feed {base[1] * us:.1f})')
    d = node_us - base_us
    print(f'  node - baseline  {d:7.1f}  = {d * args.rate_hz * 1e-4:.1f} % of one core at '
          f'{args.rate_hz:g} Hz (no DDS, no executor)')


if __name__ == '__main__':
    sys.exit(main())
