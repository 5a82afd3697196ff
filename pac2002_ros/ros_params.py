"""ROS parameters of the tire node: declare, validate (whole batch), build the candidate config.

Validate-then-commit (STYLE §1 rclpy, §3.8):

* :func:`declare` declares every parameter with a ParameterDescriptor (description, range,
  ``read_only`` for ``rate_hz`` and ``wheels``). Numeric parameters use ``dynamic_typing`` so
  that an integer literal (``-p rate_hz:=500``, ``ros2 param set ... scaling.LMUY 1``) is
  accepted; this module checks type and range itself.
* :func:`coerce` is the pre-set callback body: INTEGER -> DOUBLE for floating-point
  parameters (and integral DOUBLE -> INTEGER for integer ones).
* :func:`apply` builds the complete candidate :class:`NodeConfig` for a batch of changes,
  loading a new .tir file when ``tir_file`` changes; any problem raises ParamError naming the
  parameter, and nothing is changed. The node commits the candidate in its post-set callback.
"""

from collections.abc import Iterable, Mapping, Sequence
import dataclasses
from dataclasses import dataclass
import math
from pathlib import Path
import re
from types import MappingProxyType
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from pac2002_ros.errors import Pac2002Error, ParamError, TirError
from pac2002_ros.model.keys import KEY_BY_NAME
from pac2002_ros.model.modes import PRESETS
from pac2002_ros.model.params import SCALING_NAMES, TireParams, check_scaling, read_tir
from pac2002_ros.model.transient import MODELS
from pac2002_ros.ros_io import OUTPUT_POINTS

# Public parameter names (README "ROS 2 node").
WHEELS = 'wheels'
TIR_FILE = 'tir_file'
TRANSIENT_MODEL = 'transient_model'
TURN_SLIP = 'turn_slip'
PRESET = 'preset'
RATE_HZ = 'rate_hz'
INPUT_TIMEOUT = 'input_timeout'
MAX_CATCHUP = 'max_catchup'
OUTPUT_POINT = 'output_point'
SLIP_DECIMATION = 'slip_decimation'
WRENCH_DECIMATION = 'wrench_decimation'
SCALING_PREFIX = 'scaling.'
MU = 'mu'                  # per wheel: '<W>.mu'
FRAME_ID = 'frame_id'      # per wheel: '<W>.frame_id'
VERTICAL = 'vertical'      # per wheel: '<W>.vertical'
ROAD_HEIGHT = 'road_height'
INPUT = 'input'            # per wheel: '<W>.input'
WHEEL_TIR_FILE = 'tir_file'  # per wheel: '<W>.tir_file'
SIDE = 'side'              # per wheel: '<W>.side'

TRANSIENT_MODELS = tuple(MODELS)   # names defined once: model.transient.MODELS
VERTICAL_MODES = ('load', 'deflection')
INPUT_MODES = ('road', 'hub')
SIDES = ('', 'left', 'right')
ROAD_HEIGHT_MAX = 1.0e6    # |road_height| [m]
DEFAULT_WHEELS = ('wheel',)
SCALING_MAX = 1000.0       # descriptor range of scaling.* (raised to the file value if larger)
MU_MAX = 10.0
_WHEEL_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]*\Z')
_RESERVED_WHEELS = frozenset({'scaling', 'qos_overrides', 'use_sim_time'})
_MODEL_FIELDS = ('tire', 'wheel_tires', 'mirror', 'transient_model', 'turn_slip', 'preset')


@dataclass(frozen=True)
class Spec:
    """One scalar ROS parameter: type, default, range or choices, description."""

    name: str
    kind: str                       # 'double' | 'int' | 'str' | 'bool'
    default: Any
    description: str
    lo: float = 0.0
    hi: float = 0.0
    choices: tuple[str, ...] = ()
    read_only: bool = False


