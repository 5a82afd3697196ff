"""Launch-free ROS test harness: per-test Context and domain id, executor on a thread.

Every test under test/ros gets the ``ros`` marker. Isolation (STYLE §3.9, issue 4):

* each test owns an ``rclpy.Context`` initialised with its own ``domain_id``, taken from the
  range in ``PAC2002_TEST_DOMAINS`` (``lo-hi``, default ``1-100``: DDS ports stay below the
  Linux ephemeral range) starting at a pid-dependent offset, so parallel sessions differ;
* DDS discovery is loopback only (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, set by the
  root conftest and again here);
* one SingleThreadedExecutor spins on a background thread (the EventsExecutor does not
  complete calls made from another thread on rclpy 7.1.6); the test thread publishes and
  calls services, and every wait goes through :func:`wait_until` with a timeout.
"""

from collections.abc import Callable, Iterator
import itertools
import math
import os
from pathlib import Path
import threading
import time

import pytest

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import TwistStamped, WrenchStamped  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, qos_profile_sensor_data  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

HERE = Path(__file__).resolve().parent
TIR_DIR = HERE.parent / 'data' / 'tir'
_lo, _, _hi = os.environ.get('PAC2002_TEST_DOMAINS', '1-100').partition('-')
DOMAINS = range(int(_lo), int(_hi or _lo) + 1)
_next = itertools.count(os.getpid() % len(DOMAINS))


def pytest_collection_modifyitems(items):
    for item in items:
        if HERE in Path(str(item.fspath)).resolve().parents:
            item.add_marker(pytest.mark.ros)


def wait_until(pred: Callable[[], bool], timeout_s: float, interval_s: float = 0.005) -> bool:
    """Poll `pred` until it is true or `timeout_s` passed; return its last value."""
    end = time.monotonic() + timeout_s
    while True:
        if pred():
            return True
        if time.monotonic() > end:
            return bool(pred())
        time.sleep(interval_s)


def next_domain_id() -> int:
    """A domain id of the configured range, different for consecutive tests."""
    return DOMAINS[next(_next) % len(DOMAINS)]


@pytest.fixture
def ros_context() -> Iterator['rclpy.Context']:
    """A fresh, initialised Context on its own domain id; shut down afterwards."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=next_domain_id())
    yield ctx
    ctx.try_shutdown()


@pytest.fixture
def child_env(ros_context) -> dict[str, str]:
    """Environment of a child process on this test's domain (localhost only, repo importable)."""
    root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_context.get_domain_id()),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env['PYTHONPATH'] = os.pathsep.join(p for p in (root, env.get('PYTHONPATH')) if p)
    return env


@pytest.fixture
def run_bench(child_env, tmp_path):
    """Run ``bench/<script>`` with ``args`` on this test's domain; return (process, JSON).

    The script's own rclpy context lives in its process; the test's context only reserves
    the domain id (``child_env``).  ``--json`` is added; the JSON is None when the script
    wrote none.
    """
    import json
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]

    def run(script: str, args: list[str], timeout_s: float):
        out = tmp_path / f'{script}.json'
        proc = subprocess.run([sys.executable, str(root / 'bench' / script), *args,
                               '--json', str(out)], env=child_env, cwd=root, capture_output=True,
                              text=True, timeout=timeout_s)
        print(proc.stdout)
        return proc, (json.loads(out.read_text()) if out.exists() else None)
    return run


