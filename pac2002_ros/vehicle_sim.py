"""``vehicle_sim``: the MuJoCo reference vehicle driven through the tire node (ROS glue only).

``vehicle_sim --maneuver NAME [--vehicle FILE] [--tires dds|inprocess] --output run.csv
--plot run.png`` (README "Closed loop").  The vehicle, drivers, maneuvers and metrics are the
ROS-free package :mod:`pac2002_ros.vehicle`; this module only moves its wheel odometry and the
tire wrenches over DDS:

* ``--tires dds`` (lock-step, default): a :class:`~pac2002_ros.node.TireNode` with every
  wheel in hub mode (``W.input: hub``, ``W.side``, ``use_sim_time``) runs in this process on
  its own executor thread, talking to the simulator node over DDS topics only.  Step k:
  publish every wheel's ``W/odom`` stamped t_k, wait (bounded) until the tire node has taken
  them, publish ``/clock`` = t_k, wait (bounded) for every ``W/wrench`` stamped t_k, apply,
  step MuJoCo.  The μ-split road change is a SetParameters call (``W.mu``) on the node.
* ``--tires dds --realtime``: free running on wall time (no /clock): odometry published at
  the rate, the latest wrenches applied, no waiting; for interactive use.
* ``--tires inprocess``: the same tire computation without DDS (vehicle/tires.py).

Sim time starts at ``T0_NS`` (ROS time 0 means "no clock yet").
"""

import argparse
from collections.abc import Sequence
import os
from pathlib import Path
import sys
import tempfile
import threading
import time
from typing import Any

WHEELS = ('fl', 'fr', 'rl', 'rr')
T0_NS = 1_000_000_000          # sim time of step 0 [ns]
_NS = 1_000_000_000
ODOM_FRAME = 'world'
RESEND_S = 0.05                # re-publish a lost best-effort message after this wait [s]


def _hint_missing_sim() -> str | None:
    """Return an install hint when MuJoCo or PyYAML is missing, else None."""
    try:
        import mujoco  # noqa: F401
        import yaml  # noqa: F401
    except ImportError:
        return "vehicle_sim: needs MuJoCo and PyYAML: pip install 'pac2002_ros[sim]'"
    return None


def _node_class() -> Any:
    """TireNode with a per-wheel count of the W/odom messages it has taken (the handshake)."""
    from pac2002_ros.node import TireNode

    class CountingTireNode(TireNode):
        """The tire node unchanged, plus ``odom_count[i]`` after each W/odom callback."""

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            self.odom_count = [0] * 64
            self.odom_hook: Any = None   # called after each counted message
            super().__init__(*args, **kwargs)

        def _odom_cb(self, i: int) -> Any:
            cb = super()._odom_cb(i)
            count = self.odom_count

            def counted(data: bytes) -> None:
                cb(data)
                count[i] += 1
                if self.odom_hook is not None:
                    self.odom_hook()
            return counted

    return CountingTireNode


