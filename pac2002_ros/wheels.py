"""The per-step pipeline of N tire wheels: held inputs -> Fz -> model step -> wrench. ROS-free.

One implementation for the tire node (node.py wires the stages into its callbacks: W/odom,
the timer, the publisher) and for the in-process tires of ``vehicle_sim``
(vehicle/tires.py calls :meth:`TireWheels.step` once per lock-step step). The stages, in the
order a node step runs them:

1. **inputs held** per wheel (:class:`~pac2002_ros.wheel_inputs.WheelInputs`): road input
   through the setters of :attr:`TireWheels.inputs`; hub input through
   :meth:`~TireWheels.take_odom`: ``hub_kinematics_one`` (model/hub.py) of the wheel body's
   pose and twist gives Vx, Vy, Ω, ψ̇ (checked as a twist), γ, ρ, ρ̇ and the contact frame,
   kept for stage 4;
2. :meth:`~TireWheels.set_loads`: Fz per wheel: 0 for a wheel that is not stepped, the held
   load (``load`` road wheels), or the tire's vertical model (model/vertical.py) of the held
   ρ, ρ̇, γ, Ω with the E116 terms of the last recorded Fx, Fy (``deflection`` road wheels and
   hub wheels);
3. :meth:`~TireWheels.step_rows`: one model step of all wheels (rows of the ``TireForces``
   fields);
4. :meth:`~TireWheels.record`, then :meth:`~TireWheels.wrench` per wheel: Fx, Fy kept for the
   next E116 terms, and the wrench the node publishes: for a hub wheel the force and moment of
   the road on the wheel about its centre in the fixed frame (``road_wrench_one``, model/hub.py),
   for a road wheel the tire's at C, or moved to the wheel centre
   (``output_point = wheel_center``, :func:`to_wheel_center`).

The caller keeps the rest: which wheels step (liveness), rejection messages, non-finite
guards, publishing. The formulas are those of model/ (hub.py, vertical.py); nothing is
computed here that is not a call to them, except the moment transfer of :func:`to_wheel_center`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import logging
from typing import Any, NamedTuple

import numpy as np

from pac2002_ros.model.hub import hub_kinematics_one, road_wrench_one
from pac2002_ros.wheel_inputs import WheelInputs

_LOG = logging.getLogger('pac2002_ros.wheels')
__all__ = ['BAD_POSE', 'Rejection', 'TireWheels', 'WheelSetup', 'build_model',
           'to_wheel_center']

# Rejection reason of a W/odom whose pose cannot be used (hub_kinematics_one: valid False).
BAD_POSE = 'not finite, overflowing, or not a unit quaternion'

ModelFactory = Callable[..., Any]
_ZERO_WRENCH = (0.0,) * 6


class Rejection(NamedTuple):
    """Why an input was not taken: the reason and the values that were refused (text)."""

    reason: str
    value: str


class WheelSetup(NamedTuple):
    """The per-wheel settings of a :class:`TireWheels` (the node's come from its NodeConfig).

    Attributes
    ----------
    params : tuple of TireParams
        Per wheel, the tire the model steps (scaling and friction applied).
    input : tuple of str
        Per wheel, ``'road'`` (twist, load or deflection, camber) or ``'hub'`` (odometry).
    vertical : tuple of str
        Per road wheel, ``'load'`` or ``'deflection'`` (hub wheels: always the deflection).
    preset : str
        ``'mfeval'`` or ``'pac2002'`` (the vertical model's law).
    road_height : float
        The road plane z = road_height of hub wheels, in their fixed frame [m].
    output_point : str
        ``'contact'`` or ``'wheel_center'``: where a road wheel's wrench is given.
    """

    params: tuple[Any, ...]
    input: tuple[str, ...]
    vertical: tuple[str, ...]
    preset: str = 'mfeval'
    road_height: float = 0.0
    output_point: str = 'contact'


def build_model(name: str, params: Sequence[Any], mirror: Sequence[bool], *,
                turn_slip: bool = False, preset: str = 'mfeval',
                factory: ModelFactory | None = None) -> Any:
    """Build the transient model of N wheels, the mirrored ones wrapped (spec §1.5).

    Parameters
    ----------
    name : str
        Transient model name (``model.transient.MODELS``).
    params : sequence of TireParams
        Per wheel.
    mirror : sequence of bool
        Per wheel, True when the tire is mounted on the other side than its TYRESIDE
        (``model.side.mirror_flags``).
    turn_slip : bool
        Turn slip on.
    preset : str
        ``'mfeval'`` or ``'pac2002'``.
    factory : callable, optional
        ``factory(name, params_list, n_wheels=, turn_slip=, preset=) -> model``; default
        ``model.transient.make_model``.

    Returns
    -------
    object
        The model (``step_rows``/``step``, ``set_params``, ``reset``).
    """
    if factory is None:
        from pac2002_ros.model.transient import make_model as factory

        _prefetch(name, list(params), turn_slip, preset)
    model = factory(name, list(params), n_wheels=len(params), turn_slip=turn_slip,
                    preset=preset)
    if any(mirror):   # spec §1.5: the side differs from the tire's TYRESIDE
        from pac2002_ros.model.side import MirroredModel

        model = MirroredModel(model, mirror)
    return model


def _prefetch(name: str, params: list, turn_slip: bool, preset: str) -> None:
    """Compile the model's kernels that are not on disk yet, in a child process.

    numba holds the GIL while it compiles, which would stall the caller's other threads
    (the node's executor, during a live tir_file change); a disk-cache load does not.  Any
    failure here leaves the compilation to the model build itself.
    """
    from pac2002_ros.errors import Pac2002Error
    from pac2002_ros.model import kernels
    from pac2002_ros.model.transient import MODELS

    if name not in MODELS or not kernels.available():
        return
    try:
        kernels.prefetch(kernels.transient_specs(params, turn_slip, preset, model=name))
    except Pac2002Error:
        return                  # invalid settings: the model build reports them
    except Exception as err:    # e.g. the child failed: the build compiles in-process
        _LOG.warning(f'kernel prefetch failed ({type(err).__name__}: {err}); compiling '
                     'in this process')


def to_wheel_center(Fx: float, Fy: float, Mx: float, My: float, Rl: float
                    ) -> tuple[float, float]:
    """Transfer Mx, My from the contact point C to the wheel centre (Rl above C along z_W).

    M_centre = M_C + r × F with r = C - centre = (0, 0, -Rl):  Mx + Rl·Fy,  My - Rl·Fx
    (Mz is unchanged; spec §1.1 axes).

    Parameters
    ----------
    Fx, Fy : float
        Longitudinal and lateral force at C [N].
    Mx, My : float
        Overturning and rolling-resistance moment at C [N m].
    Rl : float
        Loaded radius [m].

    Returns
    -------
    tuple of float
        (Mx, My) about the wheel centre [N m].
    """
    return Mx + Rl * Fy, My - Rl * Fx


class TireWheels:
    """Held inputs, loads, model step and output wrenches of N wheels (module docstring).

    Parameters
    ----------
    model : object
        The transient model of the N wheels (:func:`build_model`); replaced as a whole by
        assigning :attr:`model` (the held inputs stay valid).
    setup : WheelSetup
        The per-wheel settings; changed later by :meth:`configure`.

    Attributes
    ----------
    inputs : WheelInputs
        The held inputs (the road-input setters write into it).
    fz : list of float
        The load of each wheel at the next step [N] (set by :meth:`set_loads`).
    wheel : WheelState
        The model's inputs: views of the lists of :attr:`inputs` and :attr:`fz` (no copy).
    last_rows : list of tuple or None
        The rows last recorded (:meth:`record`), None before.
    """

    def __init__(self, model: Any, setup: WheelSetup) -> None:
        from pac2002_ros.model.transient import TireForces, WheelState

        n = len(setup.params)
        self.n = n
        self.model = model
        self.inputs = inp = WheelInputs(n)
        self.fz = [0.0] * n
        self.wheel = WheelState(inp.Vx, inp.Vy, inp.omega, inp.yaw_rate, inp.gamma, self.fz)
        self.zero_rows = [(0.0,) * len(TireForces._fields)] * n
        self._rl = TireForces._fields.index('Rl')
        self.last_rows: list[tuple[float, ...]] | None = None
        self._fx, self._fy = [0.0] * n, [0.0] * n   # Fx, Fy last recorded (E116 terms) [N]
        # per hub wheel: (HubKinematics, wheel-centre position) of the last odometry taken
        self._hub: list[tuple[Any, Sequence[float]] | None] = [None] * n
        self._vertical: list[Any] = [None] * n
        self.setup: WheelSetup | None = None
        self.configure(setup)

    @classmethod
    def for_hub(cls, params: Sequence[Any], sides: Sequence[str], model: str, *,
                preset: str = 'mfeval', turn_slip: bool = False, road_height: float = 0.0,
                factory: ModelFactory | None = None) -> TireWheels:
        """N hub-input wheels (the in-process tires of vehicle_sim).

        Parameters
        ----------
        params : sequence of TireParams
            Per wheel.
        sides : sequence of str
            ``'left'`` / ``'right'`` per wheel (``''``: as the tire file says).
        model : str
            Transient model name.
        preset : str
            ``'mfeval'`` or ``'pac2002'``.
        turn_slip : bool
            Turn slip on.
        road_height : float
            Road plane z [m].
        factory : callable, optional
            Model factory (:func:`build_model`).

        Returns
        -------
        TireWheels
            Every wheel ``input = 'hub'``.
        """
        from pac2002_ros.model.side import mirror_flags

        params = tuple(params)
        n = len(params)
        built = build_model(model, params, mirror_flags(params, sides), turn_slip=turn_slip,
                            preset=preset, factory=factory)
        return cls(built, WheelSetup(params, ('hub',) * n, ('deflection',) * n, preset,
                                     road_height))

    # ----------------------------------------------------------------- settings

    def configure(self, setup: WheelSetup) -> None:
        """Take over new settings; a wheel's vertical model is rebuilt when its tire changed.

        Parameters
        ----------
        setup : WheelSetup
            For the same N wheels. The model is not touched: give it changed parameters
            first (:meth:`set_params`, or the model's own ``set_params``).
        """
        from pac2002_ros.model.vertical import VerticalModel

        if len(setup.params) != self.n:
            raise ValueError(f'setup for {len(setup.params)} wheels, pipeline has {self.n}')
        old = self.setup
        for i, (P, m, v) in enumerate(zip(setup.params, setup.input, setup.vertical,
                                          strict=True)):
            deflection = v == 'deflection' or m == 'hub'
            if (old is None or P is not old.params[i] or setup.preset != old.preset
                    or deflection != (self._vertical[i] is not None)):
                self._vertical[i] = VerticalModel(P, setup.preset) if deflection else None
        # Fz from the held load; else from the deflection (W/deflection or the hub geometry)
        self._by_load = [v == 'load' and m == 'road'
                         for v, m in zip(setup.vertical, setup.input, strict=True)]
        self._vertical_arrays = None     # (VC, T) of the compiled loads, made on first use
        self._center = setup.output_point == 'wheel_center'
        self.setup = setup

    def set_params(self, i: int, params: Any) -> None:
        """Give wheel `i` new tire parameters: the model's (states kept) and its vertical model.

        Parameters
        ----------
        i : int
            Wheel index.
        params : TireParams
            The new parameters.
        """
        self.model.set_params(i, params)
        ps = list(self.setup.params)
        ps[i] = params
        self.configure(self.setup._replace(params=tuple(ps)))

    # ----------------------------------------------------------------- stage 1: inputs

    def take_odom(self, i: int, position: Sequence[float], orientation: Sequence[float],
                  linear: Sequence[float], angular: Sequence[float], now_ns: int
                  ) -> Rejection | None:
        """Hold the tire inputs of hub wheel `i` from its body's odometry (model/hub.py).

        Parameters
        ----------
        i : int
            Wheel index.
        position : sequence of 3 float
            Wheel centre in the fixed frame [m].
        orientation : sequence of 4 float
            Wheel-body quaternion x, y, z, w (body y = spin axis).
        linear, angular : sequence of 3 float
            Wheel-centre velocity [m/s] and body angular velocity [rad/s], body axes.
        now_ns : int
            Receive time [ns] (> 0), for liveness and staleness.

        Returns
        -------
        Rejection or None
            None when taken; else why not (nothing held changes).
        """
        k = hub_kinematics_one(position, orientation, linear, angular,
                               self.setup.road_height, self.setup.params[i].UNLOADED_RADIUS)
        if not k.valid:
            return Rejection(BAD_POSE, f'position={tuple(position)} '
                                       f'orientation={tuple(orientation)}')
        inp = self.inputs
        reason = inp.set_twist(i, k.Vx, k.Vy, k.omega, k.yaw_rate, now_ns)
        if reason is not None:
            return Rejection(reason, f'Vx={k.Vx} Vy={k.Vy} Ω={k.omega} ψ̇={k.yaw_rate}')
        inp.gamma[i] = k.gamma
        inp.rho[i] = k.rho          # 0 when lifted: no contact, Fz = 0
        inp.rho_dot[i] = k.rho_dot
        inp.deflection_ns[i] = now_ns
        inp.changed = True
        self._hub[i] = (k, position)
        return None

    def liveness_inputs(self) -> tuple[list[int], list[int], list[bool]]:
        """Per wheel: receive time of the twist and of the vertical input [ns], road contact.

        The arguments of ``liveness.Liveness.update`` (0 = never received).
        """
        inp, by_load = self.inputs, self._by_load
        r = range(self.n)
        src = [inp.load_ns[i] if by_load[i] else inp.deflection_ns[i] for i in r]
        contact = [(inp.Fz[i] if by_load[i] else inp.rho[i]) > 0.0 for i in r]
        return inp.twist_ns, src, contact

    @property
    def loads_follow_forces(self) -> bool:
        """Whether some wheel's Fz changes with every step, so :meth:`set_loads` runs each step.

        True with deflection and hub wheels (the vertical model's E116 terms of the last
        recorded Fx, Fy); False when every load is held (it then changes only with an input
        or a wheel's liveness).
        """
        return not all(self._by_load)

    # ----------------------------------------------------------------- stages 2-3: step

    def set_loads(self, stepping: Sequence[bool]) -> None:
        """Set :attr:`fz` for the next step (stage 2).

        Parameters
        ----------
        stepping : sequence of bool
            Per wheel, True when the model steps it (live or lifted); else Fz = 0.
        """
        inp, fz, by_load, vertical = self.inputs, self.fz, self._by_load, self._vertical
        fx, fy = self._fx, self._fy
        loads = self._compiled_loads() if self.loads_follow_forces else None
        for i in range(self.n):
            if not stepping[i]:
                fz[i] = 0.0
            elif by_load[i]:
                fz[i] = inp.Fz[i]
            elif loads is not None:   # Fz from deflection, compiled (vertical.vertical_load)
                fz[i] = loads[i]
            else:   # Fz from deflection (vertical.py), E116 terms from the last record
                fz[i] = vertical[i].force(inp.rho[i], inp.rho_dot[i], inp.gamma[i],
                                          inp.omega[i], fx[i], fy[i])

    def _compiled_loads(self) -> list[float] | None:
        """Fz from deflection of every wheel in the model's compiled step, or None.

        One call of the step module's ``loads`` (``CompiledStep.vertical_loads``) over the
        held deflection inputs and the last recorded Fx, Fy (E116); the rows of load-input
        wheels are computed too and not used.  None when the model steps on the Python path.
        """
        step = getattr(self.model, 'compiled_step', None)
        if step is None:
            return None
        arrays = self._vertical_arrays
        if arrays is None:
            from pac2002_ros.model.transient.compiled import vertical_arrays

            VC, T = vertical_arrays(self._vertical)
            arrays = self._vertical_arrays = (VC, T, np.empty((6, self.n)), np.empty(self.n))
        VC, T, X, out = arrays
        inp = self.inputs
        X.reshape(-1)[:] = [*inp.rho, *inp.rho_dot, *inp.gamma, *inp.omega, *self._fx,
                            *self._fy]          # one flat list: faster than six rows
        step.vertical_loads(X, VC, T, out)
        return out.tolist()

    def step_rows(self, dt: float) -> list[tuple[float, ...]]:
        """One model step of the held inputs as per-wheel rows of the ``TireForces`` fields.

        ``step_rows`` of the package's models; any other model's ``step`` (TireForces of
        arrays, e.g. a test double) is converted.

        Parameters
        ----------
        dt : float
            Step [s].

        Returns
        -------
        list of tuple
            One row per wheel.
        """
        model = self.model
        fast = getattr(model, 'step_rows', None)
        if fast is not None:
            return fast(dt, self.wheel)
        return list(zip(*(np.asarray(f, dtype=float).tolist()
                          for f in model.step(dt, self.wheel)), strict=True))

    # ----------------------------------------------------------------- stage 4: outputs

    def record(self, rows: list[tuple[float, ...]]) -> None:
        """Keep `rows` (:attr:`last_rows`) and their Fx, Fy for the next loads' E116 terms.

        Parameters
        ----------
        rows : list of tuple
            A step's rows (:meth:`step_rows`).
        """
        self.last_rows = rows
        fx, fy = self._fx, self._fy
        for i, r in enumerate(rows):
            fx[i], fy[i] = r[0], r[1]

    def wrenches(self, rows: list[Sequence[float]], stepping: Sequence[bool]
                 ) -> list[Sequence[float] | None]:
        """:meth:`record` `rows`, then return every wheel's output wrench (:meth:`wrench`).

        The node's publishing step in one call: a wheel not stepped gets a zero wrench, a
        stepped wheel whose row has a non-finite force, moment or Rl gets None (the caller
        publishes zeros and resets it).

        Parameters
        ----------
        rows : list of sequence
            A step's rows (:meth:`step_rows`).
        stepping : sequence of bool
            Per wheel, True when the model stepped it (live or lifted).

        Returns
        -------
        list
            Per wheel (Fx, Fy, Fz, Mx, My, Mz), or None.
        """
        self.record(rows)   # the next loads' E116 terms
        hub, rl, center = self._hub, self._rl, self._center
        out: list[Sequence[float] | None] = []
        for i, r in enumerate(rows):
            if not stepping[i]:
                out.append(_ZERO_WRENCH)
                continue
            v = r[:6]
            Fx, Fy, Fz, Mx, My, Mz = v
            if (Fx + Fy + Fz + Mx + My + Mz + r[rl]) * 0.0 != 0.0:     # NaN or Inf somewhere
                out.append(None)
            elif hub[i] is None and not center:   # a road wheel's wrench at C: the row's
                out.append(v)
            else:
                out.append(self.wrench(i, r))
        return out

    def wrench(self, i: int, row: tuple[float, ...]) -> tuple[float, ...]:
        """Return the output wrench (Fx, Fy, Fz, Mx, My, Mz) of wheel `i` from its row.

        Parameters
        ----------
        i : int
            Wheel index.
        row : tuple of float
            The wheel's ``TireForces`` row (finite).

        Returns
        -------
        tuple of 6 float
            Hub wheel: road on wheel, about the centre, fixed frame [N], [N m]; road wheel:
            the tire's wrench in ISO-W axes at C, or about the centre (``wheel_center``).
        """
        Fx, Fy, Fz, Mx, My, Mz = v = row[:6]
        hub = self._hub[i]
        if hub is not None:   # hub input: road on wheel, at the centre, fixed frame
            k, pos = hub
            f, m = road_wrench_one(k.axes, k.contact, pos, v[:3], v[3:6])
            return (*f, *m)
        if self._center:
            return (Fx, Fy, Fz, *to_wheel_center(Fx, Fy, Mx, My, row[self._rl]), Mz)
        return v

    # ----------------------------------------------------------------- all stages

    def step(self, dt: float, odoms: Sequence[Any], now_ns: int = 1
             ) -> list[tuple[float, ...]]:
        """One lock-step step of hub wheels: odometry in, road-on-wheel wrenches out.

        The node's hub path over one odometry round and one timer tick, in its order:
        :meth:`take_odom` per wheel, :meth:`set_loads` (every wheel stepped),
        :meth:`step_rows`, :meth:`record`, :meth:`wrench` per wheel.

        Parameters
        ----------
        dt : float
            Step [s].
        odoms : sequence
            Per wheel an object with ``position``, ``orientation``, ``linear``, ``angular``
            (``vehicle.plant.WheelOdom``).
        now_ns : int
            Receive time given to the inputs [ns] (> 0).

        Returns
        -------
        list of tuple
            Per wheel (Fx, Fy, Fz, Mx, My, Mz) [N], [N m].

        Raises
        ------
        ModelInputError
            An odometry the node would reject (the wheel named).
        """
        from pac2002_ros.errors import ModelInputError

        for i, o in enumerate(odoms):
            bad = self.take_odom(i, o.position, o.orientation, o.linear, o.angular, now_ns)
            if bad is not None:
                raise ModelInputError(f'wheel {i}: odometry rejected: {bad.reason} '
                                      f'({bad.value})')
        self.set_loads([True] * self.n)
        rows = self.step_rows(dt)
        self.record(rows)
        return [self.wrench(i, r) for i, r in enumerate(rows)]
