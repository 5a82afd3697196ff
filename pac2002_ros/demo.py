"""``tire_demo``: the tire node on four wheels, fed by a braking-in-a-turn maneuver.

One process, one EventsExecutor thread (README "ROS 2 node", "Quick start"): a
:class:`~pac2002_ros.node.TireNode` for the wheels ``fl fr rl rr`` with the packaged tire,
and a :class:`ManeuverDriver` node that publishes every wheel's ``W/twist`` and ``W/load``
at ``--input-hz`` over ROS topics, listens to ``W/wrench`` and ``W/slip``, prints a live
table a few times per second, a summary at the end, and saves a plot when matplotlib is
installed. It ends by itself after ``--duration`` seconds.

The maneuver is kinematic, not a vehicle simulation: a car (1500 kg, wheelbase 2.7 m, track
1.6 m, CG 0.55 m high) drives a left curve at 20 m/s, brakes in the curve down to 10 m/s
(2.8 m/s² at the default 12 s; the phases scale with ``--duration``, the deceleration with
them, at most 6 m/s²) with the front wheels at more brake slip than the rear ones, and rolls
out straight at 10 m/s. The speed never comes near the tire's low-speed range (VXLOW). Wheel
velocities follow from the body speed, yaw rate and a linear-bicycle side slip; loads from
static weight plus longitudinal and lateral load transfer; wheel spin from a brake-slip
target.
"""

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
import math
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any

WHEELS = ('fl', 'fr', 'rl', 'rr')
G = 9.81                   # [m/s²]


@dataclass(frozen=True)
class Car:
    """Vehicle data of the maneuver (SI)."""

    mass: float = 1500.0            # [kg]
    a: float = 1.2                  # CG to front axle [m]
    b: float = 1.5                  # CG to rear axle [m]
    track: float = 1.6              # [m]
    h: float = 0.55                 # CG height [m]
    c_rear: float = 2 * 60000.0     # rear axle cornering stiffness [N/rad] (side slip only)

    @property
    def wheelbase(self) -> float:
        """Wheelbase a + b [m]."""
        return self.a + self.b

    def position(self, w: str) -> tuple[float, float]:
        """Wheel position (x forward, y left) relative to the CG [m]."""
        x = self.a if w[0] == 'f' else -self.b
        return x, (0.5 if w[1] == 'l' else -0.5) * self.track


@dataclass(frozen=True)
class WheelInput:
    """One wheel's inputs at one instant (ISO-W, SI)."""

    Vx: float
    Vy: float
    omega: float
    yaw_rate: float
    Fz: float


def _ramp(t: float, t0: float, t1: float) -> float:
    """0 before t0, 1 after t1, linear in between."""
    return min(max((t - t0) / (t1 - t0), 0.0), 1.0)


def _ramp_integral(t: float, t0: float, t1: float) -> float:
    """Integral of `_ramp` from 0 to t [s]."""
    if t <= t0:
        return 0.0
    if t <= t1:
        return (t - t0) ** 2 / (2.0 * (t1 - t0))
    return 0.5 * (t1 - t0) + (t - t1)