class DdsTires:
    """Tire provider over DDS: the tire node in hub mode on its own executor thread.

    Parameters
    ----------
    car : Vehicle
        Tire files and sides of the wheels.
    dt : float
        Step [s]; the node's ``rate_hz`` is 1/dt.
    model : str
        ``transient_model`` of the node.
    realtime : bool
        Free running on wall time instead of lock-step sim time.
    timeout_s : float
        Bound of every wait of one step [s].
    domain_id : int, optional
        ROS domain (default: ROS_DOMAIN_ID).
    executor : str
        Executor of the tire node's thread: 'events' or 'single' (node.make_executor).
    sim_executor : str
        Executor of the simulator node's thread (its subscriptions and parameter client).
    """

    label = 'dds'

    def __init__(self, car: Any, dt: float, model: str = 'contact_mass',
                 realtime: bool = False, timeout_s: float = 10.0,
                 domain_id: int | None = None, executor: str = 'events',
                 sim_executor: str = 'events') -> None:
        from nav_msgs.msg import Odometry
        import rclpy
        from rclpy.parameter import Parameter
        from rosgraph_msgs.msg import Clock

        from pac2002_ros.node import make_executor
        from pac2002_ros.ros_io import (
            INPUT_QOS,
            OUTPUT_QOS,
            TOPIC_SLIP,
            TOPIC_WRENCH,
            Float64MultiArray,
            WrenchStamped,
            wheel_topic,
        )

        self.wheels = WHEELS
        self.dt = dt
        self.realtime = realtime
        self.timeout_s = timeout_s
        self.context = ctx = rclpy.Context()
        if domain_id is None:
            rclpy.init(context=ctx)
        else:
            rclpy.init(context=ctx, domain_id=domain_id)
        self._nodes: list[Any] = []
        self._threads: list[threading.Thread] = []
        self._stop = threading.Event()
        try:
            overrides = [Parameter('wheels', value=list(WHEELS)),
                         Parameter('rate_hz', value=1.0 / dt),
                         Parameter('transient_model', value=model),
                         Parameter('slip_decimation', value=1),
                         Parameter('use_sim_time', value=not realtime)]
            for w, f, s in zip(WHEELS, car.tire_files, car.sides, strict=True):
                overrides += [Parameter(f'{w}.input', value='hub'),
                              Parameter(f'{w}.side', value=s),
                              Parameter(f'{w}.tir_file', value=f)]
            self.node = _node_class()(context=ctx, parameter_overrides=overrides)
            self._nodes.append(self.node)
            self._cv = threading.Condition()
            self.node.odom_hook = self._notify
            sim = rclpy.create_node('vehicle_sim', context=ctx)
            self._nodes.append(sim)
            self.sim = sim
            self._odom_pub = [sim.create_publisher(Odometry, wheel_topic(w, 'odom'), INPUT_QOS)
                              for w in WHEELS]
            self._clock_pub = sim.create_publisher(Clock, '/clock', 10)
            self._wrench: list[Any] = [None] * len(WHEELS)
            self._slip = [(0.0, 0.0)] * len(WHEELS)
            self._slip_count = [0] * len(WHEELS)
            self._wrench_subs = []
            for i, w in enumerate(WHEELS):
                self._wrench_subs.append(sim.create_subscription(
                    WrenchStamped, wheel_topic(w, TOPIC_WRENCH), self._on_wrench(i),
                    OUTPUT_QOS, raw=True))
                sim.create_subscription(Float64MultiArray, wheel_topic(w, TOPIC_SLIP),
                                        self._on_slip(i), OUTPUT_QOS)
            from rcl_interfaces.srv import SetParameters
            self._param_client = sim.create_client(
                SetParameters, f'/{self.node.get_name()}/set_parameters')
            self._msgs = [Odometry() for _ in WHEELS]
            for w, m in zip(WHEELS, self._msgs, strict=True):
                m.header.frame_id = ODOM_FRAME
                m.child_frame_id = f'{w}_wheel'
            self._clock_msg = Clock()
            self._steps = 0   # lock-step rounds completed (one W/slip per wheel each)
            for node in self._nodes:   # each node on its own executor thread
                ex = (make_executor(executor, ctx) if node is self.node
                      else make_executor(sim_executor, ctx))
                ex.add_node(node)
                th = threading.Thread(target=self._spin, args=(ex,), daemon=True,
                                      name='tire_node' if node is self.node else 'vehicle_sim')
                th.start()
                self._threads.append(th)
            self._wait_matched()
        except BaseException:
            self.close()
            raise

    # -------------------------------------------------------------- executor threads

    @property
    def threads(self) -> dict[str, int]:
        """Native thread ids of the executor threads by name ('tire_node', 'vehicle_sim')."""
        return {th.name: th.native_id for th in self._threads if th.native_id is not None}

    def _spin(self, executor: Any) -> None:
        while not self._stop.is_set() and self.context.ok():
            try:
                executor.spin_once(timeout_sec=0.05)
            except Exception:
                if self.context.ok() and not self._stop.is_set():
                    raise
                break

    def _notify(self) -> None:
        with self._cv:
            self._cv.notify_all()

    def _on_wrench(self, i: int) -> Any:
        from pac2002_ros.ros_wire import parse_wrench

        def cb(data: bytes) -> None:   # raw: stamp and wrench read by ros_wire (~µs)
            v = parse_wrench(data)
            if v is None:
                return
            with self._cv:
                self._wrench[i] = (v[0] * _NS + v[1], tuple(v[2:8]))
                self._cv.notify_all()
        return cb

    def _on_slip(self, i: int) -> Any:
        def cb(m: Any) -> None:
            with self._cv:
                self._slip[i] = (m.data[0], m.data[1])
                self._slip_count[i] += 1
                self._cv.notify_all()
        return cb

    def _wait(self, pred: Any, what: str, resend: Any = None) -> None:
        end = time.monotonic() + self.timeout_s
        with self._cv:
            while not pred():
                left = end - time.monotonic()
                if left <= 0.0:
                    raise TimeoutError(f'vehicle_sim: no {what} within {self.timeout_s:g} s')
                if not self._cv.wait(min(left, RESEND_S)) and resend is not None:
                    resend()

    def _wait_matched(self) -> None:
        """Until the tire node and the simulator see each other (discovery), bounded."""
        def ok() -> bool:
            return (all(p.get_subscription_count() > 0 for p in self._odom_pub)
                    and (self.realtime or self._clock_pub.get_subscription_count() > 0)
                    and all(s.get_publisher_count() > 0 for s in self._wrench_subs)
                    and self._param_client.service_is_ready())
        end = time.monotonic() + self.timeout_s
        while not ok():
            if time.monotonic() > end:
                raise TimeoutError('vehicle_sim: tire node not discovered')
            time.sleep(0.01)

    # -------------------------------------------------------------- provider interface

    def step(self, k: int, stamp_ns: int, odoms: Sequence[Any]) -> list[tuple[float, ...]]:
        """Publish the odometry of step `k`, get the wrenches stamped with it (lock-step).

        Parameters
        ----------
        k : int
            Step index.
        stamp_ns : int
            Simulation time of the odometry [ns] (T0_NS is added).
        odoms : sequence of WheelOdom
            Per wheel.

        Returns
        -------
        list of tuple
            Per wheel (Fx, Fy, Fz, Mx, My, Mz) in the odom frame, at the wheel centre.
        """
        t = T0_NS + stamp_ns
        if self.realtime:
            t = self.sim.get_clock().now().nanoseconds
        sec, nsec = divmod(t, _NS)
        for m, o in zip(self._msgs, odoms, strict=True):
            m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
            p, q = m.pose.pose.position, m.pose.pose.orientation
            p.x, p.y, p.z = o.position
            q.x, q.y, q.z, q.w = o.orientation
            v, w = m.twist.twist.linear, m.twist.twist.angular
            v.x, v.y, v.z = o.linear
            w.x, w.y, w.z = o.angular
        counts = self.node.odom_count
        target = [c + 1 for c in counts[:len(WHEELS)]]
        self._publish_missing(counts, target)
        if self.realtime:   # pace to the wall clock, apply the latest wrenches
            if k == 0:   # start on the node's first answer to the initial pose
                self._wait(lambda: all(w is not None for w in self._wrench),
                           'first W/wrench', lambda: self._publish_missing([0] * 4, [1] * 4))
                self._wall0 = time.monotonic()
            delay = self._wall0 + (k + 1) * self.dt - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            return [w[1] if w is not None else (0.0,) * 6 for w in self._wrench]
        self._wait(lambda: all(counts[i] >= target[i] for i in range(len(WHEELS))),
                   f'W/odom taken by the tire node at step {k}',
                   lambda: self._publish_missing(counts, target))
        self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = sec, nsec
        self._clock_pub.publish(self._clock_msg)
        self._wait(lambda: all(w is not None and w[0] == t for w in self._wrench)
                   and min(self._slip_count) >= self._steps + 1,
                   f'W/wrench and W/slip stamped {t / _NS:.6f} s (step {k})',
                   lambda: self._clock_pub.publish(self._clock_msg))
        self._steps += 1
        return [w[1] for w in self._wrench]

    def _publish_missing(self, counts: list[int], target: list[int]) -> None:
        for i, pub in enumerate(self._odom_pub):
            if counts[i] < target[i]:
                pub.publish(self._msgs[i])

    def slips(self) -> list[tuple[float, float]]:
        """(kappa, alpha) per wheel from the latest W/slip."""
        return list(self._slip)

    def set_mu(self, wheel: str, mu: float) -> None:
        """SetParameters ``W.mu`` on the tire node (bounded wait for the answer)."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        req = SetParameters.Request()
        req.parameters = [Parameter(f'{wheel}.mu', value=float(mu)).to_parameter_msg()]
        fut = self._param_client.call_async(req)
        end = time.monotonic() + self.timeout_s
        while not fut.done():
            if time.monotonic() > end:
                raise TimeoutError(f'vehicle_sim: SetParameters {wheel}.mu timed out')
            time.sleep(0.0005)
        res = fut.result().results[0]
        if not res.successful:
            raise RuntimeError(f'vehicle_sim: {wheel}.mu = {mu} rejected: {res.reason}')

    def close(self) -> None:
        """Stop the executor threads, destroy the nodes, shut the context down."""
        self._stop.set()
        for th in self._threads:
            th.join(timeout=2.0)
        for n in reversed(self._nodes):
            n.destroy_node()
        self.context.try_shutdown()


def _setup_env() -> None:
    """Loopback-only discovery and a domain of our own unless the user chose them."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))


