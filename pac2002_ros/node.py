"""The ROS 2 tire-force node: one PAC2002 tire model per wheel, stepped at a fixed rate.

``tire_node`` (console script) / ``python -m pac2002_ros.node``. Topics, parameters, QoS and
the handling of missing, stale, NaN and out-of-range inputs are documented in README
"ROS 2 node"; the conventions live in ros_io.py, the parameters in ros_params.py.

Glue only (STYLE §3.8): subscription callbacks copy message fields into preallocated per-wheel
arrays (zero-order hold); a timer at ``rate_hz`` takes dt from the node clock (wall or
``use_sim_time``), sub-steps the model with steps of exactly 1/rate_hz, and publishes one
wrench (and every ``slip_decimation``-th step a slip vector) per wheel; parameter changes are
validated as a whole batch and committed in one place. Everything runs on the executor thread.
"""

import argparse
from collections.abc import Callable, Sequence
import logging
import math
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException, ParameterNotDeclaredException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from pac2002_ros import diagnostics, ros_io, ros_params, ros_wire
from pac2002_ros.errors import Pac2002Error
from pac2002_ros.model.hub import hub_kinematics_one, road_wrench_one
from pac2002_ros.ros_io import (
    INPUT_QOS,
    OUTPUT_QOS,
    TOPIC_CAMBER,
    TOPIC_DEFLECTION,
    TOPIC_LOAD,
    TOPIC_SLIP,
    TOPIC_TWIST,
    TOPIC_WRENCH,
    UNREADABLE,
    WheelInputs,
    WheelOutputs,
    wheel_topic,
)
from pac2002_ros.ros_params import NodeConfig

NODE_NAME = 'tire_node'
TOPIC_ODOM = 'odom'                  # hub input: W/odom (nav_msgs/Odometry)
TOPIC_DIAGNOSTICS = '/diagnostics'
EXECUTORS = ('events', 'single')
WARN_PERIOD_S = 5.0          # throttle of the per-wheel input warnings [s] (steady time)
SPIN_BATCH = 1000            # spin_once calls between two Context.ok() checks (node.spin)
_NS = 1_000_000_000

ModelFactory = Callable[..., Any]

__all__ = ['EXECUTORS', 'NODE_NAME', 'TireNode', 'main', 'make_executor', 'spin']


def _default_factory(name: str, params: Sequence[Any], **kwargs: Any) -> Any:
    """``pac2002_ros.model.transient.make_model`` (imported on first use)."""
    from pac2002_ros.model.transient import make_model

    return make_model(name, params, **kwargs)


def _rclpy_odometry(data: bytes) -> ros_wire.Odometry:
    """Read an Odometry with rclpy (the kinds ros_wire leaves to it, ros_wire.OTHER_KINDS)."""
    m = deserialize_message(data, Odometry)
    p, q = m.pose.pose.position, m.pose.pose.orientation
    v, w = m.twist.twist.linear, m.twist.twist.angular
    return ros_wire.Odometry(m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id,
                             m.child_frame_id, p.x, p.y, p.z, q.x, q.y, q.z, q.w,
                             v.x, v.y, v.z, w.x, w.y, w.z)


def _model_types() -> tuple[Any, Any]:
    """``WheelState`` (the model's inputs) and ``TireForces`` (outputs) of the model package."""
    from pac2002_ros.model.transient import TireForces, WheelState

    return WheelState, TireForces


class _RosLogHandler(logging.Handler):
    """Forward ``pac2002_ros`` log records (e.g. .tir read warnings) to a node's logger."""

    def __init__(self, logger: Any) -> None:
        super().__init__(logging.INFO)
        self._logger = logger

    def emit(self, record: logging.LogRecord) -> None:
        """Send `record` to the rclpy logger at the matching severity."""
        msg = record.getMessage()
        if record.levelno >= logging.ERROR:
            self._logger.error(msg)
        elif record.levelno >= logging.WARNING:
            self._logger.warning(msg)
        else:
            self._logger.info(msg)