class Maneuver:
    """Braking in a left turn, then a straight roll-out; ``inputs(t)`` per wheel.

    Parameters
    ----------
    duration : float
        Length [s]; the phases scale with it (default 12 s).
    radius : float or callable
        Effective rolling radius [m], or ``radius(Fz, omega)``, used to turn the slip
        targets into wheel spin.
    car : Car
        Vehicle data.
    """

    def __init__(self, duration: float = 12.0, radius: Any = 0.33, car: Car = Car()) -> None:
        self.T = duration
        self.R = radius if callable(radius) else (lambda Fz, omega: radius)
        self.car = car
        self.V0 = 20.0               # speed of the curve [m/s]
        self.V_end = 10.0            # speed after braking, kept in the roll-out [m/s]
        self.delta_max = 0.045       # front steer [rad]
        # braking deceleration [m/s²]: the brake trapezoid's integral is 0.3·T (see `body`)
        self.ax_max = -min(6.0, (self.V0 - self.V_end) / (0.3 * duration))

    def phase(self, t: float) -> str:
        """Name of the phase at time t [s]."""
        f = t / self.T
        if f < 0.25:
            return 'turn in'
        if f < 0.6:
            return 'brake in turn'
        if f < 0.75:
            return 'release'
        return 'straight'

    def body(self, t: float) -> tuple[float, float, float, float]:
        """Speed u [m/s], steer delta [rad], longitudinal ax and brake level (0..1) at t."""
        T = self.T
        steer = self.delta_max * _ramp(t, 0.02 * T, 0.2 * T) * (1.0 - _ramp(t, 0.6 * T, 0.75 * T))
        # brake level: a trapezoid = ramp(A, B) - ramp(C, D); the speed is its integral
        A, B, C, D = 0.25 * T, 0.3 * T, 0.55 * T, 0.6 * T
        brake = _ramp(t, A, B) - _ramp(t, C, D)
        u = self.V0 + self.ax_max * (_ramp_integral(t, A, B) - _ramp_integral(t, C, D))
        return max(u, self.V_end), steer, self.ax_max * brake, brake   # max: rounding only

    def inputs(self, t: float) -> dict[str, WheelInput]:
        """Every wheel's twist and load at time t [s]."""
        c = self.car
        u, delta, ax, brake = self.body(t)
        r = u * delta / c.wheelbase                       # kinematic yaw rate [rad/s]
        ay = u * r                                        # [m/s²]
        v = c.b * r - u * c.mass * ay * c.a / (c.wheelbase * c.c_rear)   # side slip velocity
        out = {}
        for w in WHEELS:
            x, y = c.position(w)
            vx, vy = u - r * y, v + r * x                 # wheel-centre velocity, body frame
            d = delta if w[0] == 'f' else 0.0
            Vx = math.cos(d) * vx + math.sin(d) * vy      # into the wheel's heading frame
            Vy = -math.sin(d) * vx + math.cos(d) * vy
            axle = c.b / c.wheelbase if w[0] == 'f' else c.a / c.wheelbase
            fz = c.mass * G * axle / 2.0
            fz += (-1 if w[0] == 'f' else 1) * c.mass * ax * c.h / (2.0 * c.wheelbase)
            fz += (1 if w[1] == 'r' else -1) * c.mass * ay * c.h * axle / c.track
            kappa = -(0.09 if w[0] == 'f' else 0.05) * brake   # brake slip target
            fz = max(fz, 0.0)
            omega = Vx / self.R(fz, Vx / 0.3)
            for _ in range(3):                            # Re depends (weakly) on omega
                omega = (1.0 + kappa) * Vx / self.R(fz, omega)
            out[w] = WheelInput(Vx, Vy, omega, r, fz)
        return out