def _option(text: str) -> tuple[str, float]:
    name, sep, value = text.partition('=')
    if not sep:
        raise argparse.ArgumentTypeError(f'expected NAME=VALUE, got {text!r}')
    return name, float(value)


def _parser() -> argparse.ArgumentParser:
    from pac2002_ros.vehicle.maneuvers import MANEUVERS

    p = argparse.ArgumentParser(
        prog='vehicle_sim', description='MuJoCo reference vehicle driven through the PAC2002 '
        'tire node (ISO maneuvers): CSV, figure and ISO metrics.')
    p.add_argument('--maneuver', default='double_lane_change', choices=sorted(MANEUVERS))
    p.add_argument('--vehicle', default='sedan', help='vehicle YAML: a path or sedan | van')
    p.add_argument('--tires', default='dds', choices=('dds', 'inprocess'))
    p.add_argument('--realtime', action='store_true',
                   help='dds only: free running on wall time (latest wrenches, no wait)')
    p.add_argument('--rate-hz', type=float, default=1000.0, help='step rate (1000)')
    p.add_argument('--model', default='contact_mass',
                   choices=('steady_state', 'stretched_string', 'contact_mass'))
    p.add_argument('--duration', type=float, default=None, help='maneuver length [s]')
    p.add_argument('--set', type=_option, action='append', default=[], metavar='NAME=VALUE',
                   help='maneuver option, e.g. --set v0=15 (see vehicle/maneuvers.py)')
    p.add_argument('--output', default=None, help='CSV path (default: none)')
    p.add_argument('--csv-every', type=int, default=1, help='write every n-th step (1)')
    p.add_argument('--plot', default=None, help='PNG path (default: none)')
    p.add_argument('--timeout-s', type=float, default=10.0, help='bound of each wait [s]')
    p.add_argument('--quiet', action='store_true', help='no progress lines')
    return p