GLOBAL_SPECS = (
    Spec(TIR_FILE, 'str', '', 'tire property file (.tir): a path, the name of a packaged '
         "tire, or '' for the packaged default tire; validated (loaded) before it is used"),
    Spec(TRANSIENT_MODEL, 'str', 'contact_mass', 'tire model stepped per wheel; changing it '
         're-initialises the transient states', choices=TRANSIENT_MODELS),
    Spec(TURN_SLIP, 'bool', False, 'turn slip and spin (PAC2002 zeta factors) on or off'),
    Spec(PRESET, 'str', 'mfeval', 'formula variants: MFeval semantics or Adams PAC2002',
         choices=PRESETS),
    Spec(RATE_HZ, 'double', 1000.0, 'model step rate [Hz]; one wrench per wheel per step',
         lo=1.0, hi=10000.0, read_only=True),
    Spec(INPUT_TIMEOUT, 'double', 0.5, 'inputs (twist, load/deflection) older than this [s] '
         'are stale: zero wrench and reset states for that wheel; 0 disables the check',
         lo=0.0, hi=3600.0),
    Spec(MAX_CATCHUP, 'double', 0.1, 'longest clock advance [s] integrated in one timer '
         'callback (sub-steps of at most 1/rate_hz); a longer gap (pause, time jump) is '
         'cut to this and logged', lo=0.0, hi=10.0),
    Spec(OUTPUT_POINT, 'str', 'contact', 'reference point of the published moments',
         choices=OUTPUT_POINTS),
    Spec(WRENCH_DECIMATION, 'int', 1, "publish every N-th model step's wrench (1 = every "
         'step); the model still steps at rate_hz', lo=1, hi=1000000),
    Spec(SLIP_DECIMATION, 'int', 10, 'publish W/slip with every N-th wrench (1 = every '
         'time, 0 = never)', lo=0, hi=1000000),
    Spec(ROAD_HEIGHT, 'double', 0.0, "hub input: the road is the plane z = road_height [m] "
         "(normal +z) of each W/odom's header.frame_id", lo=-ROAD_HEIGHT_MAX,
         hi=ROAD_HEIGHT_MAX),
)
WHEEL_SPECS = (
    Spec(MU, 'double', 1.0, 'friction factor of this wheel: multiplies LMUX and LMUY '
         '(mu-split, wet patch); takes effect at the next step, states kept', lo=0.0,
         hi=MU_MAX),
    Spec(FRAME_ID, 'str', '', "header.frame_id of this wheel's wrench and slip; '' (default) "
         "follows output_point: '<wheel>_contact', or '<wheel>_wheel' at the wheel centre"),
    Spec(VERTICAL, 'str', 'load', "'load': Fz from W/load; 'deflection': Fz from "
         'W/deflection through the tire vertical model', choices=VERTICAL_MODES),
    Spec(INPUT, 'str', 'road', "'road': wheel states in the road plane (W/twist, W/load, "
         "W/camber, W/deflection); 'hub': the wheel body's pose and twist (W/odom, "
         'nav_msgs/Odometry), contact geometry and load computed by the node; read-only',
         choices=INPUT_MODES, read_only=True),
    Spec(WHEEL_TIR_FILE, 'str', '', "tire property file of this wheel ('' = the node's "
         "tir_file); scaling.* apply to the wheels on the node's tire only"),
    Spec(SIDE, 'str', '', "mounting side 'left' | 'right'; mirrored (spec 1.5) when it "
         "differs from the file's TYRESIDE; '' = as measured (no mirroring)", choices=SIDES),
)
_GLOBAL = {s.name: s for s in GLOBAL_SPECS}
_WHEEL = {s.name: s for s in WHEEL_SPECS}

__all__ = [
    'GLOBAL_SPECS', 'MU', 'SCALING_PREFIX', 'WHEEL_SPECS', 'NodeConfig', 'apply', 'coerce',
    'declare', 'frame_ids', 'needs_new_model', 'precheck', 'resolve_tir',
]