class ManeuverDriver:
    """Publishes the maneuver's wheel states and shows the wrenches that come back.

    A ``rclpy`` Node built by :func:`make_driver` (rclpy is imported only when the demo runs);
    this class holds the bookkeeping so that it can be read without ROS.

    Parameters
    ----------
    maneuver : Maneuver
        What to drive.
    wheels : sequence of str
        Wheel names (topic prefixes).
    """

    def __init__(self, maneuver: Maneuver, wheels: Sequence[str]) -> None:
        self.maneuver = maneuver
        self.wheels = tuple(wheels)
        self.t0: float | None = None       # steady time when the maneuver started [s]
        self.done = False
        self.latest: dict[str, tuple[float, ...] | None] = {w: None for w in wheels}
        self.slip: dict[str, tuple[float, ...] | None] = {w: None for w in wheels}
        self.received = dict.fromkeys(wheels, 0)
        self.samples: dict[str, list[tuple[float, ...]]] = {w: [] for w in wheels}
        self.sent: dict[str, WheelInput | None] = {w: None for w in wheels}   # last published
        self._lines = 0

    def elapsed(self) -> float:
        """Maneuver time [s] (0 before the start)."""
        return 0.0 if self.t0 is None else time.monotonic() - self.t0

    def record(self, t: float) -> None:
        """Keep (t, Fx, Fy, Fz, Mz, kappa, alpha, Vx) of every wheel for the summary, plot."""
        for w in self.wheels:
            f, s, u = self.latest[w], self.slip[w], self.sent[w]
            if f is not None and (self.samples[w] or f[2] > 0.0):   # from the first load on
                k, a = (s[0], s[1]) if s is not None else (0.0, 0.0)
                self.samples[w].append((t, f[0], f[1], f[2], f[5], k, a,
                                        u.Vx if u is not None else math.nan))

    def table(self) -> list[str]:
        """Return the live console table (one line per wheel)."""
        t = self.elapsed()
        out = [f't = {t:5.2f} s  {self.maneuver.phase(t):<13}  Vx [m/s]   Fx [N]    Fy [N]'
               '    Fz [N]  Mz [N m]   kappa  alpha [deg]']
        for w in self.wheels:
            f, s, u = self.latest[w], self.slip[w], self.sent[w]
            if f is None:
                out.append(f'  {w:<26} (no wrench yet)')
                continue
            k, a = (s[0], math.degrees(s[1])) if s is not None else (math.nan, math.nan)
            vx = u.Vx if u is not None else math.nan
            out.append(f'  {w:<19}{vx:9.2f} {f[0]:9.1f} {f[1]:9.1f} {f[2]:9.1f} {f[5]:9.2f} '
                       f'{k:7.3f} {a:11.2f}')
        return out

    def show(self, stream: Any = None) -> None:
        """Print the table; on a terminal redraw it in place."""
        stream = sys.stdout if stream is None else stream
        lines = self.table()
        if stream.isatty() and self._lines:
            stream.write(f'\x1b[{self._lines}F')
        stream.write('\n'.join(line + ('\x1b[K' if stream.isatty() else '') for line in lines)
                     + '\n')
        stream.flush()
        self._lines = len(lines)

    def complete(self) -> bool:
        """Return True when every wheel produced non-zero forces during the maneuver."""
        return all(any(abs(x[1]) + abs(x[2]) > 0.0 for x in self.samples[w])
                   for w in self.wheels)

    def plot(self, path: Path) -> Path | None:
        """Save Fx, Fy, Fz, Mz, slips and speed of every wheel over time as a PNG (or None)."""
        try:
            import matplotlib
            matplotlib.use('Agg')
            import matplotlib.pyplot as plt
        except ImportError:
            return None
        names = ('Fx [N]', 'Fy [N]', 'Fz [N]', 'Mz [N m]', 'kappa [-]', 'alpha [rad]',
                 'Vx [m/s]')
        fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(8, 13))
        for w in self.wheels:
            data = self.samples[w]
            if not data:
                continue
            t = [d[0] for d in data]
            for j, ax in enumerate(axes):
                ax.plot(t, [d[j + 1] for d in data], label=w)
        for ax, name in zip(axes, names, strict=True):
            ax.set_ylabel(name)
            ax.grid(True, alpha=0.3)
        axes[0].legend(ncol=4, loc='upper right')
        axes[0].set_title('tire_demo: braking in a left turn (ISO-W forces at the contact point)')
        axes[-1].set_xlabel('t [s]')
        fig.tight_layout()
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
        plt.close(fig)
        return path


def make_driver(maneuver: Maneuver, wheels: Sequence[str], input_hz: float,
                table_hz: float, **kwargs: Any) -> Any:
    """Return the demo's publisher node (a ``rclpy.node.Node`` with a ``.demo`` ManeuverDriver).

    Parameters
    ----------
    maneuver : Maneuver
        The maneuver.
    wheels : sequence of str
        Wheel names.
    input_hz : float
        Publish rate of the wheel states [Hz].
    table_hz : float
        Console refresh rate [Hz].
    **kwargs
        Passed to ``rclpy.node.Node``.
    """
    from rclpy.node import Node

    from pac2002_ros.ros_io import (
        OUTPUT_QOS,
        TOPIC_LOAD,
        TOPIC_SLIP,
        TOPIC_TWIST,
        TOPIC_WRENCH,
        Float64,
        Float64MultiArray,
        TwistStamped,
        WrenchStamped,
        wheel_topic,
    )

    demo = ManeuverDriver(maneuver, wheels)
    node = Node('tire_demo_driver', **kwargs)
    node.demo = demo
    twist = {w: node.create_publisher(TwistStamped, wheel_topic(w, TOPIC_TWIST), 10)
             for w in wheels}
    load = {w: node.create_publisher(Float64, wheel_topic(w, TOPIC_LOAD), 10) for w in wheels}
    wrench_subs = []

    def on_wrench(w: str) -> Any:
        def cb(m: Any) -> None:
            f, t = m.wrench.force, m.wrench.torque
            demo.latest[w] = (f.x, f.y, f.z, t.x, t.y, t.z)
            demo.received[w] += 1
        return cb

    def on_slip(w: str) -> Any:
        def cb(m: Any) -> None:
            demo.slip[w] = tuple(m.data)
        return cb

    for w in wheels:
        wrench_subs.append(node.create_subscription(
            WrenchStamped, wheel_topic(w, TOPIC_WRENCH), on_wrench(w), OUTPUT_QOS))
        node.create_subscription(Float64MultiArray, wheel_topic(w, TOPIC_SLIP), on_slip(w),
                                 OUTPUT_QOS)
    msg, fz = TwistStamped(), Float64()
    period = 1.0 / max(input_hz, 1.0)
    record_every = max(1, round(input_hz / 100.0))   # ~100 Hz samples
    ticks = [0]

    def matched() -> bool:
        return all(p.get_subscription_count() > 0 for p in (*twist.values(), *load.values())) \
            and all(s.get_publisher_count() > 0 for s in wrench_subs)

    def step() -> None:
        if demo.done:
            return
        if demo.t0 is None:
            if not matched():
                return
            demo.t0 = time.monotonic()
        t = demo.elapsed()
        if t > maneuver.T:
            demo.done = True
            return
        msg.header.stamp = node.get_clock().now().to_msg()
        for w, u in maneuver.inputs(t).items():
            demo.sent[w] = u
            msg.header.frame_id = w
            msg.twist.linear.x, msg.twist.linear.y = u.Vx, u.Vy
            msg.twist.angular.y, msg.twist.angular.z = u.omega, u.yaw_rate
            twist[w].publish(msg)
            fz.data = u.Fz
            load[w].publish(fz)
        ticks[0] += 1
        if ticks[0] % record_every == 0:
            demo.record(t)

    node.create_timer(period, step)
    node.create_timer(1.0 / max(table_hz, 0.1), lambda: demo.t0 is not None and demo.show())
    return node