def main(args: Sequence[str] | None = None) -> int:
    """Run one maneuver; 0 on success, 1 on a failed run, 2 on bad input or missing MuJoCo.

    Parameters
    ----------
    args : sequence of str, optional
        Command line without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status.
    """
    hint = _hint_missing_sim()
    if hint is not None:
        print(hint, file=sys.stderr)
        return 2
    opts = _parser().parse_args(args)
    from pac2002_ros.errors import Pac2002Error
    from pac2002_ros.vehicle import loop
    from pac2002_ros.vehicle.config import load_vehicle
    from pac2002_ros.vehicle.maneuvers import make_maneuver
    from pac2002_ros.vehicle.tires import InProcessTires

    dt = 1.0 / opts.rate_hz
    try:
        car = load_vehicle(opts.vehicle)
        options = dict(opts.set)
        if opts.duration is not None:
            options['duration'] = opts.duration
        maneuver = make_maneuver(opts.maneuver, **options)
    except (Pac2002Error, ValueError, OSError) as err:
        print(f'vehicle_sim: error: {err}', file=sys.stderr)
        return 2
    tires: Any = None

    def progress(st: Any, rtf: float) -> None:
        print(f'  t = {st.t:6.2f} s  x = {st.x:7.1f} m  y = {st.y:6.2f} m  v = {st.speed:5.2f} '
              f'm/s  r = {st.yaw_rate:6.3f} rad/s  ay = {st.ay:5.2f} m/s²  steer = '
              f'{st.steer:6.3f} rad  ({rtf:.2f}x real time)', flush=True)
    try:
        if opts.tires == 'dds':
            _setup_env()
            print(f'vehicle_sim: {maneuver.name} with {car.name}, tire node over DDS '
                  f'({"real time" if opts.realtime else "lock-step sim time"}, '
                  f'{opts.rate_hz:g} Hz, ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]})',
                  flush=True)
            tires = DdsTires(car, dt, opts.model, realtime=opts.realtime,
                             timeout_s=opts.timeout_s)
            from pac2002_ros.rebuild import freeze_heap

            freeze_heap()   # as tire_node: no full GC pass over the start-up heap
        else:
            print(f'vehicle_sim: {maneuver.name} with {car.name}, tires in process '
                  f'({opts.rate_hz:g} Hz)', flush=True)
            tires = InProcessTires(car, dt, opts.model)
        result = loop.run(maneuver, car, tires, dt, label=tires.label + (
            ' real time' if opts.realtime else ''), progress=None if opts.quiet else progress)
    except KeyboardInterrupt:
        print('\nvehicle_sim: interrupted', file=sys.stderr)
        return 130
    except (Pac2002Error, TimeoutError, RuntimeError) as err:
        print(f'vehicle_sim: error: {err}', file=sys.stderr)
        return 1
    finally:
        if tires is not None:
            tires.close()
    for line in loop.summary_lines(result):
        print(line)
    if opts.output:
        print(f'csv: {loop.write_csv(result, opts.output, opts.csv_every)}')
    if opts.plot:
        path = Path(opts.plot or Path(tempfile.gettempdir()) / 'vehicle_sim.png')
        saved = loop.plot(result, path, maneuver.reference())
        print(f'plot: {saved}' if saved else "plot: matplotlib not installed "
              "(pip install 'pac2002_ros[plot]')")
    return 0


if __name__ == '__main__':
    sys.exit(main())
