"""The ROS 2 tire-force node: one PAC2002 tire model per wheel, stepped at a fixed rate.

``tire_node`` (console script) / ``python -m pac2002_ros.node``. Topics, parameters, QoS and
the handling of missing, stale, NaN and out-of-range inputs are documented in README
"ROS 2 node"; the conventions live in ros_io.py, the parameters in ros_params.py.

Glue only (STYLE §3.8): subscription callbacks read the serialized messages (ros_wire.py) into
preallocated per-wheel arrays (zero-order hold, ros_io.WheelInputs); a timer at ``rate_hz``
takes the node clock (wall or ``use_sim_time``), lets stepping.StepClock decide the steps of
exactly 1/rate_hz and liveness.Liveness the state of each wheel, steps the model and
publishes one wrench per wheel per step (every ``wrench_decimation``-th; a slip vector every
``slip_decimation``-th wrench). Parameter changes are validated as a whole batch and
committed in one place. All of that runs on the executor thread; a change that needs a new
model (tire file, model, turn slip, preset) is built on a background thread
(rebuild.Builder) while the old model steps, and swapped in whole by the timer. The outermost
layer of every callback logs and continues on any exception (except during shutdown).
"""

import argparse
from collections.abc import Callable, Sequence
import logging
import signal
import sys
import threading
import time
import traceback
from typing import Any, NamedTuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException, ParameterNotDeclaredException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions

from pac2002_ros import diagnostics, ros_io, ros_params, ros_wire
from pac2002_ros.errors import Pac2002Error
from pac2002_ros.liveness import LIFTED, LIVE, MISSING, STALE, Change, Liveness, Throttle
from pac2002_ros.model.hub import hub_kinematics_one, road_wrench_one
from pac2002_ros.rebuild import Builder, freeze_heap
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
from pac2002_ros.stepping import STEP_COUNTERS, StepClock

NODE_NAME = 'tire_node'
TOPIC_ODOM = 'odom'                  # hub input: W/odom (nav_msgs/Odometry)
TOPIC_DIAGNOSTICS = '/diagnostics'
EXECUTORS = ('events', 'single')
WARN_PERIOD_S = 5.0          # throttle of the per-wheel input warnings [s] (steady time)
SPIN_BATCH = 1000            # spin_once calls between two Context.ok() checks (node.spin)
_NS = 1_000_000_000
# parameters whose change needs a new model: built off the executor thread
MODEL_PARAMS = frozenset({ros_params.TIR_FILE, ros_params.TRANSIENT_MODEL,
                          ros_params.TURN_SLIP, ros_params.PRESET})
MODEL_WHEEL_PARAMS = frozenset({'tir_file', 'side'})   # per wheel, W.<name> (issue 10)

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


class _Batch(NamedTuple):
    """An accepted parameter batch not yet in a built model (replayed by the build)."""

    parameters: list[Any]
    heavy: bool                 # needs a new model: applied off the executor thread
    old: dict[str, Any]         # the values before, to revert to if the build fails