class Spinner:
    """A SingleThreadedExecutor on a daemon thread, spun in bounded slices."""

    def __init__(self, ctx: 'rclpy.Context') -> None:
        self.executor = SingleThreadedExecutor(context=ctx)
        self.nodes: list[Node] = []
        self._stop = threading.Event()
        self.errors: list[BaseException] = []
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                self.executor.spin_once(timeout_sec=0.02)
        except BaseException as err:  # reported by the fixture
            if not self._stop.is_set():
                self.errors.append(err)

    def add(self, node: Node) -> Node:
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def remove(self, node: Node) -> None:
        self.executor.remove_node(node)
        self.nodes.remove(node)
        node.destroy_node()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10.0)
        assert not self._thread.is_alive(), 'executor thread did not stop'
        for node in list(self.nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        self.nodes.clear()
        self.executor.shutdown(timeout_sec=1.0)


@pytest.fixture
def spinner(ros_context) -> Iterator[Spinner]:
    s = Spinner(ros_context)
    yield s
    s.stop()
    assert not s.errors, f'executor thread raised: {s.errors!r}'


class Probe(Node):
    """Test-side node: feeds wheel states, records wrenches and slips, sets parameters.

    Parameters
    ----------
    wheels : sequence of str
        Wheel names of the node under test.
    target : str
        Fully qualified name of the node under test.
    input_qos : QoSProfile
        QoS of the input publishers (default reliable depth 10; sensor data for the other
        kind).
    """

    def __init__(self, wheels, target='/tire_node', input_qos: QoSProfile | None = None,
                 **kwargs) -> None:
        super().__init__('probe', **kwargs)
        qos = input_qos if input_qos is not None else 10
        self.wheels = list(wheels)
        self.twist = {w: self.create_publisher(TwistStamped, f'{w}/twist', qos) for w in wheels}
        self.load = {w: self.create_publisher(Float64, f'{w}/load', qos) for w in wheels}
        self.camber = {w: self.create_publisher(Float64, f'{w}/camber', qos) for w in wheels}
        self.deflection = {w: self.create_publisher(Float64, f'{w}/deflection', qos)
                           for w in wheels}
        self.clock_pub = self.create_publisher(Clock, '/clock', 10)
        self.wrenches: dict[str, list[tuple[float, int, tuple[float, ...], str]]] = {
            w: [] for w in wheels}
        self.slips: dict[str, list[tuple[float, tuple[float, ...], str]]] = {
            w: [] for w in wheels}
        self.wrench_subs = [self.create_subscription(
            WrenchStamped, f'{w}/wrench', self._on_wrench(w), 1000) for w in wheels]
        self.slip_subs = [self.create_subscription(
            Float64MultiArray, f'{w}/slip', self._on_slip(w), qos_profile_sensor_data)
            for w in wheels]
        self.param_client = self.create_client(SetParameters, f'{target}/set_parameters')
        self._lock = threading.Lock()

    def _on_wrench(self, w):
        def cb(m):
            f, t = m.wrench.force, m.wrench.torque
            stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            with self._lock:
                self.wrenches[w].append((time.monotonic(), stamp, (f.x, f.y, f.z, t.x, t.y, t.z),
                                         m.header.frame_id))
        return cb

    def _on_slip(self, w):
        def cb(m):
            with self._lock:
                self.slips[w].append((time.monotonic(), tuple(m.data), m.layout.dim[0].label))
        return cb

    # -- inputs
    def feed(self, w, Vx=0.0, Vy=0.0, omega=0.0, yaw_rate=0.0, Fz=None, gamma=None,
             rho=None) -> None:
        m = TwistStamped()
        m.header.stamp = self.get_clock().now().to_msg()
        m.twist.linear.x, m.twist.linear.y = float(Vx), float(Vy)
        m.twist.angular.y, m.twist.angular.z = float(omega), float(yaw_rate)
        self.twist[w].publish(m)
        if Fz is not None:
            self.load[w].publish(Float64(data=float(Fz)))
        if gamma is not None:
            self.camber[w].publish(Float64(data=float(gamma)))
        if rho is not None:
            self.deflection[w].publish(Float64(data=float(rho)))

    def publish_clock(self, t_ns: int) -> None:
        m = Clock()
        m.clock.sec, m.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
        self.clock_pub.publish(m)

    # -- outputs
    def last(self, w) -> tuple[float, ...] | None:
        with self._lock:
            return self.wrenches[w][-1][2] if self.wrenches[w] else None

    def after(self, w, t_ns: int) -> tuple[float, ...] | None:
        """The latest wrench of `w` stamped later than `t_ns`, or None."""
        with self._lock:
            for _, stamp, v, _ in reversed(self.wrenches[w]):
                if stamp > t_ns:
                    return v
                break
        return None

    def fresh(self, node, w, timeout_s: float = 5.0, n_after: int = 0, **feed):
        """Feed `feed` until the node holds it, then return a wrench computed from it.

        Counting messages is not enough under load: a backlog of older wrenches may still be
        queued. The node's input arrays show when the inputs arrived; any wrench stamped
        later (plus `n_after` steps) used them.
        """
        i = node.config.wheels.index(w)
        inp = node._inputs
        want = {'Vx': inp.Vx, 'Vy': inp.Vy, 'omega': inp.omega, 'yaw_rate': inp.yaw_rate,
                'gamma': inp.gamma, 'rho': inp.rho}

        def held():
            self.feed(w, **feed)
            ok = all(arr[i] == float(feed[k]) for k, arr in want.items() if k in feed)
            if feed.get('Fz') is not None:
                ok = ok and inp.Fz[i] == max(float(feed['Fz']), 0.0)
            return ok
        assert wait_until(held, timeout_s, 0.005), f'{w}: inputs {feed} not received'
        t_ns = node.get_clock().now().nanoseconds + n_after * node._period_ns

        def computed():
            self.feed(w, **feed)
            return self.after(w, t_ns) is not None
        assert wait_until(computed, timeout_s + n_after * node._period_ns * 1e-9, 0.005)
        return self.after(w, t_ns)

    def count(self, w) -> int:
        with self._lock:
            return len(self.wrenches[w])

    def clear(self) -> None:
        with self._lock:
            for v in self.wrenches.values():
                v.clear()
            for v in self.slips.values():
                v.clear()

    def matched(self) -> bool:
        """Every input publisher and output subscription is matched with the node."""
        pubs = [*self.twist.values(), *self.load.values()]
        return all(p.get_subscription_count() > 0 for p in pubs) and all(
            s.get_publisher_count() > 0 for s in self.wrench_subs)

    # -- parameters through the real rcl_interfaces/srv/SetParameters service
    def set_params(self, timeout_s: float = 10.0, **values) -> list:
        """Send one SetParameters request; names with '__' are written with '.'."""
        assert self.param_client.wait_for_service(timeout_sec=timeout_s), 'no param service'
        req = SetParameters.Request()
        req.parameters = [Parameter(k.replace('__', '.'), value=v).to_parameter_msg()
                          for k, v in values.items()]
        return self.call(req, timeout_s).results

    def set_raw(self, msgs, timeout_s: float = 10.0) -> list:
        """Send ParameterMsg objects as they are (e.g. NOT_SET or odd types)."""
        assert self.param_client.wait_for_service(timeout_sec=timeout_s), 'no param service'
        req = SetParameters.Request()
        req.parameters = list(msgs)
        return self.call(req, timeout_s).results

    def call(self, req, timeout_s: float):
        fut = self.param_client.call_async(req)
        assert wait_until(fut.done, timeout_s), 'SetParameters call timed out'
        return fut.result()


def finite(values) -> bool:
    return all(math.isfinite(v) for v in values)


@pytest.fixture
def model_factory():
    """The model factory the node gets (the real one; tests may wrap it)."""
    from pac2002_ros.model.transient import make_model

    return make_model


@pytest.fixture
def make_tire(spinner, ros_context, model_factory):
    """``make_tire(wheels=('wheel',), **params)`` -> (TireNode, Probe), both spinning."""
    from pac2002_ros.node import TireNode

    def make(wheels=('wheel',), probe_qos=None, **params):
        overrides = [Parameter('wheels', value=list(wheels))]
        overrides += [Parameter(k.replace('__', '.'), value=v) for k, v in params.items()]
        node = TireNode(context=ros_context, parameter_overrides=overrides,
                        model_factory=model_factory)
        probe = Probe(wheels, context=ros_context, input_qos=probe_qos)
        spinner.add(node)
        spinner.add(probe)
        assert wait_until(probe.matched, 10.0), 'discovery did not match the probe and the node'
        return node, probe

    return make


@pytest.fixture(name='wait_until')
def wait_until_fixture():
    """The bounded polling helper, for test modules (importlib mode cannot import conftest)."""
    return wait_until


@pytest.fixture(scope='session')
def tire_params():
    """The packaged default tire, as the node reads it."""
    from pac2002_ros.model.params import read_tir
    from pac2002_ros.resources import default_tir_path

    return read_tir(default_tir_path())


def free_rolling_omega(P, Vx: float, Fz: float) -> float:
    """Spin rate [rad/s] with Re·Ω = Vx (kappa = 0), by fixed-point iteration on E19-E21."""
    from pac2002_ros.model import backend
    from pac2002_ros.model.common import rolling_radius

    dpi = (P.INFLPRES - P.NOMPRES) / P.NOMPRES
    omega = Vx / P.UNLOADED_RADIUS
    for _ in range(50):
        Re, _ = rolling_radius(backend.PY, P, Fz, omega, dpi)
        omega = Vx / Re
    return omega


@pytest.fixture(name='free_rolling_omega')
def free_rolling_omega_fixture():
    return free_rolling_omega


def direct(P, name: str, n_steps: int, dt: float, Vx, Vy, omega, yaw_rate, gamma, Fz):
    """The model called directly: `n_steps` steps at constant inputs, the last TireForces."""
    import numpy as np

    from pac2002_ros.model.transient import WheelState, make_model

    model = make_model(name, [P], n_wheels=1)
    w = WheelState(*(np.array([float(v)]) for v in (Vx, Vy, omega, yaw_rate, gamma, Fz)))
    for _ in range(n_steps):
        out = model.step(dt, w)
    return out


@pytest.fixture(name='direct')
def direct_fixture():
    return direct


@pytest.fixture
def make_probe(spinner, ros_context):
    """``make_probe(wheels, target='/tire_node')`` -> a spinning Probe (no node under test)."""
    def make(wheels, target='/tire_node', input_qos=None):
        return spinner.add(Probe(wheels, target=target, context=ros_context, input_qos=input_qos))
    return make
