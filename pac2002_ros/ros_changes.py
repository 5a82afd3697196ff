"""The tire node's parameter changes: validate the batch, commit it, or build its model.

ROS glue, a part of :class:`pac2002_ros.node.TireNode` (a mixin of it, one job: parameter
changes; STYLE §3.8, validate-then-commit as rclpy does). A set request passes
:meth:`ParameterChanges._pre_set` (integer literals coerced), ``_on_set`` (the whole batch
validated cheaply: no file read, no model built on the executor thread) and ``_post_set``
(committed). A batch that needs a new model (``MODEL_PARAMS``, ``W.tir_file``, ``W.side``)
is built on the builder thread (rebuild.Builder) while the old model steps; the timer swaps
the result in (``_take_build``). Builds are chained, never superseded; a failed build sets
its parameters back to the values in use.

Uses of the node: ``_cfg``, ``_builder``, ``_build_model``, ``_commit``, ``_failed``,
``get_logger``, and rclpy's parameter API (``Node`` follows this class in the MRO).
"""

from typing import Any, NamedTuple

from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterException, ParameterNotDeclaredException
from rclpy.parameter import Parameter

from pac2002_ros import ros_params
from pac2002_ros.errors import Pac2002Error
from pac2002_ros.ros_params import NodeConfig

# parameters whose change needs a new model: built off the executor thread
MODEL_PARAMS = frozenset({ros_params.TIR_FILE, ros_params.TRANSIENT_MODEL,
                          ros_params.TURN_SLIP, ros_params.PRESET})
MODEL_WHEEL_PARAMS = frozenset({'tir_file', 'side'})   # per wheel, W.<name> (issue 10)

__all__ = ['MODEL_PARAMS', 'MODEL_WHEEL_PARAMS', 'ParameterChanges']


class _Batch(NamedTuple):
    """An accepted parameter batch not yet in a built model (replayed by the build)."""

    parameters: list[Any]
    heavy: bool                 # needs a new model: applied off the executor thread
    old: dict[str, Any]         # the values before, to revert to if the build fails


class ParameterChanges:
    """The parameter callbacks of the tire node (module docstring)."""

    def _init_changes(self) -> None:
        """Start with no change pending and register the three parameter callbacks."""
        self._pending: tuple[list[Any], NodeConfig | None, dict[str, Any]] | None = None
        self._base: NodeConfig | None = None   # the config the unbuilt batches apply to
        self._batches: list[_Batch] = []       # accepted since _base, not in a model yet
        self._reverting = False
        self.add_pre_set_parameters_callback(self._pre_set)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._post_set)

    @property
    def rebuilding(self) -> bool:
        """True while an accepted change waits for its model (built off the executor thread)."""
        return bool(self._batches)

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