def summary_lines(demo: ManeuverDriver, stats: dict[str, int], rate_hz: float,
                  run_s: float) -> list[str]:
    """End-of-run summary: per-wheel peaks and speeds, and where every model step went.

    Parameters
    ----------
    demo : ManeuverDriver
        The driver's records.
    stats : dict
        The tire node's counters (``TireNode.stats``).
    rate_hz : float
        The node's step rate [Hz].
    run_s : float
        Time the node ran [s] (from its start to the end of the demo).
    """
    out = ['', f'summary ({demo.maneuver.T:g} s maneuver):',
           '  wheel  wrenches  Vx min..max [m/s]  max|Fx| [N]  max|Fy| [N]  Fz min..max [N]'
           '  max |F|/Fz']
    for w in demo.wheels:
        d = demo.samples[w]
        if not d:
            out.append(f'  {w:<6} {demo.received[w]:9d}  (no samples)')
            continue
        fx = max(abs(x[1]) for x in d)
        fy = max(abs(x[2]) for x in d)
        fz = [x[3] for x in d]
        vx = [x[7] for x in d if math.isfinite(x[7])] or [math.nan]
        use = max(math.hypot(x[1], x[2]) / x[3] for x in d if x[3] > 0.0) if max(fz) > 0 else 0
        out.append(f'  {w:<6} {demo.received[w]:9d}  {min(vx):8.2f}..{max(vx):<8.2f} '
                   f'{fx:11.1f}  {fy:11.1f}  {min(fz):7.0f}..{max(fz):<7.0f}  {use:10.3f}')
    steps, published = stats.get('steps', 0), stats.get('published', 0)
    ticks = stats.get('ticks', 0)
    run_s = max(run_s, 1e-9)
    out.append(f'  tire node: {steps} model steps per wheel in {run_s:.2f} s '
               f'({steps / run_s:.0f} Hz of {rate_hz:g}; {ticks} timer callbacks)')
    unpublished = stats.get('unpublished', steps - published)
    out.append(f'    = {published} published as wrenches (one each)')
    out.append(f'    + {unpublished} integrated without a wrench of their own (a long catch-up '
               'publishes only its last step\'s; README "Stepping and time")')
    skipped = f' ({stats["skipped"]} grid steps not integrated)' if 'skipped' in stats else ''
    out.append(f'  {stats.get("clamped", 0)} gaps longer than max_catchup{skipped}, '
               f'{stats.get("rejected", 0)} inputs rejected, '
               f'{stats.get("nonfinite", 0)} non-finite outputs, {stats.get("errors", 0)} '
               'model errors')
    lost = [published - demo.received[w] for w in demo.wheels]
    out.append(f'  the demo received {min(demo.received.values())}..'
               f'{max(demo.received.values())} of the {published} wrenches per wheel '
               f'({min(lost)}..{max(lost)} published before its subscription matched or still '
               'in flight at the end)')
    return out


