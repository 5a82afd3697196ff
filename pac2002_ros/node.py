"""The ROS 2 tire-force node: one PAC2002 tire model per wheel, stepped at a fixed rate.

``tire_node`` (console script) / ``python -m pac2002_ros.node``. Topics, parameters, QoS and
the handling of missing, stale, NaN and out-of-range inputs are documented in README
"ROS 2 node"; the conventions live in ros_io.py, the parameters in ros_params.py.

Glue only (STYLE §3.8): subscription callbacks read the serialized messages (ros_wire.py) into
preallocated per-wheel arrays (zero-order hold, wheel_inputs.WheelInputs); a timer at
``rate_hz`` takes the node clock (wall or ``use_sim_time``), lets stepping.StepClock decide
the steps of exactly 1/rate_hz and liveness.Liveness the state of each wheel, runs the
ROS-free wheel pipeline (wheels.TireWheels: hub geometry, loads, model step, output wrenches;
the in-process vehicle_sim runs the same) and publishes one wrench per wheel per step (every
``wrench_decimation``-th; a slip vector every ``slip_decimation``-th wrench). Parameter
changes are validated as a whole batch and committed in one place. All of that runs on the
executor thread; a change that needs a new model (tire file, model, turn slip, preset) is
built on a background thread (rebuild.Builder) while the old model steps, and swapped in
whole by the timer. The outermost layer of every callback logs and continues on any exception
(except during shutdown).

The parts of :class:`TireNode`, one job each: this module (construction, configuration
commit, the step timer, liveness, publishing, /diagnostics), ros_inputs.py (the input
subscriptions), ros_changes.py (the parameter callbacks and off-thread model builds),
ros_main.py (executor, spin loop, signals, ``main``); the ROS-free logic in wheels.py,
wheel_inputs.py, stepping.py, liveness.py, rebuild.py and diagnostics.py.
"""

from collections.abc import Sequence
import logging
import sys
import time
import traceback
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from pac2002_ros import diagnostics, ros_io, ros_params
from pac2002_ros.liveness import LIFTED, LIVE, MISSING, STALE, Change, Liveness, Throttle
from pac2002_ros.rebuild import Builder
from pac2002_ros.ros_changes import ParameterChanges
from pac2002_ros.ros_inputs import TOPIC_ODOM, InputCallbacks
from pac2002_ros.ros_io import (
    OUTPUT_QOS,
    TOPIC_SLIP,
    TOPIC_TWIST,
    TOPIC_WRENCH,
    WheelOutputs,
    wheel_topic,
)
from pac2002_ros.ros_main import EXECUTORS, make_executor, run, spin
from pac2002_ros.ros_params import NodeConfig
from pac2002_ros.stepping import STEP_COUNTERS, StepClock
from pac2002_ros.wheels import ModelFactory, TireWheels, WheelSetup, build_model

NODE_NAME = 'tire_node'
TOPIC_DIAGNOSTICS = '/diagnostics'
WARN_PERIOD_S = 5.0          # throttle of the per-wheel input warnings [s] (steady time)
_NS = 1_000_000_000
_FOREVER = 2**63             # a clock time never reached [ns]
_ZERO_SLIP = (0.0,) * 7

__all__ = ['EXECUTORS', 'NODE_NAME', 'TireNode', 'main', 'make_executor', 'spin']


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