@dataclass(frozen=True)
class NodeConfig:
    """Everything the node runs with; frozen, replaced as a whole on a parameter change.

    Attributes
    ----------
    wheels : wheel names (topic prefixes).
    tir_file : the ``tir_file`` parameter as given; ``tir_path`` the file actually read.
    tire : the tire as read from ``tir_path`` (its own L* values).
    scaling : name -> value of every ``scaling.*`` parameter (applied over the file's).
    mu, frame_id, vertical, input, side : per wheel.
    wheel_tir_file, wheel_tir_path : per wheel, ``W.tir_file`` as given and the file read
        (``tir_path`` when ''); ``wheel_tires`` the tire each wheel runs on.
    mirror : per wheel, True when ``side`` differs from the tire's TYRESIDE (spec §1.5).
    road_height : the road plane of hub-input wheels [m].
    wheel_params : per wheel, its tire with ``scaling`` (node tire only) and ``mu`` applied.
    """

    wheels: tuple[str, ...]
    tir_file: str
    tir_path: str
    tire: TireParams
    transient_model: str
    turn_slip: bool
    preset: str
    rate_hz: float
    input_timeout: float
    max_catchup: float
    output_point: str
    slip_decimation: int
    wrench_decimation: int
    scaling: Mapping[str, float]
    mu: tuple[float, ...]
    frame_id: tuple[str, ...]
    vertical: tuple[str, ...]
    wheel_params: tuple[TireParams, ...]
    road_height: float = 0.0
    input: tuple[str, ...] = ()
    side: tuple[str, ...] = ()
    wheel_tir_file: tuple[str, ...] = ()
    wheel_tir_path: tuple[str, ...] = ()
    wheel_tires: tuple[TireParams, ...] = ()
    mirror: tuple[bool, ...] = ()

    def names(self) -> list[str]:
        """Return every ROS parameter name this config owns."""
        out = [WHEELS, *(s.name for s in GLOBAL_SPECS)]
        out += [SCALING_PREFIX + n for n in self.scaling]
        out += [f'{w}.{s.name}' for w in self.wheels for s in WHEEL_SPECS]
        return out


def resolve_tir(value: str) -> Path:
    """Return the .tir file named by the ``tir_file`` parameter.

    Parameters
    ----------
    value : str
        ``''`` (the packaged default tire), a path (``~`` expanded), or the plain name of a
        tire shipped with the package.

    Returns
    -------
    pathlib.Path
        An existing file.

    Raises
    ------
    ParamError
        When no such file exists.
    """
    from pac2002_ros import resources

    try:
        return resources.resolve_tir(value)
    except (FileNotFoundError, ValueError) as err:
        raise ParamError(TIR_FILE, value, str(err)) from err


def load_tire(value: str) -> tuple[Path, TireParams]:
    """Resolve and read the ``tir_file`` parameter; errors become ParamError('tir_file')."""
    path = resolve_tir(value)
    try:
        return path, read_tir(path)
    except TirError as err:
        raise ParamError(TIR_FILE, value, str(err)) from err