class TireNode(Node):
    """Tire forces of N wheels from their wheel states (README "ROS 2 node").

    Parameters
    ----------
    node_name : str
        Node name (default ``tire_node``).
    model_factory : callable, optional
        ``factory(name, params_list, n_wheels=, turn_slip=, preset=) -> model`` with the
        ``TransientModel`` interface (``step``, ``set_params``, ``reset``); default
        ``pac2002_ros.model.transient.make_model``.
    **kwargs
        Passed to ``rclpy.node.Node`` (``context``, ``namespace``, ``parameter_overrides``,
        ...).

    Raises
    ------
    ParamError
        An invalid startup parameter or an unreadable .tir file.
    """

    def __init__(self, node_name: str = NODE_NAME, *, model_factory: ModelFactory | None = None,
                 **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._log_handler = _RosLogHandler(self.get_logger())
        pkg_logger = logging.getLogger('pac2002_ros')
        pkg_logger.addHandler(self._log_handler)
        if pkg_logger.level == logging.NOTSET:
            pkg_logger.setLevel(logging.INFO)
        self._factory = model_factory or _default_factory
        try:
            cfg = ros_params.declare(self)
            self._model = self._build_model(cfg)
            self._vertical = self._vertical_models(cfg)
        except BaseException:
            self.destroy_node()   # no half-built node left behind (detaches the logging)
            raise
        self._cfg: NodeConfig = cfg
        n = len(cfg.wheels)
        self._n = n
        self._inputs = inp = WheelInputs(n)
        self._out = WheelOutputs(cfg.frame_id)
        self._fz = [0.0] * n                # load given to the model this step [N]
        self._last_fxy = ([0.0] * n, [0.0] * n)  # Fx, Fy of the last step (E116 terms) [N]
        # One WheelState for the node's life: its lists are updated in place (zero-order hold).
        wheel_state, tire_forces = _model_types()
        self._wheel = wheel_state(inp.Vx, inp.Vy, inp.omega, inp.yaw_rate, inp.gamma, self._fz)
        self._zero_rows = [(0.0,) * len(tire_forces._fields)] * n
        self._live = [False] * n            # wheel had fresh, valid inputs at the last step
        self._mask = [np.arange(n) == i for i in range(n)]
        self._period_ns = max(1, round(_NS / cfg.rate_hz))
        self._t_model_ns: int | None = None  # clock time the model has been advanced to
        # receive time given to twist and load messages: the clock at the last timer
        # callback (no clock read per message; staleness is judged at step resolution)
        self._rx_ns = max(self._now_ns(), 1)
        self._warned: dict[tuple[str, int], float] = {}
        self._pending: tuple[Any, NodeConfig, Any, Any] | None = None
        # counters: timer callbacks that stepped, model steps, wrench rounds published (one
        # wrench per wheel each), model steps of a clamped gap whose wrench was not published
        # (only the gap's last one is), rejected input messages, clamped clock gaps, grid
        # steps not integrated because a gap was clamped, clock jumps back, non-finite model
        # outputs, failed model steps. Invariant: steps == published + unpublished.
        self.stats = {'ticks': 0, 'steps': 0, 'published': 0, 'unpublished': 0,
                      'rejected': 0, 'clamped': 0, 'skipped': 0, 'jumps_back': 0,
                      'nonfinite': 0, 'errors': 0, 'late': 0}
        self._init_hub_and_diagnostics(cfg)
        self._wrench_pubs = []
        self._slip_pubs = []
        for i, w in enumerate(cfg.wheels):
            self._wrench_pubs.append(self.create_publisher(
                ros_io.WrenchStamped, wheel_topic(w, TOPIC_WRENCH), OUTPUT_QOS))
            self._slip_pubs.append(self.create_publisher(
                ros_io.Float64MultiArray, wheel_topic(w, TOPIC_SLIP), OUTPUT_QOS))
            if cfg.input[i] == 'hub':   # the wheel body's pose and twist (README)
                self.create_subscription(Odometry, wheel_topic(w, TOPIC_ODOM),
                                         self._odom_cb(i), INPUT_QOS, raw=True)
                continue
            # raw (serialized) inputs: ros_io parses the few doubles needed (~1 µs)
            self.create_subscription(ros_io.TwistStamped, wheel_topic(w, TOPIC_TWIST),
                                     self._twist_cb(i), INPUT_QOS, raw=True)
            self.create_subscription(ros_io.Float64, wheel_topic(w, TOPIC_LOAD),
                                     self._load_cb(i), INPUT_QOS, raw=True)
            self.create_subscription(ros_io.Float64, wheel_topic(w, TOPIC_CAMBER),
                                     self._camber_cb(i), INPUT_QOS, raw=True)
            self.create_subscription(ros_io.Float64, wheel_topic(w, TOPIC_DEFLECTION),
                                     self._deflection_cb(i), INPUT_QOS, raw=True)
        self._last_rows: list[tuple[float, ...]] | None = None
        self.add_pre_set_parameters_callback(self._pre_set)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)
        self._timer = self.create_timer(self._period_ns / _NS, self._on_timer)
        self.get_logger().info(
            f'{n} wheel(s) {list(cfg.wheels)} at {cfg.rate_hz:g} Hz, model '
            f'{cfg.transient_model}, tire {cfg.tir_path}')

    # ----------------------------------------------------------------- configuration

    @property
    def config(self) -> NodeConfig:
        """The configuration in use (replaced as a whole on every accepted change)."""
        return self._cfg

    @property
    def model(self) -> Any:
        """The tire model in use."""
        return self._model

    def _build_model(self, cfg: NodeConfig) -> Any:
        """Build the model of `cfg` (fresh transient states), mirrored wheels wrapped."""
        model = self._factory(cfg.transient_model, list(cfg.wheel_params),
                              n_wheels=len(cfg.wheels), turn_slip=cfg.turn_slip,
                              preset=cfg.preset)
        if any(cfg.mirror):   # spec §1.5: W.side differs from the tire's TYRESIDE
            from pac2002_ros.model.side import MirroredModel

            model = MirroredModel(model, cfg.mirror)
        return model

    @staticmethod
    def _vertical_models(cfg: NodeConfig) -> list[Any]:
        """VerticalModel per wheel in ``deflection`` or hub mode (None for ``load`` wheels)."""
        from pac2002_ros.model.vertical import VerticalModel

        return [VerticalModel(p, cfg.preset) if v == 'deflection' or m == 'hub' else None
                for p, v, m in zip(cfg.wheel_params, cfg.vertical, cfg.input, strict=True)]

    def set_parameters_atomically(self, parameter_list: list[Any]) -> SetParametersResult:
        """As rclpy's, naming the undeclared parameters (rclpy 7.1.6 reports an empty list).

        Both parameter services call this method.
        """
        missing = [p.name for p in parameter_list if not self.has_parameter(p.name)]
        if missing:
            raise ParameterNotDeclaredException(missing)
        return super().set_parameters_atomically(parameter_list)

    def _pre_set(self, parameters: list[Any]) -> list[Any]:
        """Coerce integer literals for floating-point parameters (and vice versa)."""
        return ros_params.coerce(self._cfg, parameters)

    def _on_set(self, parameters: list[Any]) -> SetParametersResult:
        """Validate the whole batch: build the candidate config (and model) or reject."""
        self._pending = None
        try:
            cand = ros_params.apply(self._cfg, parameters)
            model = vertical = None
            if cand is not self._cfg:
                if ros_params.needs_new_model(self._cfg, cand):
                    model = self._build_model(cand)
                elif cand.wheel_params != self._cfg.wheel_params:
                    self._build_model(cand)   # dry run (~0.1 ms): the model accepts them
                vertical = self._vertical_models(cand)
        except Pac2002Error as err:
            return SetParametersResult(successful=False, reason=str(err))
        except Exception as err:  # the outermost layer: reject and run on (STYLE §3.6)
            return SetParametersResult(successful=False,
                                       reason=f'{type(err).__name__}: {err}')
        self._pending = (parameters, cand, model, vertical)
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: list[Any]) -> None:
        """Commit the candidate validated by `_on_set` for this batch."""
        pending, self._pending = self._pending, None
        if pending is None or pending[0] is not parameters or pending[1] is self._cfg:
            return
        _, cand, model, vertical = pending
        old = self._cfg
        if model is not None:
            self._model = model   # fresh states; the held inputs stay valid
            self.get_logger().info(
                f'model {cand.transient_model} (turn_slip={cand.turn_slip}, preset='
                f'{cand.preset}) on tire {cand.tir_path}: transient states re-initialised')
        else:
            for i, (a, b) in enumerate(zip(old.wheel_params, cand.wheel_params, strict=True)):
                if a is not b:
                    self._model.set_params(i, b)   # states kept
        if cand.frame_id != old.frame_id:
            self._out.set_frames(self._frames(cand))
        self._vertical = vertical
        self._cfg = cand

    # ----------------------------------------------------------------- inputs

    def _warn(self, kind: str, i: int, text: str) -> None:
        """Log a warning for (kind, wheel) at most once every WARN_PERIOD_S."""
        now = time.monotonic()
        if now - self._warned.get((kind, i), -math.inf) >= WARN_PERIOD_S:
            self._warned[(kind, i)] = now
            self.get_logger().warning(text)

    def _rejected(self, i: int, topic: str, reason: str, value: Any) -> None:
        """Count and report a rejected input message (throttled)."""
        self.stats['rejected'] += 1
        self._wheel_rejected[i] += 1
        self._warn('in:' + topic, i, f'{wheel_topic(self._cfg.wheels[i], topic)}: {reason} '
                   f'({value}); message ignored, last good value kept')

    def _now_ns(self) -> int:
        """Node-clock time [ns] (ROS time under use_sim_time)."""
        return self.get_clock().now().nanoseconds

    def _twist_cb(self, i: int) -> Callable[[bytes], None]:
        set_twist, parse = self._inputs.set_twist, ros_io.parse_twist

        def cb(data: bytes) -> None:
            v = parse(data)
            if v is None:
                self._rejected(i, TOPIC_TWIST, UNREADABLE, f'{len(data)} bytes')
                return
            reason = set_twist(i, *v, self._rx_ns)
            if reason is not None:
                self._rejected(i, TOPIC_TWIST, reason, 'Vx={} Vy={} Ω={} ψ̇={}'.format(*v))
        return cb

    def _load_cb(self, i: int) -> Callable[[bytes], None]:
        set_load, parse = self._inputs.set_load, ros_io.parse_float64

        def cb(data: bytes) -> None:
            value = parse(data)
            if value is None:
                self._rejected(i, TOPIC_LOAD, UNREADABLE, f'{len(data)} bytes')
                return
            reason = set_load(i, value, self._rx_ns)
            if reason is not None:
                self._rejected(i, TOPIC_LOAD, reason, f'Fz={value} N')
        return cb

    def _camber_cb(self, i: int) -> Callable[[bytes], None]:
        def cb(data: bytes) -> None:
            value = ros_io.parse_float64(data)
            if value is None:
                self._rejected(i, TOPIC_CAMBER, UNREADABLE, f'{len(data)} bytes')
                return
            reason = self._inputs.set_camber(i, value)
            if reason is not None:
                self._rejected(i, TOPIC_CAMBER, reason, f'γ={value} rad')
        return cb

    def _deflection_cb(self, i: int) -> Callable[[bytes], None]:
        def cb(data: bytes) -> None:   # the true clock: the deflection rate needs it
            value = ros_io.parse_float64(data)
            if value is None:
                self._rejected(i, TOPIC_DEFLECTION, UNREADABLE, f'{len(data)} bytes')
                return
            reason = self._inputs.set_deflection(i, value, max(self._now_ns(), 1))
            if reason is not None:
                self._rejected(i, TOPIC_DEFLECTION, reason, f'ρ={value} m')
        return cb

    # ----------------------------------------------------------------- stepping

    def _update_live(self, now: int) -> None:
        """Decide per wheel whether its inputs are present and fresh; set the model load."""
        cfg, inp = self._cfg, self._inputs
        timeout = round(cfg.input_timeout * _NS)
        for i in range(self._n):
            src = inp.load_ns[i] if (cfg.vertical[i] == 'load' and cfg.input[i] == 'road') \
                else inp.deflection_ns[i]   # deflection and hub input: Fz from rho
            tw = inp.twist_ns[i]
            ok = tw > 0 and src > 0 and (
                timeout == 0 or (now - tw <= timeout and now - src <= timeout))
            if ok != self._live[i]:
                self._live[i] = ok
                self._model.reset(self._mask[i])
                w = cfg.wheels[i]
                if ok:
                    self.get_logger().info(f'{w}: inputs present, stepping the tire model')
                elif tw and src:
                    self._warn('stale', i, f'{w}: inputs older than {cfg.input_timeout:g} s; '
                               'publishing a zero wrench, transient states reset')
            if not (tw and src):
                w = cfg.wheels[i]
                need = (f'{w}/{TOPIC_ODOM}' if cfg.input[i] == 'hub'
                        else f'{w}/{TOPIC_TWIST} and {w}/{cfg.vertical[i]}')
                self._warn('missing', i, f'{w}: waiting for {need}; publishing a zero wrench')
            if not ok:
                self._fz[i] = 0.0
            elif cfg.vertical[i] == 'load' and cfg.input[i] == 'road':
                self._fz[i] = inp.Fz[i]
            else:   # Fz from deflection (vertical.py), E116 terms from the last step
                self._fz[i] = float(self._vertical[i].force(
                    inp.rho[i], inp.rho_dot[i], inp.gamma[i], inp.omega[i],
                    self._last_fxy[0][i], self._last_fxy[1][i]))

    def _restamp(self, now: int) -> None:
        """Give every input received so far the time `now` (e.g. before the first /clock)."""
        inp = self._inputs
        for stamps in (inp.twist_ns, inp.load_ns, inp.deflection_ns):
            for i, s in enumerate(stamps):
                if s:
                    stamps[i] = max(now, 1)

    def _on_timer(self) -> None:
        """Advance the model to the clock in steps of 1/rate_hz and publish (executor thread)."""
        now = self._now_ns()
        self._rx_ns = max(now, 1)
        h = self._period_ns
        t = self._t_model_ns
        if t is None:   # the first step: what arrived before counts as received now
            t = now - h
            self._restamp(now)
        lag = now - t
        if lag <= 0:
            if lag < -h:   # the clock went back (e.g. a simulation restart)
                self._t_model_ns = now
                self._model.reset()
                self.stats['jumps_back'] += 1
                self.get_logger().warning(
                    f'clock jumped back by {-lag / _NS:.6g} s; transient states reset')
            return
        n = max(1, (lag + h // 2) // h)
        n_max = max(1, round(self._cfg.max_catchup * _NS / h))
        clamped = n > n_max
        if clamped:
            self.stats['clamped'] += 1
            self.stats['skipped'] += n - n_max
            self._warn('catchup', -1, f'clock advanced {lag / _NS:.6g} s since the last step '
                       f'(pause or time jump); integrating only {n_max * h / _NS:.6g} s')
            n, t = n_max, now - n_max * h
        self._update_live(now)
        if n > 1:
            self.stats['late'] += 1
        t_cpu = time.perf_counter()
        wheel = self._wheel
        dt = h / _NS
        step = self._step_rows
        try:
            for k in range(1, n + 1):
                try:
                    rows = step(dt, wheel)
                except Exception as err:   # a model failure must not stop the node
                    if not self.context.ok():
                        return
                    rows = self._model_failed(err)
                # one wrench per step (a late tick catches up with all of them); after a
                # clamped gap (pause, time jump) only the last one
                if not clamped or k == n:
                    self._publish(t + k * h, rows)
        except Exception:
            if self.context.ok():
                raise
            return   # shutdown (SIGINT/SIGTERM) during the callback: publishing is over
        self._step_times.append(time.perf_counter() - t_cpu)
        stats = self.stats
        stats['ticks'] += 1
        stats['steps'] += n
        if clamped:
            stats['unpublished'] += n - 1
        # committed last: whoever sees the model time also sees the steps that reached it
        self._t_model_ns = t + n * h

    def _step_rows(self, dt: float, wheel: Any) -> list[tuple[float, ...]]:
        """One model step as per-wheel rows of the TireForces fields.

        ``step_rows`` of the package's models; any other model's ``step`` (TireForces of
        arrays, e.g. a test double) is converted.
        """
        model = self._model
        fast = getattr(model, 'step_rows', None)
        if fast is not None:
            return fast(dt, wheel)
        return list(zip(*(np.asarray(f, dtype=float).tolist() for f in model.step(dt, wheel)),
                        strict=True))

    def _publish(self, stamp: int, rows: list[tuple[float, ...]]) -> None:
        """Publish one wrench (and maybe one slip) per wheel; never a non-finite number."""
        sec, nanosec = divmod(stamp, _NS)
        cfg, out, live, pubs = self._cfg, self._out, self._live, self._wrench_pubs
        fill = out.fill_wrench
        center = cfg.output_point == 'wheel_center'
        hub = self._hub
        dec = cfg.slip_decimation
        slip = dec > 0 and self.stats['published'] % dec == 0
        self._last_rows = rows
        fxy = self._last_fxy
        for i, r in enumerate(rows):
            Fx, Fy, Fz, Mx, My, Mz = v = r[:6]
            fxy[0][i], fxy[1][i] = Fx, Fy
            Rl = r[12]
            if not live[i]:
                v = (0.0,) * 6
            elif (Fx + Fy + Fz + Mx + My + Mz + Rl) * 0.0 != 0.0:     # NaN or Inf somewhere
                v = self._nonfinite(i, v)
            elif hub[i] is not None:   # hub input: road on wheel, at the centre, fixed frame
                v = self._hub_wrench(i, v)
            elif center:
                v = (Fx, Fy, Fz, *ros_io.to_wheel_center(Fx, Fy, Mx, My, Rl), Mz)
            pubs[i].publish(fill(i, sec, nanosec, *v))
            if slip:
                s = (*r[6:12], Rl) if live[i] else (0.0,) * 7
                s = tuple(x if x * 0.0 == 0.0 else 0.0 for x in s)
                self._slip_pubs[i].publish(out.fill_slip(i, s))
        self.stats['published'] += 1

    def _model_failed(self, err: Exception) -> Any:
        """Handle a model step that raised (never seen in the tests): reset, zeros, log."""
        self.stats['errors'] += 1
        for i in range(self._n):
            self._wheel_errors[i] += 1
        self._model.reset()
        self.get_logger().error(f'tire model step failed: {type(err).__name__}: {err}; '
                                'published zeros, transient states reset',
                                throttle_duration_sec=WARN_PERIOD_S)
        return self._zero_rows

    def _nonfinite(self, i: int, v: tuple[float, ...]) -> tuple[float, ...]:
        """Last guard: a non-finite model output becomes a zero wrench and a state reset."""
        self.stats['nonfinite'] += 1
        self._wheel_errors[i] += 1
        self._model.reset(self._mask[i])
        self.get_logger().error(f'{self._cfg.wheels[i]}: non-finite model output {v}; '
                                'published zeros, transient states reset',
                                throttle_duration_sec=WARN_PERIOD_S)
        return (0.0,) * 6

    # ----------------------------------------------------------------- hub input (issue 10)

    def _init_hub_and_diagnostics(self, cfg: NodeConfig) -> None:
        """State of the hub-input wheels and of /diagnostics (called once from __init__)."""
        n = len(cfg.wheels)
        # per hub wheel: (HubKinematics, wheel-centre position) of the last accepted W/odom
        self._hub: list[Any] = [None] * n
        self._hub_frame = [''] * n          # header.frame_id of the last accepted W/odom
        self._wheel_rejected = [0] * n
        self._wheel_errors = [0] * n
        self._step_times: list[float] = []
        self._status_book = diagnostics.StatusBook(self.get_name(), cfg.wheels)
        self._diag_pub = self.create_publisher(DiagnosticArray, TOPIC_DIAGNOSTICS, 10)
        self._diag_timer = self.create_timer(diagnostics.PERIOD_S, self._on_diagnostics,
                                             clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _frames(self, cfg: NodeConfig) -> list[str]:
        """header.frame_id per wheel: W.frame_id, or the W/odom frame for hub wheels."""
        return [self._hub_frame[i] if cfg.input[i] == 'hub' and self._hub_frame[i] else f
                for i, f in enumerate(cfg.frame_id)]

    def _odom_cb(self, i: int) -> Callable[[bytes], None]:
        inp = self._inputs

        def cb(data: bytes) -> None:
            o = ros_wire.parse_odometry(data, _rclpy_odometry)
            if o is None:   # unreadable bytes: a rejected message, never a crash
                self._rejected(i, TOPIC_ODOM, UNREADABLE, f'{len(data)} bytes')
                return
            frame = o.frame_id
            pos, quat = (o.px, o.py, o.pz), (o.qx, o.qy, o.qz, o.qw)
            lin, ang = (o.vx, o.vy, o.vz), (o.wx, o.wy, o.wz)
            cfg = self._cfg
            k = hub_kinematics_one(pos, quat, lin, ang, cfg.road_height,
                                   cfg.wheel_params[i].UNLOADED_RADIUS)
            if not k.valid:
                self._rejected(i, TOPIC_ODOM, 'not finite, overflowing, or not a unit '
                               'quaternion', f'position={pos} orientation={quat}')
                return
            reason = inp.set_twist(i, k.Vx, k.Vy, k.omega, k.yaw_rate, self._rx_ns)
            if reason is not None:
                self._rejected(i, TOPIC_ODOM, reason, f'Vx={k.Vx} Vy={k.Vy} Ω={k.omega} '
                               f'ψ̇={k.yaw_rate}')
                return
            inp.gamma[i] = k.gamma
            inp.rho[i] = k.rho                   # 0 when lifted: Fz = 0, states reset
            inp.rho_dot[i] = k.rho_dot
            inp.deflection_ns[i] = self._rx_ns
            self._hub[i] = (k, pos)
            if frame != self._hub_frame[i]:
                self._hub_frame[i] = frame
                self._out.set_frames(self._frames(cfg))
        return cb

    def _hub_wrench(self, i: int, v: tuple[float, ...]) -> tuple[float, ...]:
        """Model wrench at C (contact axes) -> road on wheel at the centre, fixed frame."""
        k, pos = self._hub[i]
        f, m = road_wrench_one(k.axes, k.contact, pos, v[:3], v[3:6])
        return (*f, *m)

    def _on_diagnostics(self) -> None:
        """Publish /diagnostics: one status per wheel and one for the node (steady 1 Hz)."""
        try:
            self._publish_diagnostics()
        except Exception as err:   # diagnostics must never stop the node
            if self.context.ok():
                self.get_logger().error(f'/diagnostics: {type(err).__name__}: {err}',
                                        throttle_duration_sec=WARN_PERIOD_S)

    def _publish_diagnostics(self) -> None:
        cfg, book = self._cfg, self._status_book
        statuses = []
        fz, inp = self._fz, self._inputs
        for i in range(self._n):
            src = inp.load_ns[i] if (cfg.vertical[i] == 'load' and cfg.input[i] == 'road') \
                else inp.deflection_ns[i]
            slips = self._last_slips(i)
            side = cfg.side[i] or f'as measured ({cfg.wheel_tires[i].TYRESIDE})'
            if cfg.mirror[i]:
                side += ', mirrored'
            statuses.append(book.wheel_status(i, diagnostics.WheelSample(
                received=bool(inp.twist_ns[i] and src), live=self._live[i],
                lifted=self._live[i] and fz[i] <= 0.0, rejected=self._wheel_rejected[i],
                errors=self._wheel_errors[i], Fz=fz[i], kappa=slips[0], alpha=slips[1],
                tir_file=cfg.wheel_tir_path[i] or cfg.tir_path, side=side,
                model=cfg.transient_model, input=cfg.input[i])))
        times, self._step_times = self._step_times, []
        st = self.stats
        statuses.append(book.node_status(diagnostics.NodeSample(
            t_s=time.monotonic(), steps=st['steps'], late_ticks=st['late'],
            clamps=st['clamped'], step_times_s=times, rate_hz=cfg.rate_hz)))
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        for s in statuses:
            msg.status.append(DiagnosticStatus(
                level=bytes([s.level]), name=s.name, message=s.message,
                hardware_id=s.hardware_id,
                values=[KeyValue(key=k, value=v) for k, v in s.values]))
        self._diag_pub.publish(msg)

    def _last_slips(self, i: int) -> tuple[float, float]:
        """kappa, alpha of wheel `i` at the last step (0 before the first)."""
        last = self._last_rows
        return (last[i][6], last[i][7]) if last is not None and self._live[i] else (0.0, 0.0)

    def destroy_node(self) -> None:
        """Detach the log forwarding, then destroy the node."""
        logging.getLogger('pac2002_ros').removeHandler(self._log_handler)
        super().destroy_node()


def make_executor(kind: str = 'events', context: Any = None) -> Any:
    """Return an executor: ``'events'`` (rclpy.experimental.EventsExecutor) or ``'single'``.

    The EventsExecutor needs about half the CPU at 1 kHz, but on rclpy 7.1.6 a call into it
    from another thread of the same process (a service call, a publish to one of its
    subscriptions) never completes: use it only when everything runs on its thread.
    """
    if kind == 'events':
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    if kind == 'single':
        return SingleThreadedExecutor(context=context)
    raise ValueError(f'executor must be one of {EXECUTORS}, got {kind!r}')


def spin(executor: Any, context: Any = None) -> None:
    """Spin `executor` until its context shuts down.

    A ``spin_once`` loop: on rclpy 7.1.6 ``EventsExecutor.spin()`` did not fire timers in our
    runs (a 1 kHz timer stayed silent for seconds), while ``spin_once`` serves them at the full
    rate.  The loop watches a flag set by the context's shutdown callback (``Context.ok()``
    takes two locks: ~2 % of a core at 1 kHz) and re-checks ``ok()`` every SPIN_BATCH calls.
    """
    ctx = context if context is not None else rclpy.get_default_context()
    down = []
    ctx.on_shutdown(lambda: down.append(True))
    spin_once = executor.spin_once
    while not down and ctx.ok():
        try:
            for _ in range(SPIN_BATCH):
                spin_once(timeout_sec=0.5)
                if down:
                    break
        except Exception:
            if ctx.ok():
                raise
            break   # a callback that raced with shutdown


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='tire_node', description='PAC2002 tire-force node (parameters: --ros-args -p '
        'name:=value or --params-file; see README "ROS 2 node").')
    p.add_argument('--executor', choices=EXECUTORS, default='events',
                   help='events (default: least CPU) or single (SingleThreadedExecutor)')
    return p


def main(args: Sequence[str] | None = None) -> int:
    """Run the tire node until Ctrl-C or shutdown (the Jazzy ``main`` of ros2/demos).

    Parameters
    ----------
    args : sequence of str, optional
        Command line including the program name; default ``sys.argv``.

    Returns
    -------
    int
        0 on a normal end, 2 on an invalid startup parameter or tire file.
    """
    argv = list(sys.argv if args is None else args)
    opts = _parser().parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    try:
        node = TireNode()
        executor = make_executor(opts.executor)
        executor.add_node(node)
        spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (Pac2002Error, ParameterException) as err:
        print(f'tire_node: error: {err}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