class TireNode(InputCallbacks, ParameterChanges, Node):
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
        self._factory = model_factory
        self._builder = Builder(name=f'{node_name}-model-builder')
        try:
            cfg = ros_params.declare(self)
            # held inputs, loads, model, output wrenches of every wheel (ROS-free)
            self._wheels = TireWheels(self._build_model(cfg), self._wheel_setup(cfg))
        except BaseException:
            self.destroy_node()   # no half-built node left behind (detaches the logging)
            raise
        self._cfg: NodeConfig = cfg
        n = len(cfg.wheels)
        self._n = n
        self._inputs = self._wheels.inputs   # the road-input callbacks store here
        self._out = WheelOutputs(ros_params.frame_ids(cfg))
        self._liveness = Liveness(n)
        self._live = self._liveness.stepping   # per wheel: stepped (live or lifted); in place
        self._mask = [np.arange(n) == i for i in range(n)]
        # liveness and loads are redone only when an input, the clock or a setting changed
        # (_update_live): valid for clock times in [_live_from, _live_until]
        self._live_from, self._live_until = 0, -1
        self._missing: list[int] = list(range(n))   # wheels whose inputs never arrived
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
        self._wrench_pubs = []
        self._slip_pubs = []
        for w in cfg.wheels:
            self._wrench_pubs.append(self.create_publisher(
                ros_io.WrenchStamped, wheel_topic(w, TOPIC_WRENCH), OUTPUT_QOS))
            self._slip_pubs.append(self.create_publisher(
                ros_io.Float64MultiArray, wheel_topic(w, TOPIC_SLIP), OUTPUT_QOS))
        self._send_wrench = [p.publish for p in self._wrench_pubs]   # the hot path's
        self._send_slip = [p.publish for p in self._slip_pubs]
        self._subscribe_inputs(cfg)
        self._init_changes()   # parameter callbacks (ros_changes.py)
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
        return self._wheels.model

    @property
    def _model(self) -> Any:
        return self._wheels.model

    @_model.setter
    def _model(self, model: Any) -> None:
        self._wheels.model = model

    @property
    def _t_model_ns(self) -> int | None:
        """Clock time the model has been advanced to [ns] (None before the first step)."""
        return self._steps.t_model_ns

    def _build_model(self, cfg: NodeConfig) -> Any:
        """Build the model of `cfg` (fresh transient states), mirrored wheels wrapped."""
        return build_model(cfg.transient_model, cfg.wheel_params, cfg.mirror,
                           turn_slip=cfg.turn_slip, preset=cfg.preset, factory=self._factory)

    @staticmethod
    def _wheel_setup(cfg: NodeConfig) -> WheelSetup:
        """Return the wheel pipeline's settings of `cfg`."""
        return WheelSetup(cfg.wheel_params, cfg.input, cfg.vertical, cfg.preset,
                          cfg.road_height, cfg.output_point)

    def _settings(self, cfg: NodeConfig) -> None:
        """Take over the step settings of `cfg` (executor thread)."""
        self._steps.max_catchup_ns = round(cfg.max_catchup * _NS)
        self._steps.wrench_decimation = cfg.wrench_decimation
        self._timeout_ns = round(cfg.input_timeout * _NS)
        self._wheels.configure(self._wheel_setup(cfg))   # vertical models of changed tires
        self._loads_each_step = self._wheels.loads_follow_forces
        self._live_until = -1   # classify the wheels and set their loads at the next step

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

    # ----------------------------------------------------------------- logging, clock

    def _warn(self, kind: str, i: int, text: str) -> None:
        """Log a warning for (kind, wheel) at most once every WARN_PERIOD_S."""
        if self._throttle((kind, i)):
            self.get_logger().warning(text)

    def _now_ns(self) -> int:
        """Node-clock time [ns] (ROS time under use_sim_time)."""
        return self.get_clock().now().nanoseconds

    # ----------------------------------------------------------------- stepping

    def _update_live(self, now: int) -> None:
        """Classify every wheel (liveness.py), reset those that start or stop; set Fz.

        Redone only when it can give another result: an input was accepted
        (``WheelInputs.changed``), the clock left ``[_live_from, _live_until]`` (went back,
        or reached the time a stepped wheel's inputs go stale) or a setting changed
        (``_settings``). Otherwise the wheels keep their state and held loads, and only the
        loads that follow the forces (deflection, hub wheels) are set again.
        """
        if self._inputs.changed or not self._live_from <= now <= self._live_until:
            self._classify(now)
        elif self._loads_each_step:
            self._wheels.set_loads(self._live)
        if self._missing:
            self._warn_missing()

    def _classify(self, now: int) -> None:
        """Do the work of `_update_live`: liveness, resets, loads, and how long they hold."""
        twist_ns, vertical_ns, contact = self._wheels.liveness_inputs()
        timeout = self._timeout_ns
        for c in self._liveness.update(now, timeout, twist_ns, vertical_ns, contact):
            if c.reset:
                self._model.reset(self._mask[c.i])
            self._announce(c)
        self._wheels.set_loads(self._live)   # Fz of the stepped wheels, 0 for the others
        live = self._live
        # a stepped wheel goes stale once now - receive time > timeout (liveness.classify);
        # a wheel not stepped changes only with an input (or the clock going back)
        self._live_until = min((min(twist_ns[i], vertical_ns[i]) + timeout
                                for i in range(self._n) if live[i]),
                               default=_FOREVER) if timeout else _FOREVER
        self._live_from = now
        self._missing = [i for i, st in enumerate(self._liveness.state) if st == MISSING]
        self._inputs.changed = False

    def _warn_missing(self) -> None:
        """Warn (throttled) about every wheel whose inputs never arrived."""
        cfg = self._cfg
        for i in self._missing:
            w = cfg.wheels[i]
            need = (f'{w}/{TOPIC_ODOM}' if cfg.input[i] == 'hub'
                    else f'{w}/{TOPIC_TWIST} and {w}/{cfg.vertical[i]}')
            self._warn('missing', i, f'{w}: waiting for {need}; publishing a zero wrench')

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
        inp.changed = True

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
        step = self._step_rows
        try:
            for k in range(1, tick.n + 1):
                try:
                    rows = step(dt)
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

    def _step_rows(self, dt: float) -> list[tuple[float, ...]]:
        """One model step of the held inputs (wheels.TireWheels.step_rows; bench_node times it)."""
        return self._wheels.step_rows(dt)

    def _publish(self, stamp: int, rows: list[tuple[float, ...]]) -> None:
        """Publish one wrench (and maybe one slip) per wheel; never a non-finite number."""
        sec, nanosec = divmod(stamp, _NS)
        write, send = self._out.write, self._send_wrench
        # Fx, Fy kept for the next loads' E116 terms; hub: road on wheel at the centre, fixed
        # frame; road: at C or the centre; a wheel not stepped: zeros (wheels.py)
        for i, v in enumerate(self._wheels.wrenches(rows, self._live)):
            if v is None:   # NaN or Inf somewhere
                v = self._nonfinite(i, rows[i][:6])
            send[i](write[i](sec, nanosec, *v))
        dec = self._cfg.slip_decimation
        if dec > 0 and self.stats['published'] % dec == 0:
            self._publish_slips(rows)
        self.stats['published'] += 1

    def _publish_slips(self, rows: list[tuple[float, ...]]) -> None:
        """Publish every wheel's slip vector (zeros when not stepped, non-finite -> 0)."""
        fill, live, send = self._out.fill_slip, self._live, self._send_slip
        for i, r in enumerate(rows):
            s = r[6:13] if live[i] else _ZERO_SLIP   # kappa .. Rl (ros_io.SLIP_LABELS)
            send[i](fill(i, [x if x * 0.0 == 0.0 else 0.0 for x in s]))

    def _model_failed(self, err: Exception) -> Any:
        """Handle a model step that raised (never seen in the tests): reset, zeros, log."""
        self.stats['errors'] += 1
        for i in range(self._n):
            self._wheel_errors[i] += 1
        self._model.reset()
        self.get_logger().error(f'tire model step failed: {type(err).__name__}: {err}; '
                                'published zeros, transient states reset',
                                throttle_duration_sec=WARN_PERIOD_S)
        return self._wheels.zero_rows

    def _nonfinite(self, i: int, v: tuple[float, ...]) -> tuple[float, ...]:
        """Last guard: a non-finite model output becomes a zero wrench and a state reset."""
        self.stats['nonfinite'] += 1
        self._wheel_errors[i] += 1
        self._model.reset(self._mask[i])
        self.get_logger().error(f'{self._cfg.wheels[i]}: non-finite model output {v}; '
                                'published zeros, transient states reset',
                                throttle_duration_sec=WARN_PERIOD_S)
        return (0.0,) * 6

    # ----------------------------------------------------------------- frames, /diagnostics

    def _init_hub_and_diagnostics(self, cfg: NodeConfig) -> None:
        """Hub wheels' frames, per-wheel counters and /diagnostics (once, from __init__)."""
        n = len(cfg.wheels)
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

    def _on_diagnostics(self) -> None:
        """Publish /diagnostics: one status per wheel and one for the node (steady 1 Hz)."""
        try:
            self._publish_diagnostics()
        except Exception as err:   # the outermost layer: log and run on
            self._failed('diagnostics', err)

    def _publish_diagnostics(self) -> None:
        cfg, book = self._cfg, self._status_book
        statuses = []
        fz, state = self._wheels.fz, self._liveness.state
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
        last = self._wheels.last_rows
        return (last[i][6], last[i][7]) if last is not None and self._live[i] else (0.0, 0.0)

    def destroy_node(self) -> None:
        """Stop the model builder, detach the log forwarding, then destroy the node."""
        self._builder.close()
        logging.getLogger('pac2002_ros').removeHandler(self._log_handler)
        super().destroy_node()


def main(args: Sequence[str] | None = None) -> int:
    """Run the tire node until Ctrl-C or shutdown: ``ros_main.run(TireNode, args)``."""
    return run(TireNode, args)


if __name__ == '__main__':
    sys.exit(main())