class TireNode(Node):
    """Tire forces of N wheels from their wheel states (README "ROS 2 node").

    Parameters
    ----------
    node_name : str
        Node name (default ``tire_node``).
    model_factory : callable, optional
        ``factory(name, params_list, n_wheels=, turn_slip=, preset=) -> model`` with the
        ``TransientModel`` interface (``step``, ``set_params``, ``reset``); default
        ``pac2002_ros.model.transient.make_model``. Called on a background thread for a
        model change at run time.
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
        self._builder = Builder(name=f'{node_name}-model-builder')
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
        self._out = WheelOutputs(ros_params.frame_ids(cfg))
        self._fz = [0.0] * n                # load given to the model this step [N]
        self._last_fxy = ([0.0] * n, [0.0] * n)  # Fx, Fy of the last step (E116 terms) [N]
        # One WheelState for the node's life: its lists are updated in place (zero-order hold).
        wheel_state, tire_forces = _model_types()
        self._wheel = wheel_state(inp.Vx, inp.Vy, inp.omega, inp.yaw_rate, inp.gamma, self._fz)
        self._zero_rows = [(0.0,) * len(tire_forces._fields)] * n
        self._liveness = Liveness(n)
        self._live = self._liveness.stepping   # per wheel: stepped (live or lifted); in place
        self._mask = [np.arange(n) == i for i in range(n)]
        self._period_ns = max(1, round(_NS / cfg.rate_hz))
        # counters: STEP_COUNTERS of stepping.py (ticks, steps, published wrench rounds,
        # unpublished steps, clamped gaps, skipped grid steps, clock jumps back), rejected
        # input messages, non-finite model outputs, failed model steps, callbacks that
        # raised (logged, the node runs on). Invariant: steps == published + unpublished.
        self.stats = dict.fromkeys(
            (*STEP_COUNTERS, 'rejected', 'nonfinite', 'errors', 'callback_errors', 'late'), 0)
        self._init_hub_and_diagnostics(cfg)
        self._steps = StepClock(self._period_ns, round(cfg.max_catchup * _NS), self.stats,
                                cfg.wrench_decimation)
        self._settings(cfg)
        # receive time given to twist and load messages: the clock at the last timer
        # callback (no clock read per message; staleness is judged at step resolution)
        self._rx_ns = max(self._now_ns(), 1)
        self._throttle = Throttle(WARN_PERIOD_S)
        self._pending: tuple[list[Any], NodeConfig | None, dict[str, Any]] | None = None
        self._base: NodeConfig | None = None   # the config the unbuilt batches apply to
        self._batches: list[_Batch] = []       # accepted since _base, not in a model yet
        self._reverting = False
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
            # raw (serialized) inputs: ros_wire reads the few doubles needed (~1 µs)
            for msg_type, topic, cb in (
                    (ros_io.TwistStamped, TOPIC_TWIST, self._twist_cb(i)),
                    (ros_io.Float64, TOPIC_LOAD, self._load_cb(i)),
                    (ros_io.Float64, TOPIC_CAMBER, self._camber_cb(i)),
                    (ros_io.Float64, TOPIC_DEFLECTION, self._deflection_cb(i))):
                self.create_subscription(msg_type, wheel_topic(w, topic), cb, INPUT_QOS,
                                         raw=True)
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

    @property
    def rebuilding(self) -> bool:
        """True while an accepted change waits for its model (built off the executor thread)."""
        return bool(self._batches)

    @property
    def _t_model_ns(self) -> int | None:
        """Clock time the model has been advanced to [ns] (None before the first step)."""
        return self._steps.t_model_ns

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

    def _settings(self, cfg: NodeConfig) -> None:
        """Take over the step settings of `cfg` (executor thread)."""
        self._steps.max_catchup_ns = round(cfg.max_catchup * _NS)
        self._steps.wrench_decimation = cfg.wrench_decimation
        self._timeout_ns = round(cfg.input_timeout * _NS)
        # Fz from W/load; else from the deflection (W/deflection or the hub geometry)
        self._by_load = [v == 'load' and m == 'road'
                         for v, m in zip(cfg.vertical, cfg.input, strict=True)]

    def set_parameters_atomically(self, parameter_list: list[Any]) -> SetParametersResult:
        """As rclpy's, naming the undeclared parameters (rclpy 7.1.6 reports an empty list).

        Both parameter services call this method: the outermost layer of a set request, so
        anything unexpected becomes a rejection instead of an exception in the service.
        """
        missing = [p.name for p in parameter_list if not self.has_parameter(p.name)]
        if missing:
            raise ParameterNotDeclaredException(missing)
        try:
            return super().set_parameters_atomically(parameter_list)
        except ParameterException:
            raise
        except Exception as err:
            self._failed('parameter request', err)
            return SetParametersResult(successful=False, reason=f'{type(err).__name__}: {err}')

    def _heavy(self, parameters: list[Any]) -> bool:
        """Return True when the batch needs a new model (read files, build off this thread)."""
        wheels = self._cfg.wheels
        for p in parameters:
            if p.name in MODEL_PARAMS:
                return True
            w, _, key = p.name.rpartition('.')
            if key in MODEL_WHEEL_PARAMS and w in wheels:
                return True
        return False

    def _pre_set(self, parameters: list[Any]) -> list[Any]:
        """Coerce integer literals for floating-point parameters (and vice versa)."""
        try:
            return ros_params.coerce(self._cfg, parameters)
        except Exception as err:   # the outermost layer: validated (and rejected) later
            self._failed('parameter coercion', err)
            return parameters

    def _on_set(self, parameters: list[Any]) -> SetParametersResult:
        """Validate the whole batch, cheaply: no file read, no model built on this thread.

        A batch that needs a new model (``tir_file``, ``transient_model``, ``turn_slip``,
        ``preset``) is checked by ``ros_params.precheck`` (types, ranges, files exist) and
        prepared off the executor thread after it is accepted; any other batch is applied
        here (``ros_params.apply``: a new frozen config, ~0.1 ms).
        """
        self._pending = None
        if self._reverting:   # our own revert of a change whose build failed
            return SetParametersResult(successful=True)
        try:
            if self._heavy(parameters):
                ros_params.precheck(self._cfg, parameters)
                cand = None
                old = {p.name: self.get_parameter(p.name).value for p in parameters
                       if self.has_parameter(p.name)}
            else:
                cand = ros_params.apply(self._cfg, parameters)
                old = {}
        except Pac2002Error as err:
            return SetParametersResult(successful=False, reason=str(err))
        except Exception as err:  # the outermost layer: reject and run on (STYLE §3.6)
            self._failed('parameter validation', err)
            return SetParametersResult(successful=False,
                                       reason=f'{type(err).__name__}: {err}')
        self._pending = (parameters, cand, old)
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: list[Any]) -> None:
        """Commit the batch validated by `_on_set`, or start building its model."""
        pending, self._pending = self._pending, None
        if self._reverting or pending is None or pending[0] is not parameters:
            return
        _, cand, old = pending
        try:
            if cand is None:
                if not self._batches:
                    self._base = self._cfg
                self._batches.append(_Batch(parameters, True, old))
                if not self._builder.busy:   # else: chained when the running build ends
                    self._submit()
            else:
                if self._batches:   # replayed on the model being built, too
                    self._batches.append(_Batch(parameters, False, old))
                if cand is not self._cfg:
                    self._commit(cand)
        except Exception as err:
            self._failed('parameter commit', err)

    def _submit(self) -> None:
        """Build the config and model of the unbuilt batches on the builder thread.

        One build at a time, never superseded: batches accepted while it runs wait for it
        (light ones are replayed on its result, heavy ones start the next build from it), so
        every build is used and the work per build stays bounded.
        """
        base, running = self._base, self._cfg
        batches = [b.parameters for b in self._batches]

        def build() -> tuple[NodeConfig, Any, int]:
            cfg = base
            for parameters in batches:   # reads .tir files
                cfg = ros_params.apply(cfg, parameters)
            model = self._build_model(cfg) if ros_params.needs_new_model(running, cfg) \
                else None
            return cfg, model, len(batches)

        self._builder.submit(len(batches), build)

    def _take_build(self) -> None:
        """Swap in a finished build (timer, executor thread): config and model as a whole."""
        done = self._builder.take()
        if done is None or not self._batches:
            return
        n = done.tag
        used, rest = self._batches[:n], self._batches[n:]
        if done.error is not None:
            self._build_failed(done.error, used, rest)
            if any(b.heavy for b in rest):   # the next model change, from the one in use
                self._base, self._batches = self._cfg, rest
                self._submit()
            else:   # light ones only: already applied to the config in use
                self._base, self._batches = None, []
            return
        built, model, _ = done.result
        if any(b.heavy for b in rest):   # a newer model change came meanwhile: chain on
            self._base, self._batches = built, rest
            self._submit()
            return
        cand = built
        for b in rest:   # light changes accepted while the build ran
            try:
                cand = ros_params.apply(cand, b.parameters)
            except Pac2002Error as err:
                self.get_logger().warning(f'a parameter change accepted during the model '
                                          f'rebuild does not apply to the new model: {err}')
        try:
            self._commit(cand, model, built)
        finally:   # last: whoever sees `rebuilding` end also sees the new config
            self._base, self._batches = None, []

    def _build_failed(self, err: BaseException, used: list[_Batch], rest: list[_Batch]
                      ) -> None:
        """Log a failed build and set its parameters back to the values in use.

        Names that a later batch (still to be built, or already applied) sets are left alone.
        """
        revert: dict[str, Any] = {}
        for b in reversed(used):
            if b.heavy:
                revert.update(b.old)
        later = [b for b in used if not b.heavy] + rest
        for b in later:
            for p in b.parameters:
                revert.pop(p.name, None)
        why = str(err) if isinstance(err, Pac2002Error) else f'{type(err).__name__}: {err}'
        self.get_logger().error(
            f'parameter change not applied: {why}; model {self._cfg.transient_model} on '
            f'{self._cfg.tir_path} kept; reverted: ' + ', '.join(
                f'{k}={v!r}' for k, v in revert.items()))
        if not revert:
            return
        self._reverting = True
        try:
            self.set_parameters([Parameter(k, value=v) for k, v in revert.items()])
        finally:
            self._reverting = False

    def _commit(self, cand: NodeConfig, model: Any = None, built: NodeConfig | None = None
                ) -> None:
        """Make `cand` the config in use (executor thread).

        With `model` (built for the config `built`), the model is replaced as a whole, with
        fresh transient states; the held inputs stay valid. Without, the wheels whose
        parameters changed get them by ``set_params`` (states kept).
        """
        old = self._cfg
        target, ref = (model, built) if model is not None else (self._model, old)
        for i, (a, b) in enumerate(zip(ref.wheel_params, cand.wheel_params, strict=True)):
            if a is not b:
                target.set_params(i, b)
        if model is not None:
            self._model = model
            self.get_logger().info(
                f'model {cand.transient_model} (turn_slip={cand.turn_slip}, preset='
                f'{cand.preset}) on tire {cand.tir_path}: transient states re-initialised')
        frames = self._frames(cand)
        if frames != self._frames(old):
            self._out.set_frames(frames)
        if (model is not None or cand.wheel_params != old.wheel_params
                or cand.vertical != old.vertical or cand.preset != old.preset):
            self._vertical = self._vertical_models(cand)
        self._settings(cand)
        self._cfg = cand

    # ----------------------------------------------------------------- callbacks' last line

    def _failed(self, where: str, err: BaseException) -> None:
        """Log an exception that reached the outermost layer of a callback; the node runs on.

        Silent during shutdown (a publish or clock read racing with it).
        """
        if not self.context.ok():
            return
        self.stats['callback_errors'] += 1
        n = self._throttle(('failed', where))
        if n:
            tb = ''.join(traceback.format_exception(err, limit=-3)).rstrip()
            self.get_logger().error(f'{where} raised ({n} time(s) since the last report); '
                                    f'the node runs on:\n{tb}')

    # ----------------------------------------------------------------- inputs

    def _warn(self, kind: str, i: int, text: str) -> None:
        """Log a warning for (kind, wheel) at most once every WARN_PERIOD_S."""
        if self._throttle((kind, i)):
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

    def _input_cb(self, i: int, topic: str, parse: Callable[[bytes], Any],
                  store: Callable[[int, Any], str | None], show: Callable[[Any], str]
                  ) -> Callable[[bytes], None]:
        """Raw subscription callback: read (ros_wire), check and store (WheelInputs)."""
        rejected = self._rejected

        def cb(data: bytes) -> None:
            try:
                v = parse(data)
                if v is None:
                    rejected(i, topic, UNREADABLE, f'{len(data)} bytes')
                    return
                reason = store(i, v)
                if reason is not None:
                    rejected(i, topic, reason, show(v))
            except Exception as err:   # the outermost layer: log and run on
                self._failed(f'{wheel_topic(self._cfg.wheels[i], topic)} callback', err)
        return cb

    def _twist_cb(self, i: int) -> Callable[[bytes], None]:
        set_twist = self._inputs.set_twist
        return self._input_cb(i, TOPIC_TWIST, ros_io.parse_twist,
                              lambda i, v: set_twist(i, *v, self._rx_ns),
                              lambda v: 'Vx={} Vy={} Ω={} ψ̇={}'.format(*v))

    def _load_cb(self, i: int) -> Callable[[bytes], None]:
        set_load = self._inputs.set_load
        return self._input_cb(i, TOPIC_LOAD, ros_io.parse_float64,
                              lambda i, v: set_load(i, v, self._rx_ns), lambda v: f'Fz={v} N')

    def _camber_cb(self, i: int) -> Callable[[bytes], None]:
        return self._input_cb(i, TOPIC_CAMBER, ros_io.parse_float64, self._inputs.set_camber,
                              lambda v: f'γ={v} rad')

    def _deflection_cb(self, i: int) -> Callable[[bytes], None]:
        set_deflection = self._inputs.set_deflection   # the true clock: the rate needs it
        return self._input_cb(i, TOPIC_DEFLECTION, ros_io.parse_float64,
                              lambda i, v: set_deflection(i, v, max(self._now_ns(), 1)),
                              lambda v: f'ρ={v} m')

    # ----------------------------------------------------------------- stepping

    def _update_live(self, now: int) -> None:
        """Classify every wheel (liveness.py), reset those that start or stop; set Fz."""
        cfg, inp, by_load = self._cfg, self._inputs, self._by_load
        n = self._n
        src = [inp.load_ns[i] if by_load[i] else inp.deflection_ns[i] for i in range(n)]
        contact = [(inp.Fz[i] if by_load[i] else inp.rho[i]) > 0.0 for i in range(n)]
        for c in self._liveness.update(now, self._timeout_ns, inp.twist_ns, src, contact):
            if c.reset:
                self._model.reset(self._mask[c.i])
            self._announce(c)
        state, live, fz = self._liveness.state, self._live, self._fz
        for i in range(n):
            if state[i] == MISSING:
                w = cfg.wheels[i]
                need = (f'{w}/{TOPIC_ODOM}' if cfg.input[i] == 'hub'
                        else f'{w}/{TOPIC_TWIST} and {w}/{cfg.vertical[i]}')
                self._warn('missing', i, f'{w}: waiting for {need}; publishing a zero wrench')
            if not live[i]:
                fz[i] = 0.0
            elif by_load[i]:
                fz[i] = inp.Fz[i]
            else:   # Fz from deflection (vertical.py), E116 terms from the last step
                fz[i] = float(self._vertical[i].force(
                    inp.rho[i], inp.rho_dot[i], inp.gamma[i], inp.omega[i],
                    self._last_fxy[0][i], self._last_fxy[1][i]))

    def _announce(self, c: Change) -> None:
        """Log a wheel's liveness change."""
        w = self._cfg.wheels[c.i]
        if c.new == STALE:
            self._warn('stale', c.i, f'{w}: inputs older than {self._cfg.input_timeout:g} s; '
                       'publishing a zero wrench, transient states reset')
        elif c.reset:
            self.get_logger().info(f'{w}: inputs present, stepping the tire model')
        else:   # live <-> lifted, states kept
            self.get_logger().debug(f'{w}: {c.new}')

    def _restamp(self, now: int) -> None:
        """Give every input received so far the time `now` (e.g. before the first /clock)."""
        inp = self._inputs
        for stamps in (inp.twist_ns, inp.load_ns, inp.deflection_ns):
            for i, s in enumerate(stamps):
                if s:
                    stamps[i] = max(now, 1)

    def _on_timer(self) -> None:
        """Timer callback (executor thread): swap in a finished build, then step."""
        try:
            if self._builder.ready:
                self._take_build()
            self._step()
        except Exception as err:   # the outermost layer: log and run on
            self._failed('timer', err)

    def _step(self) -> None:
        """Advance the model to the clock in steps of 1/rate_hz and publish (stepping.py)."""
        now = self._now_ns()
        self._rx_ns = max(now, 1)
        clock = self._steps
        tick = clock.tick(now)
        if tick.first:   # what arrived before the first step counts as received now
            self._restamp(now)
        if tick.n == 0:
            if tick.jump_back_ns:   # the clock went back (e.g. a simulation restart)
                self._model.reset()
                self.get_logger().warning(f'clock jumped back by {tick.jump_back_ns / _NS:.6g} '
                                          's; transient states reset')
            return
        if tick.skipped:
            self._warn('catchup', -1, f'clock advanced {tick.lag_ns / _NS:.6g} s since the '
                       f'last step (pause or time jump); integrating only '
                       f'{clock.max_catchup_ns / _NS:.6g} s')
        self._update_live(now)
        if tick.n > 1:
            self.stats['late'] += 1
        t_cpu = time.perf_counter()
        h = clock.period_ns
        dt, t0, publish = h / _NS, tick.t0_ns, tick.publish
        wheel, step = self._wheel, self._step_rows
        try:
            for k in range(1, tick.n + 1):
                try:
                    rows = step(dt, wheel)
                except Exception as err:   # a model failure must not stop the node
                    if not self.context.ok():
                        return
                    rows = self._model_failed(err)
                if k in publish:   # every step (decimation: every N-th; a clamped gap: last)
                    self._publish(t0 + k * h, rows)
        except Exception:
            if not self.context.ok():
                return   # shutdown (SIGINT/SIGTERM) during the callback: publishing is over
            clock.commit(tick)   # the steps ran: the model time moves on
            raise
        self._step_times.append(time.perf_counter() - t_cpu)
        clock.commit(tick)   # the model time last: whoever sees it also sees the steps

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

    def _frames(self, cfg: NodeConfig) -> tuple[str, ...]:
        """header.frame_id per wheel: ros_params.frame_ids, the W/odom frame for hub wheels."""
        return tuple(self._hub_frame[i] if cfg.input[i] == 'hub' and self._hub_frame[i] else f
                     for i, f in enumerate(ros_params.frame_ids(cfg)))

    def _odom_cb(self, i: int) -> Callable[[bytes], None]:
        def cb(data: bytes) -> None:
            try:
                self._take_odom(i, data)
            except Exception as err:   # the outermost layer: log and run on
                self._failed(f'{wheel_topic(self._cfg.wheels[i], TOPIC_ODOM)} callback', err)
        return cb

    def _take_odom(self, i: int, data: bytes) -> None:
        """Read W/odom, compute the wheel's tire inputs (model/hub.py) and hold them."""
        o = ros_wire.parse_odometry(data, _rclpy_odometry)
        if o is None:   # unreadable bytes: a rejected message
            self._rejected(i, TOPIC_ODOM, UNREADABLE, f'{len(data)} bytes')
            return
        pos, quat = (o.px, o.py, o.pz), (o.qx, o.qy, o.qz, o.qw)
        cfg, inp = self._cfg, self._inputs
        k = hub_kinematics_one(pos, quat, (o.vx, o.vy, o.vz), (o.wx, o.wy, o.wz),
                               cfg.road_height, cfg.wheel_params[i].UNLOADED_RADIUS)
        if not k.valid:
            self._rejected(i, TOPIC_ODOM, 'not finite, overflowing, or not a unit quaternion',
                           f'position={pos} orientation={quat}')
            return
        reason = inp.set_twist(i, k.Vx, k.Vy, k.omega, k.yaw_rate, self._rx_ns)
        if reason is not None:
            self._rejected(i, TOPIC_ODOM, reason,
                           f'Vx={k.Vx} Vy={k.Vy} Ω={k.omega} ψ̇={k.yaw_rate}')
            return
        inp.gamma[i] = k.gamma
        inp.rho[i] = k.rho          # 0 when lifted: no contact, Fz = 0 (model states reset)
        inp.rho_dot[i] = k.rho_dot
        inp.deflection_ns[i] = self._rx_ns
        self._hub[i] = (k, pos)
        if o.frame_id != self._hub_frame[i]:
            self._hub_frame[i] = o.frame_id
            self._out.set_frames(self._frames(cfg))

    def _hub_wrench(self, i: int, v: tuple[float, ...]) -> tuple[float, ...]:
        """Model wrench at C (contact axes) -> road on wheel at the centre, fixed frame."""
        k, pos = self._hub[i]
        f, m = road_wrench_one(k.axes, k.contact, pos, v[:3], v[3:6])
        return (*f, *m)

    def _on_diagnostics(self) -> None:
        """Publish /diagnostics: one status per wheel and one for the node (steady 1 Hz)."""
        try:
            self._publish_diagnostics()
        except Exception as err:   # the outermost layer: log and run on
            self._failed('diagnostics', err)

    def _publish_diagnostics(self) -> None:
        cfg, book = self._cfg, self._status_book
        statuses = []
        fz, state = self._fz, self._liveness.state
        for i in range(self._n):
            slips = self._last_slips(i)
            side = cfg.side[i] or f'as measured ({cfg.wheel_tires[i].TYRESIDE})'
            if cfg.mirror[i]:
                side += ', mirrored'
            statuses.append(book.wheel_status(i, diagnostics.WheelSample(
                received=state[i] != MISSING, live=state[i] in (LIVE, LIFTED),
                lifted=state[i] == LIFTED or (state[i] == LIVE and fz[i] <= 0.0),
                rejected=self._wheel_rejected[i],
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
        """Stop the model builder, detach the log forwarding, then destroy the node."""
        self._builder.close()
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


def spin(executor: Any, context: Any = None, stop: threading.Event | None = None) -> None:
    """Spin `executor` until its context shuts down (or `stop` is set).

    A ``spin_once`` loop: on rclpy 7.1.6 ``EventsExecutor.spin()`` did not fire timers in our
    runs (a 1 kHz timer stayed silent for seconds), while ``spin_once`` serves them at the full
    rate.  The loop watches a flag set by the context's shutdown callback (``Context.ok()``
    takes two locks: ~2 % of a core at 1 kHz) and re-checks ``ok()`` every SPIN_BATCH calls.
    """
    ctx = context if context is not None else rclpy.get_default_context()
    down = []
    ctx.on_shutdown(lambda: down.append(True))
    stopped = stop.is_set if stop is not None else (lambda: False)
    spin_once = executor.spin_once
    while not down and not stopped() and ctx.ok():
        try:
            for _ in range(SPIN_BATCH):
                spin_once(timeout_sec=0.5)
                if down or stopped():
                    break
        except Exception:
            if ctx.ok() and not stopped():
                raise
            break   # a callback that raced with shutdown


class _Signals:
    """SIGINT and SIGTERM as a stop request: no exception is raised inside a callback.

    rclpy's own handlers are off (``SignalHandlerOptions.NO``): Python's default SIGINT
    handler raised KeyboardInterrupt wherever the main thread was, often inside the timer
    callback (the EventsExecutor then logged ``[FATAL] ... Exception in 'timers' callback``
    and a traceback). Here a signal sets :attr:`stop`, which ends :func:`spin` after the
    callback in progress. Before spinning (startup), a signal aborts with KeyboardInterrupt
    (caught by :func:`main`); while cleaning up it is ignored; a third signal while spinning
    raises KeyboardInterrupt (a callback that never returns).
    """

    def __init__(self) -> None:
        self.stop = threading.Event()
        self.phase = 'start'           # 'start' | 'spin' | 'stop'
        self._count = 0
        self._old: dict[int, Any] = {}

    def install(self) -> bool:
        """Install the handlers (main thread only); return False when they could not be."""
        if threading.current_thread() is not threading.main_thread():
            return False
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return True

    def restore(self) -> None:
        """Put the previous handlers back."""
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()

    def _handle(self, signum: int, frame: Any) -> None:
        self._count += 1
        self.stop.set()
        if self.phase == 'start' or (self.phase == 'spin' and self._count >= 3):
            raise KeyboardInterrupt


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
    signals = _Signals()
    own = signals.install()
    node = None
    code = 0
    try:
        rclpy.init(args=argv, signal_handler_options=(
            SignalHandlerOptions.NO if own else SignalHandlerOptions.ALL))
        node = TireNode()
        executor = make_executor(opts.executor)
        executor.add_node(node)
        freeze_heap()   # no full GC pass over the start-up heap while stepping (rebuild.py)
        signals.phase = 'spin'
        spin(executor, stop=signals.stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (Pac2002Error, ParameterException) as err:
        print(f'tire_node: error: {err}', file=sys.stderr)
        code = 2
    finally:
        signals.phase = 'stop'
        try:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        finally:
            signals.restore()
    return code


if __name__ == '__main__':
    sys.exit(main())