def _number(name: str, value: object, lo: float, hi: float, integer: bool) -> float | int:
    """Check a numeric parameter value: a number (not bool), finite, in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParamError(name, value, f'must be a number, got {type(value).__name__}')
    if not math.isfinite(value):
        raise ParamError(name, value, 'must be finite')
    if integer:
        if value != int(value):
            raise ParamError(name, value, 'must be an integer')
        value = int(value)
    if not lo <= value <= hi:
        raise ParamError(name, value, f'out of range [{lo:g}, {hi:g}]')
    return value if integer else float(value)


def check(spec: Spec, name: str, value: object) -> Any:
    """Return `value` checked against `spec` (ROS name `name`); raise ParamError otherwise."""
    if spec.kind in ('double', 'int'):
        return _number(name, value, spec.lo, spec.hi, spec.kind == 'int')
    if spec.kind == 'bool':
        if not isinstance(value, bool):
            raise ParamError(name, value, 'must be a bool')
        return value
    if not isinstance(value, str):
        raise ParamError(name, value, 'must be a string')
    if spec.choices and value not in spec.choices:
        raise ParamError(name, value, 'must be one of: ' + ', '.join(spec.choices))
    return value


def check_wheels(value: object) -> tuple[str, ...]:
    """Check the ``wheels`` parameter: unique names usable as topic and parameter prefixes."""
    if not isinstance(value, list | tuple) or not value \
            or not all(isinstance(w, str) for w in value):
        raise ParamError(WHEELS, value, 'must be a non-empty string array')
    for w in value:
        if not _WHEEL_NAME.match(w) or w in _RESERVED_WHEELS:
            raise ParamError(WHEELS, value, f'invalid wheel name {w!r} (letters, digits, _; '
                             'starting with a letter; not ' + ', '.join(
                                 sorted(_RESERVED_WHEELS)) + ')')
    if len(set(value)) != len(value):
        raise ParamError(WHEELS, value, 'wheel names must be unique')
    return tuple(value)


def _wheel_params(tire: TireParams, scaling: Mapping[str, float], mu: Sequence[float],
                  tires: Sequence[TireParams | None] = ()) -> tuple[TireParams, ...]:
    """Per wheel: its tire with the scale factors, LMUX, LMUY multiplied by that wheel's mu.

    ``tires[i]`` is wheel i's own tire (``W.tir_file``) or None for the node's `tire`; the
    ``scaling.*`` values apply to the node's tire only, a wheel's own file keeps its L*.
    """
    base = _derived(tire, tuple(sorted(scaling.items())))
    own = list(tires) or [None] * len(mu)
    res = []
    for m, t in zip(mu, own, strict=True):
        b = base if t is None else t
        res.append(b if m == 1.0 else _derived(b, (('LMUX', b.LMUX * m), ('LMUY', b.LMUY * m))))
    return tuple(res)


_DERIVED: dict[tuple[int, tuple], tuple[TireParams, TireParams]] = {}
_DERIVED_MAX = 256


def _derived(tire: TireParams, changes: tuple[tuple[str, float], ...]) -> TireParams:
    """``dataclasses.replace(tire, **dict(changes))``, the same object for the same request.

    A live ``W.mu`` / ``scaling.*`` change (a μ-split toggling between two values, one
    parameter at a time) would otherwise copy the ~300-field TireParams several times per
    wheel on the executor (~0.1 ms each).  TireParams are frozen, so a result can be shared;
    the cache holds ``tire`` itself, so its id is not reused while the entry lives.
    """
    if not changes:
        return tire
    key = (id(tire), changes)
    hit = _DERIVED.get(key)
    if hit is not None and hit[0] is tire:
        return hit[1]
    out = dataclasses.replace(tire, **dict(changes))
    if len(_DERIVED) >= _DERIVED_MAX:
        _DERIVED.clear()
    _DERIVED[key] = (tire, out)
    return out


def _wheel_tires(values: Sequence[str], names: Sequence[str],
                 cache: dict[str, tuple[Path, TireParams]] | None = None
                 ) -> tuple[tuple[str, ...], tuple[TireParams | None, ...]]:
    """Read each wheel's ``W.tir_file`` ('' = None: the node's tire); ParamError names W."""
    cache = {} if cache is None else cache
    paths, tires = [], []
    for w, v in zip(names, values, strict=True):
        if v == '':
            paths.append('')
            tires.append(None)
            continue
        if v not in cache:
            try:
                cache[v] = load_tire(v)
            except ParamError as err:
                raise ParamError(f'{w}.{WHEEL_TIR_FILE}', v, err.reason) from err
        path, t = cache[v]
        paths.append(str(path))
        tires.append(t)
    return tuple(paths), tuple(tires)


def _sided(cfg: NodeConfig, own: Sequence[TireParams | None]) -> NodeConfig:
    """`cfg` with wheel_tires, wheel_tir_path and mirror filled in from `own` tires."""
    from pac2002_ros.model.side import mirror_flags

    tires = tuple(cfg.tire if t is None else t for t in own)
    try:
        mirror = mirror_flags(tires, cfg.side)
    except Pac2002Error as err:
        raise ParamError(SIDE, cfg.side, str(err)) from err
    return dataclasses.replace(cfg, wheel_tires=tires, mirror=mirror)


def _scaling_spec(name: str, tire_value: float) -> Spec:
    """Spec of ``scaling.<name>``, its default taken from the tire file."""
    key = KEY_BY_NAME.get(name)
    text = key.description if key is not None else 'scale factor'
    return Spec(SCALING_PREFIX + name, 'double', float(tire_value),
                f'PAC2002 {text} (initialised from the .tir; takes effect at the next step, '
                'transient states kept)', lo=0.0, hi=max(SCALING_MAX, float(tire_value)))


def descriptor(spec: Spec) -> ParameterDescriptor:
    """Return the ParameterDescriptor of `spec` (numeric ones dynamically typed)."""
    d = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    if spec.kind == 'double':
        d.dynamic_typing = True
        d.floating_point_range = [FloatingPointRange(
            from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)]
    elif spec.kind == 'int':
        d.dynamic_typing = True
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def _declare(node: Any, spec: Spec) -> Any:
    """Declare `spec` on `node` and return its checked value (override or default)."""
    value = node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
    return check(spec, spec.name, value)


def declare(node: Any) -> NodeConfig:
    """Declare every tire-node parameter on `node` and return the validated startup config.

    Parameters
    ----------
    node : rclpy.node.Node
        The node; overrides (``-p``, ``--params-file``) are taken into account.

    Returns
    -------
    NodeConfig
        The configuration to start with.

    Raises
    ------
    ParamError
        A value is invalid (the message names the parameter) or the .tir cannot be read.
    """
    wheels = check_wheels(node.declare_parameter(WHEELS, list(DEFAULT_WHEELS), ParameterDescriptor(
        description='wheel names; each W gets topics W/twist, W/load, W/camber, W/deflection, '
                    'W/wrench, W/slip and parameters W.mu, W.frame_id, W.vertical',
        read_only=True)).value)
    g = {s.name: _declare(node, s) for s in GLOBAL_SPECS}
    path, tire = load_tire(g[TIR_FILE])
    scaling = {n: _declare(node, _scaling_spec(n, getattr(tire, n))) for n in SCALING_NAMES}
    for n, v in scaling.items():
        check_scaling(n, v)
    per = {s.name: [] for s in WHEEL_SPECS}
    for w in wheels:
        for s in WHEEL_SPECS:
            spec = dataclasses.replace(s, name=f'{w}.{s.name}')   # W.frame_id '': frame_ids()
            per[s.name].append(_declare(node, spec))
    paths, own = _wheel_tires(per[WHEEL_TIR_FILE], wheels)
    cfg = NodeConfig(
        wheels=wheels, tir_file=g[TIR_FILE], tir_path=str(path), tire=tire,
        transient_model=g[TRANSIENT_MODEL], turn_slip=g[TURN_SLIP], preset=g[PRESET],
        rate_hz=g[RATE_HZ], input_timeout=g[INPUT_TIMEOUT], max_catchup=g[MAX_CATCHUP],
        output_point=g[OUTPUT_POINT], slip_decimation=g[SLIP_DECIMATION],
        wrench_decimation=g[WRENCH_DECIMATION],
        scaling=MappingProxyType(scaling), mu=tuple(per[MU]), frame_id=tuple(per[FRAME_ID]),
        vertical=tuple(per[VERTICAL]), wheel_params=_wheel_params(tire, scaling, per[MU], own),
        road_height=g[ROAD_HEIGHT], input=tuple(per[INPUT]), side=tuple(per[SIDE]),
        wheel_tir_file=tuple(per[WHEEL_TIR_FILE]), wheel_tir_path=paths)
    return _sided(cfg, own)


def _spec_of(cfg: NodeConfig, name: str) -> tuple[Spec | None, int]:
    """Return (spec, wheel index or -1) of parameter `name`, (None, -1) when not ours."""
    if name in _GLOBAL:
        return _GLOBAL[name], -1
    if name.startswith(SCALING_PREFIX) and name[len(SCALING_PREFIX):] in cfg.scaling:
        return Spec(name, 'double', 1.0, '', lo=0.0, hi=math.inf), -1
    wheel, _, key = name.rpartition('.')
    if key in _WHEEL and wheel in cfg.wheels:
        return _WHEEL[key], cfg.wheels.index(wheel)
    return None, -1


def _settable_spec(cfg: NodeConfig, p: Parameter) -> tuple[Spec | None, int]:
    """Return the Spec (and wheel index) a set request may change; None: not ours.

    Raises ParamError for read-only parameters and for undeclaring one.
    """
    if p.name == WHEELS:
        raise ParamError(WHEELS, p.value, 'read-only (set it at startup)')
    spec, i = _spec_of(cfg, p.name)
    if spec is None:
        return None, i
    if spec.read_only:
        raise ParamError(p.name, p.value, 'read-only (set it at startup)')
    if p.type_ == Parameter.Type.NOT_SET:
        raise ParamError(p.name, p.value, 'cannot be undeclared')
    return spec, i


def apply(cfg: NodeConfig, parameters: Iterable[Parameter]) -> NodeConfig:
    """Return the candidate config after a batch of parameter changes (nothing is modified).

    Parameters
    ----------
    cfg : NodeConfig
        The config in use.
    parameters : iterable of rclpy.parameter.Parameter
        The batch of a set request; names this node does not own (e.g. ``use_sim_time``)
        are ignored here (rclpy validates them).

    Returns
    -------
    NodeConfig
        The new config; `cfg` itself when the batch changes nothing of ours.

    Raises
    ------
    ParamError
        Any value of the batch is invalid: wrong type, NaN/Inf, out of range, unknown choice,
        read-only, unreadable .tir (the message names the parameter).
    """
    parameters = list(parameters)
    changes: dict[str, Any] = {}
    scaling = dict(cfg.scaling)
    per = {MU: list(cfg.mu), FRAME_ID: list(cfg.frame_id), VERTICAL: list(cfg.vertical),
           INPUT: list(cfg.input), SIDE: list(cfg.side), WHEEL_TIR_FILE: list(cfg.wheel_tir_file)}
    touched = False
    for p in parameters:
        value = p.value
        spec, i = _settable_spec(cfg, p)
        if spec is None:
            continue
        touched = True
        if p.name.startswith(SCALING_PREFIX):
            name = p.name[len(SCALING_PREFIX):]
            try:
                scaling[name] = check_scaling(name, value)
            except ParamError as err:
                raise ParamError(p.name, value, err.reason) from err
        elif i >= 0:
            per[spec.name][i] = check(spec, p.name, value)
        else:
            changes[spec.name] = check(spec, p.name, value)
    if not touched:
        return cfg
    tire, path = cfg.tire, cfg.tir_path
    if TIR_FILE in changes:   # read again even if the name is the same: the file may be new
        new_path, tire = load_tire(changes[TIR_FILE])
        if tire == cfg.tire:
            tire = cfg.tire
        path = str(new_path)
    new = dataclasses.replace(
        cfg, **changes, tir_path=path, tire=tire, scaling=MappingProxyType(scaling),
        mu=tuple(per[MU]), frame_id=tuple(per[FRAME_ID]), vertical=tuple(per[VERTICAL]),
        side=tuple(per[SIDE]), wheel_tir_file=tuple(per[WHEEL_TIR_FILE]))
    # per-wheel files: read again those named in this batch; the others keep their tire
    named = {p.name for p in parameters}
    cache: dict[str, tuple[Path, TireParams]] = {}   # a file named twice is read once
    fresh_files = [f'{w}.{WHEEL_TIR_FILE}' in named for w in cfg.wheels]
    own: list[TireParams | None] = []
    paths = []
    for i, (w, v) in enumerate(zip(cfg.wheels, new.wheel_tir_file, strict=True)):
        if v == '':
            own.append(None)
            paths.append('')
        elif not fresh_files[i] and v == cfg.wheel_tir_file[i]:
            own.append(cfg.wheel_tires[i])
            paths.append(cfg.wheel_tir_path[i])
        else:
            p_, t_ = _wheel_tires([v], [w], cache)
            t = t_[0]
            if t == (cfg.wheel_tires[i] if cfg.wheel_tir_file[i] else None):
                t = cfg.wheel_tires[i]
            own.append(t)
            paths.append(p_[0])
    new = dataclasses.replace(new, wheel_tir_path=tuple(paths))
    tires_changed = any(a is not (b if b is not None else tire)
                        for a, b in zip(cfg.wheel_tires, own, strict=True))
    if tire is not cfg.tire or new.scaling != cfg.scaling or tires_changed:
        new = dataclasses.replace(new, wheel_params=_wheel_params(tire, scaling, new.mu, own))
    elif new.mu != cfg.mu:   # only mu: wheels whose mu is unchanged keep their object
        fresh = _wheel_params(tire, scaling, new.mu, own)
        new = dataclasses.replace(new, wheel_params=tuple(
            old if m0 == m1 else f
            for old, f, m0, m1 in zip(cfg.wheel_params, fresh, cfg.mu, new.mu, strict=True)))
    return _sided(new, own)


def needs_new_model(old: NodeConfig, new: NodeConfig) -> bool:
    """Return True when `new` needs a new model (tire file, model, turn slip or preset)."""
    return any(getattr(old, f) is not getattr(new, f) and getattr(old, f) != getattr(new, f)
               for f in _MODEL_FIELDS)


def coerce(cfg: NodeConfig, parameters: Sequence[Parameter]) -> list[Parameter]:
    """Pre-set callback body: coerce integer literals (``ros2 param set`` sends ``1`` as INTEGER).

    INTEGER -> DOUBLE for floating-point parameters, integral DOUBLE -> INTEGER for integer ones.

    Parameters
    ----------
    cfg : NodeConfig
        The config in use (to know the parameter kinds).
    parameters : sequence of rclpy.parameter.Parameter
        The requested batch.

    Returns
    -------
    list of rclpy.parameter.Parameter
        The batch with coerced values; anything else passes unchanged (validated later).
    """
    out = []
    for p in parameters:
        spec, _ = _spec_of(cfg, p.name)
        if spec is not None and spec.kind == 'double' and p.type_ == Parameter.Type.INTEGER:
            p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
        elif spec is not None and spec.kind == 'int' and p.type_ == Parameter.Type.DOUBLE \
                and math.isfinite(p.value) and p.value == int(p.value):
            p = Parameter(p.name, Parameter.Type.INTEGER, int(p.value))
        out.append(p)
    return out


def frame_ids(cfg: NodeConfig) -> tuple[str, ...]:
    """Return the header.frame_id of each wheel's messages.

    ``W.frame_id`` (``cfg.frame_id``, the parameter as given), or when it is ``''`` (the
    default) ``W_contact`` with ``output_point = contact`` and ``W_wheel`` with
    ``wheel_center``: the frame follows the reference point of the moments.
    """
    suffix = '_wheel' if cfg.output_point == 'wheel_center' else '_contact'
    return tuple(f or w + suffix for w, f in zip(cfg.wheels, cfg.frame_id, strict=True))


def precheck(cfg: NodeConfig, parameters: Iterable[Parameter]) -> None:
    """Check a batch cheaply (no file is read): types, ranges, choices, read-only, files exist.

    What :func:`apply` checks except the contents of .tir files, for the batches whose
    :func:`apply` runs off the node's executor thread (it reads files).

    Parameters
    ----------
    cfg : NodeConfig
        The config in use.
    parameters : iterable of rclpy.parameter.Parameter
        The batch of a set request (names not ours are ignored).

    Raises
    ------
    ParamError
        A value is invalid, or a .tir file named does not exist (the message names the
        parameter).
    """
    for p in parameters:
        value = p.value
        spec, _ = _settable_spec(cfg, p)
        if spec is None:
            continue
        if p.name.startswith(SCALING_PREFIX):
            try:
                check_scaling(p.name[len(SCALING_PREFIX):], value)
            except ParamError as err:
                raise ParamError(p.name, value, err.reason) from err
            continue
        value = check(spec, p.name, value)
        if spec.name == TIR_FILE and (value or p.name == TIR_FILE):   # '' per wheel: the node's
            try:
                resolve_tir(value)
            except ParamError as err:
                raise ParamError(p.name, value, err.reason) from err