def _rolling_radius(P: Any) -> Any:
    """``Re(Fz, omega)`` [m] of the tire (E19-E21), for the maneuver's wheel spin."""
    from pac2002_ros.model import backend
    from pac2002_ros.model.common import pressure_increment, rolling_radius

    dpi = pressure_increment(backend.PY, P, P.INFLPRES)                 # E14 [B 4.E2b]
    return lambda Fz, omega: rolling_radius(backend.PY, P, Fz, omega, dpi)[0]


def _setup_env() -> None:
    """Loopback-only discovery and a domain of our own unless the user chose them."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))


def _parser() -> argparse.ArgumentParser:
    from pac2002_ros.model.transient import MODELS

    p = argparse.ArgumentParser(
        prog='tire_demo', description='Tire node on 4 wheels (fl fr rl rr) fed by a '
        'braking-in-a-turn maneuver (20 -> 10 m/s); prints a live table and a summary, saves '
        'a plot.')
    p.add_argument('--duration', type=float, default=12.0, help='maneuver length [s] (12)')
    p.add_argument('--rate-hz', type=float, default=1000.0, help='tire node rate_hz (1000)')
    p.add_argument('--input-hz', type=float, default=100.0,
                   help='wheel-state publish rate [Hz] (100)')
    p.add_argument('--model', default='contact_mass',
                   choices=tuple(MODELS),
                   help='transient_model (contact_mass)')
    p.add_argument('--tir', default='', help='tir_file (default: the packaged tire)')
    p.add_argument('--table-hz', type=float, default=4.0, help='console refresh rate (4)')
    p.add_argument('--plot', default=None, help='PNG path (default: <tmp>/tire_demo.png)')
    p.add_argument('--no-plot', action='store_true', help='do not save a plot')
    return p


def main(args: Sequence[str] | None = None) -> int:
    """Run the demo; returns 0 when forces were received on every wheel, 1 otherwise.

    Parameters
    ----------
    args : sequence of str, optional
        Command line without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status.
    """
    opts = _parser().parse_args(args)
    _setup_env()
    import rclpy
    from rclpy.parameter import Parameter

    from pac2002_ros.errors import Pac2002Error
    from pac2002_ros.node import TireNode, make_executor
    from pac2002_ros.rebuild import freeze_heap

    rclpy.init(args=[])
    nodes: list[Any] = []
    try:
        tire = TireNode(parameter_overrides=[
            Parameter('wheels', value=list(WHEELS)),
            Parameter('rate_hz', value=float(opts.rate_hz)),
            Parameter('transient_model', value=opts.model),
            Parameter('tir_file', value=opts.tir)])
        nodes.append(tire)
        driver_node = make_driver(Maneuver(opts.duration, _rolling_radius(tire.config.tire)),
                                  WHEELS, opts.input_hz, opts.table_hz)
        nodes.append(driver_node)
        driver = driver_node.demo
        executor = make_executor('events')
        for n in nodes:
            executor.add_node(n)
        freeze_heap()   # as tire_node: no full GC pass over the start-up heap (rebuild.py)
        print(f'tire_demo: tire {tire.config.tir_path}, model {opts.model}, '
              f'{opts.rate_hz:g} Hz, ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}', flush=True)
        t_start = time.monotonic()
        t_end = t_start + opts.duration + 10.0   # + discovery
        while rclpy.ok() and not driver.done and time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.1)
        stats = dict(tire.stats)
        run_s = time.monotonic() - t_start
    except KeyboardInterrupt:
        print('\ntire_demo: interrupted', file=sys.stderr)
        return 130
    except Pac2002Error as err:
        print(f'tire_demo: error: {err}', file=sys.stderr)
        return 2
    finally:
        for n in reversed(nodes):
            n.destroy_node()
        rclpy.try_shutdown()
    for line in summary_lines(driver, stats, opts.rate_hz, run_s):
        print(line)
    if not opts.no_plot:
        path = Path(opts.plot) if opts.plot else Path(tempfile.gettempdir()) / 'tire_demo.png'
        saved = driver.plot(path)
        print(f'plot: {saved}' if saved else 'plot: matplotlib not installed '
              "(pip install 'pac2002_ros[plot]')")
    return 0 if driver.complete() else 1


if __name__ == '__main__':
    sys.exit(main())
