"""Base of the fixed-step tyre models: wheel state, outputs, book keeping (spec §5, STYLE §3.3).

Like scipy's ``OdeSolver``: :class:`TransientModel` validates (``dt > 0``, shapes, finite
inputs) and keeps the books (time, step count, per-wheel parameters and modes); a subclass
supplies ``wheel_step``, the pure step of one wheel on plain floats and NamedTuples (the node
steps 1-8 wheels at 1 kHz; numpy on 4-element arrays costs ~20x more than floats)::

    wheel_step(law, law_old, radius, slips, P, Po, M, C, dt,
               Vx, Vy, omega, yaw_rate, gamma, Fz, s) -> (TireForces, state)

``law``/``law_old`` (the current and previous steady-state law), ``radius`` (E19-E21) and
``slips`` (E2-E8) are the callables of the wheel, each called with its parameter handle
first (``P``, or ``Po`` for the previous law); ``M`` the wheel's Mode, ``C`` its constants
(the subclass's ``Const``), ``s`` its state (``State``, with the transition weights ``tr``).
The same source runs on Python floats (this module) and compiled (``compiled.py``: the
callables become the generated kernels, ``M`` is folded, P is the packed parameter array);
``wheel_step`` handles the airborne wheel (Fz <= 0: states reset, forces zero) and the
last-resort non-finite fallback itself (``airborne``, ``checked``).

One step, for every wheel: kinematic slips from the inputs (kinematics.py, E2-E8), the state
advanced over ``dt`` with the inputs held (zero-order hold), the steady-state law evaluated at
the new transient slips.  Coefficients that depend on the law's outputs (relaxation lengths,
stiffnesses, contact length, slip-force slopes) are taken from the previous evaluation of the
same wheel (one step lag, exact at constant inputs); a wheel without one (first step, after a
reset) is evaluated once more before its update.  A parameter swap on a transient model
starts a road-condition transition (transition.py): the previous and the new law are blended
with a weight that relaxes over the model's relaxation length, states kept.
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import backend, kernels
from pac2002_ros.model.common import pressure_increment, rolling_radius
from pac2002_ros.model.kinematics import eps_gamma_at_load, wheel_slips
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import Forces, compiled, forces_row, forces_solver
from pac2002_ros.model.transient.transition import NO_BLEND, START

Array = npt.NDArray[np.float64]

SIGMA_MIN = 1e-4  # relaxation lengths below this are "no relaxation" [m] (spec §5.1 guards)
# [R] below: pinned by test_absurd_but_finite_inputs
SLIP_MAX = 1e3    # bound of the transient slip states |kappa'|, |tan alpha'| (finite states) [R]


class WheelState(NamedTuple):
    """Inputs of one step for N wheels: (N,) arrays (or floats, broadcast), SI, ISO-W.

    Velocities are those of the wheel centre in the wheel's road-plane frame (x forward along
    the wheel plane, y left, z up); ``omega`` is the spin rate about the axle (> 0 rolling
    forward), ``yaw_rate`` the yaw rate of the wheel about the road normal.
    """

    Vx: Any        # [m/s]
    Vy: Any        # [m/s]
    omega: Any     # [rad/s]
    yaw_rate: Any  # [rad/s]
    gamma: Any     # inclination angle [rad]
    Fz: Any        # vertical load [N]; <= 0 means airborne


class TireForces(NamedTuple):
    """Outputs of one step for N wheels, each an (N,) float array (SI, ISO-W, at C).

    ``kappa``, ``alpha``, ``phit`` are the kinematic slips of the wheel (kinematics.py);
    ``kappa_t``, ``alpha_t`` the slips at which the steady-state law was evaluated (transient
    slips; equal to the guarded kinematic slips for ``steady_state``).  ``wheel_step``
    returns one wheel's as floats.
    """

    Fx: Array
    Fy: Array
    Fz: Array
    Mx: Array
    My: Array
    Mz: Array
    kappa: Array
    alpha: Array
    phit: Array
    kappa_t: Array
    alpha_t: Array
    Re: Array
    Rl: Array


class Const(NamedTuple):
    """Per-wheel constants every model uses (a model's ``Const`` starts with these fields)."""

    dpi: float    # pressure increment (E14) [B 4.E2b]
    VXLOW: float  # low-speed threshold [m/s] (> 0)
    R0: float     # unloaded radius [m]


def airborne(kappa: float, alpha: float, phit: float, Re: float, R_om: float) -> TireForces:
    """Return the outputs of a wheel off the ground (Fz <= 0, spec §5.2 reset): forces zero."""
    return TireForces(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, kappa, alpha, phit, 0.0, 0.0, Re, R_om)


def failed(Fz: float, R0: float) -> TireForces:
    """Return the last-resort outputs, never reached with physical inputs: zero forces [R].

    [R] pinned by test_nonfinite_and_absurd_inputs.
    """
    return TireForces(0.0, 0.0, Fz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, R0, R0)


def finite(out: TireForces) -> bool:
    """Return whether the outputs that carry the model's arithmetic are all finite."""
    return math.isfinite(out.Fx + out.Fy + out.Mx + out.My + out.Mz + out.kappa_t
                         + out.alpha_t + out.Rl + out.kappa + out.alpha + out.phit + out.Re)


def wheel_step(update, law, law_old, radius, slips, P, Po, M, C, dt: float, Vx: float,
               Vy: float, omega: float, yaw_rate: float, gamma: float, Fz: float, s, s0):
    """One step of one wheel: kinematics, the model's ``update``, the guards (module doc).

    ``update(law, law_old, P, Po, M, C, dt, Vx, omega, yaw_rate, gamma, Fz, eps_g, Vsx, Vsy,
    kappa, alpha, phit, phi, s) -> (Fx, Fy, Mx, My, Mz, kappa_t, alpha_t, Rl, state)`` is
    the model's pure update at the kinematic slips; ``s0`` the state of a wheel at rest.
    """
    if Fz <= 0.0:                                                       # airborne (§5.2 reset)
        Re, R_om = radius(P, 0.0, omega, C.dpi)                         # E19-E21
        Vsx, Vsy, kappa, alpha, phit, phi = slips(P, Vx, Vy, omega, yaw_rate, gamma, Re, 0.0,
                                                  C.VXLOW)              # E2-E8
        return airborne(kappa, alpha, phit, Re, R_om), s0               # lands on the new road
    Re, R_om = radius(P, Fz, omega, C.dpi)                              # E19-E21
    eps_g = eps_gamma_at_load(backend.PY, P, Fz)                        # E9
    Vsx, Vsy, kappa, alpha, phit, phi = slips(P, Vx, Vy, omega, yaw_rate, gamma, Re, eps_g,
                                              C.VXLOW)                  # E2-E8
    Fx, Fy, Mx, My, Mz, kt, at, Rl, st = update(law, law_old, P, Po, M, C, dt, Vx, omega,
                                                yaw_rate, gamma, Fz, eps_g, Vsx, Vsy, kappa,
                                                alpha, phit, phi, s)
    out = TireForces(Fx, Fy, Fz, Mx, My, Mz, kappa, alpha, phit, kt, at, Re, Rl)
    if finite(out):
        return out, st
    # last resort, never reached with physical inputs: drop the state, zero output [R]
    # ... [R] pinned by test_nonfinite_and_absurd_inputs
    return failed(Fz, C.R0), s0


def travel(Vx: float, VXLOW: float, dt: float) -> float:
    """Travel of a step for the road transition: max(|Vx|, VXLOW)·dt [m] (transition.py)."""
    w = abs(Vx)
    return (w if w > VXLOW else VXLOW) * dt


def law_hook(row):
    """Return the Python ``law(P, ...)`` of ``wheel_step`` for a bound law row."""
    new = tuple.__new__

    def law(_P, Fz, kappa, alpha, gamma, phit, Vx, omega, phi):
        return new(Forces, row(Fz, kappa, alpha, gamma, phit, Vx, omega, phi))
    return law


class TireLaw:
    """The steady-state tyre law evaluated by the transient models: the Magic Formula.

    ``row`` returns the fields of ``steady_state.Forces`` as floats for one wheel; ``radius``
    the effective and free rolling radius (E19-E21).  Tests substitute simpler laws (a model
    with another law steps on the Python path).
    """

    def row(self, P, M: Mode, Fz: float, kappa: float, alpha: float, gamma: float,
            phit: float, Vx: float, omega: float, phi: float | None) -> tuple:
        """Steady-state Forces fields at one operating point (spec §3 via ``forces_row``)."""
        return forces_row(P, M, Fz, kappa, alpha, gamma, phit, Vx, omega, phi)

    def bind(self, P, M: Mode):
        """``row`` with (P, M) bound: ``f(Fz, kappa, alpha, gamma, phit, Vx, omega, phi)``.

        The Magic Formula binds its compiled per-tyre kernel (``forces_solver``); a law that
        overrides ``row`` is bound as it is.
        """
        if self.is_magic_formula():
            return forces_solver(P, M)
        return functools.partial(self.row, P, M)

    def radius(self, P, Fz: float, omega: float, dpi: float) -> tuple[float, float]:
        """Effective rolling radius Re and free radius R_omega [m] (E19-E21)."""
        return rolling_radius(backend.PY, P, Fz, omega, dpi)

    def bind_radius(self, P, M: Mode):
        """``radius`` as the hook of ``wheel_step``: ``f(P, Fz, omega, dpi) -> (Re, R_omega)``.

        The Magic Formula's is E19-E21 compiled for the tyre (specialize.py).
        """
        if type(self).radius is TireLaw.radius:
            fn = compiled(P, M, 'common.rolling_radius')
            if fn is not None:
                return functools.partial(fn, backend.PY)
        return self.radius

    def is_magic_formula(self) -> bool:
        """Whether this is the package's law (not a substitute): it may step compiled."""
        return type(self).row is TireLaw.row and type(self).radius is TireLaw.radius


class WheelConst:
    """Per-wheel constants and callables derived once from the parameters (``set_params``).

    The callables of the Python path (``row``, ``law``, ``radius``, ``slips``) are built on
    first use: a model that steps compiled never needs them (nor their kernels).
    """

    def __init__(self, P, mode: Mode, law: TireLaw, C: tuple) -> None:
        self.P = P
        self.M = mode
        self._tire_law = law
        self.turn_slip = mode.turn_slip
        self.C = C                              # the model's Const (plain floats)
        self.R0 = P.UNLOADED_RADIUS

    @functools.cached_property
    def row(self):
        """The law bound to (P, mode): ``TireLaw.bind``."""
        return self._tire_law.bind(self.P, self.M)

    @functools.cached_property
    def law(self):
        """``row`` as ``wheel_step`` calls it."""
        return law_hook(self.row)

    @functools.cached_property
    def radius(self):
        """Re, R_omega (E19-E21) as ``wheel_step`` calls it."""
        return self._tire_law.bind_radius(self.P, self.M)

    @functools.cached_property
    def slips(self):
        """E2-E8 as ``wheel_step`` calls it."""
        fn = compiled(self.P, self.M, 'kinematics.wheel_slips') or wheel_slips
        return functools.partial(_slips_hook, fn)

    def prepare(self) -> None:
        """Build the Python-path callables now (before stepping on a thread that must not)."""
        for _ in (self.law, self.radius, self.slips):
            pass


def _slips_hook(fn, _P, Vx, Vy, omega, yaw_rate, gamma, Re, eps_g, v_low):
    return fn(backend.PY, Vx, Vy, omega, yaw_rate, gamma, Re, eps_g, v_low)


def base_const(P) -> tuple[float, float, float]:
    """Return the fields of :class:`Const` for parameters ``P``."""
    dpi = pressure_increment(backend.PY, P, P.INFLPRES)                 # E14 [B 4.E2b]
    # [R] below: pinned by test_file_without_vxlow_uses_1_m_s
    vxlow = P.VXLOW if P.VXLOW > 0.0 else 1.0                           # denominator guard [R]
    return dpi, vxlow, P.UNLOADED_RADIUS


class TransientModel:
    """Base of the tyre models stepped at a fixed rate; one state per wheel.

    Parameters
    ----------
    params : TireParams or sequence of TireParams
        One parameter set for all wheels, or one per wheel.
    n_wheels : int
        Number of wheels N stepped together (>= 1).
    turn_slip : bool
        Turn slip and spin (parking torque with the transient models, spec §5.3); also on for
        a wheel whose file has USE_MODE = ±25.
    preset : str
        ``'mfeval'`` or ``'pac2002'`` (spec §4 switches of the steady-state law).
    law : TireLaw, optional
        Steady-state law; the Magic Formula by default.

    With the ``[fast]`` extra, all wheels step in one compiled call (``compiled.py``) when
    they share a mode and the structural parameters (``kernels.structure``) and the law is
    the Magic Formula; otherwise (and while a wheel blends two structurally different
    laws) the same ``wheel_step`` runs on Python floats.  A compiled step is loaded when the
    model is built (compiling it the first time on a machine); ``set_params`` never compiles
    a step (a parameter set that would need another one steps on the Python path; a live
    ``scaling.*`` / ``W.mu`` change is data).
    """

    name = 'base'
    road_transition = True   # set_params blends the laws over the relaxation length (T4)
    Const: type = Const       # the per-wheel constants (``_const_values``), floats
    initial: Any = None       # the state of a wheel at rest (a NamedTuple with the field ``tr``)
    update = None             # the model's pure update (``wheel_step``'s ``update``)

    def __init__(self, params, n_wheels: int = 1, turn_slip: bool = False,
                 preset: str = 'mfeval', *, law: TireLaw | None = None) -> None:
        if isinstance(n_wheels, bool) or not isinstance(n_wheels, int) or n_wheels < 1:
            raise ModelInputError(f'n_wheels must be an integer >= 1, got {n_wheels!r}')
        try:
            plist = [params] * n_wheels if hasattr(params, 'FNOMIN') else list(params)
        except TypeError:
            raise ModelInputError('params must be a TireParams or a sequence of them') from None
        if len(plist) != n_wheels:
            raise ModelInputError(f'{len(plist)} parameter sets for {n_wheels} wheels')
        self._n = n_wheels
        self._turn_slip = bool(turn_slip)
        self._preset = preset
        Mode.transient(False, preset)                                   # validates preset
        self.law = law if law is not None else TireLaw()
        self._const = [self._constants(P) for P in plist]
        self._old: list[WheelConst | None] = [None] * n_wheels   # the previous law (blend)
        self._state = [self._initial_state(c) for c in self._const]
        self._fast = None        # compiled.CompiledStep, when all wheels step compiled
        self._replan(build=True)
        self.t = 0.0
        self.n_steps = 0

    # -- public API -------------------------------------------------------------------------
    @property
    def n_wheels(self) -> int:
        """Number of wheels N."""
        return self._n

    @property
    def params(self) -> tuple:
        """Current parameter set of every wheel."""
        return tuple(c.P for c in self._const)

    @property
    def turn_slip(self) -> tuple[bool, ...]:
        """Whether turn slip / spin is active, per wheel."""
        return tuple(c.turn_slip for c in self._const)

    @property
    def compiled(self) -> bool:
        """Whether the wheels step in one compiled call (``compiled.py``)."""
        return self._fast is not None

    @property
    def compiled_step(self):
        """The ``compiled.CompiledStep`` the wheels step in, or None (Python path)."""
        return self._fast

    def states(self) -> list:
        """Return the state of every wheel (NamedTuples like ``initial``; a copy)."""
        return self._fast.states() if self._fast is not None else list(self._state)

    def in_transition(self, i: int) -> bool:
        """Whether wheel ``i`` is blending from its previous law (road transition, T4)."""
        return self.states()[i].tr.on > 0.0

    def step(self, dt: float, wheel: WheelState) -> TireForces:
        """Advance all wheels by ``dt`` [s] with inputs ``wheel`` held, return their forces.

        Parameters
        ----------
        dt : float
            Step [s], > 0 and finite.
        wheel : WheelState
            Inputs of the N wheels ((N,) arrays or floats).

        Returns
        -------
        TireForces
            (N,) arrays, finite for any finite input.
        """
        return TireForces(*np.array(self.step_rows(dt, wheel), dtype=float).T)

    def step_rows(self, dt: float, wheel: WheelState) -> list:
        """``step`` without the arrays: per wheel, a sequence of the ``TireForces`` fields.

        The node's path (no numpy on a few wheels); ``wheel`` may hold lists of floats.
        """
        if not (isinstance(dt, (int, float, np.floating)) and 0.0 < dt < math.inf):
            raise ModelInputError(f'dt must be a finite number > 0 s, got {dt!r}')
        dt = float(dt)
        fast = self._fast
        if fast is not None:
            rows = fast.step(dt, wheel)
        else:
            rows = self._step_python(dt, self._columns(wheel))
        self.t += dt
        self.n_steps += 1
        return rows

    def set_params(self, i: int, params) -> None:
        """Swap the parameters of wheel ``i`` (e.g. live scaling factors); states are kept.

        On the transient models the wheel then rolls from the previous onto the new law over
        its relaxation length (``transition.py``, spec §6 T4); steady state is the new law's.
        """
        if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < self._n:
            raise ModelInputError(f'wheel index must be in 0..{self._n - 1}, got {i!r}')
        if not hasattr(params, 'FNOMIN'):
            raise ModelInputError(f'set_params needs a TireParams, got {type(params).__name__}')
        fast = self._fast
        old, st = self._const[i], fast.state(i) if fast is not None else self._state[i]
        new = self._constants(params)
        if self.road_transition and params is not old.P and params != old.P:
            prev = self._old[i]
            # [R] below: pinned by test_swap_during_a_transition_reset_and_airborne
            if not (prev is not None and st.tr.on > 0.0 and st.tr.ry > 0.5):   # dominant [R]
                prev = old
            self._old[i] = prev
            st = st._replace(tr=START)      # cached law outputs stay valid (weight 1 = old)
        else:
            self._old[i] = None
            st = self._invalidate(st)._replace(tr=NO_BLEND)
        self._const[i] = new
        if fast is not None and fast.update_wheel(i, new, self._old[i], st):
            return                          # same step module (a live scaling.* / W.mu)
        if fast is not None:
            self._state = fast.states()
        self._state[i] = st
        self._replan(build=False)

    def reset(self, mask=None) -> None:
        """Zero the states of the wheels selected by ``mask`` ((N,) bool; None = all)."""
        try:
            sel = [True] * self._n if mask is None else [bool(m) for m in np.broadcast_to(
                np.asarray(mask, dtype=bool), (self._n,))]
        except ValueError:
            raise ModelInputError(f'mask must be broadcastable to ({self._n},)') from None
        states = self.states()
        for i, s in enumerate(sel):
            if s:
                self._old[i] = None
                states[i] = self._initial_state(self._const[i])
        self._state = states
        self._replan(build=False)

    # -- per-wheel machinery ----------------------------------------------------------------
    def _mode(self, P) -> Mode:
        use = int(P.USE_MODE)
        ts = self._turn_slip or abs(use) == 25                          # spec §2.5, §5.3
        return Mode.transient(ts, self._preset).with_use_mode(use)

    def _constants(self, P) -> WheelConst:
        return WheelConst(P, self._mode(P), self.law, self._const_values(P))

    def _const_values(self, P) -> tuple:
        """Return the model's ``Const`` for parameters ``P``."""
        return Const(*base_const(P))

    def _replan(self, build: bool) -> None:
        """Step compiled if every wheel can (``build``: load or compile the kernel now)."""
        self._fast = None
        if kernels.available():
            from pac2002_ros.model.transient import compiled as cstep

            fast = cstep.plan(self, build)
            if fast is not None:
                fast.load_states(self._state)
                self._fast = fast
                return
        for c, o in zip(self._const, self._old, strict=True):   # the Python path's callables
            c.prepare()
            if o is not None:
                o.prepare()

    def _step_python(self, dt: float, cols: list[list[float]]) -> list:
        rows = []
        state, const, olds = self._state, self._const, self._old
        update, s0 = type(self).update, self.initial
        for i, u in enumerate(zip(*cols, strict=True)):
            c = const[i]
            o = olds[i] or c
            try:
                out, state[i] = wheel_step(update, c.law, o.law, c.radius, c.slips, c.P, o.P,
                                           c.M, c.C, dt, *u, state[i], s0)
            except (OverflowError, ZeroDivisionError):    # float overflow of absurd inputs
                # last resort, never reached with physical inputs (as ``failed``) [R]
                # ... [R] pinned by test_nonfinite_and_absurd_inputs
                out, state[i] = failed(u[5], c.R0), self._initial_state(c)
            rows.append(out)
        return rows

    def _columns(self, wheel: WheelState) -> list[list[float]]:
        if not isinstance(wheel, tuple) or len(wheel) != 6:
            raise ModelInputError('wheel must be a WheelState(Vx, Vy, omega, yaw_rate, gamma, Fz)')
        n = self._n
        cols = []
        for name, x in zip(WheelState._fields, wheel, strict=True):
            tx = type(x)
            if tx is list and len(x) == n:
                col = x                                         # the node's path
            elif tx is np.ndarray and x.shape == (n,):
                col = x.tolist()
            elif isinstance(x, np.ndarray):
                if x.size != 1:
                    raise ModelInputError(f'{name} has shape {x.shape}, expected ({n},)')
                col = [x.reshape(()).item()] * n
            elif isinstance(x, (int, float, np.floating, np.integer)) and not isinstance(x, bool):
                col = [float(x)] * n
            else:
                try:
                    col = [float(v) for v in x]
                except (TypeError, ValueError):
                    raise ModelInputError(f'{name} must be numbers, got {x!r}') from None
                if len(col) != n:
                    raise ModelInputError(f'{name} has {len(col)} values for {n} wheels')
            try:
                s = sum(col)
                ok = s - s == 0.0           # False for NaN, Inf (or an overflowing sum)
            except TypeError:
                ok = False
            if not ok:
                col = self._checked(name, col)
            cols.append(col)
        return cols

    @staticmethod
    def _checked(name: str, col: list) -> list[float]:
        """``col`` as floats after the slow element-wise check; ModelInputError if not finite."""
        try:
            out = [float(v) for v in col]
        except (TypeError, ValueError):
            raise ModelInputError(f'{name} must be numbers, got {col!r}') from None
        if not all(map(math.isfinite, out)):
            raise ModelInputError(f'{name} contains NaN or Inf: {out}')
        return out

    # -- subclass interface -----------------------------------------------------------------
    def _initial_state(self, c: WheelConst) -> Any:
        """State of a wheel at rest, undeflected (also after Fz <= 0)."""
        return self.initial

    def _invalidate(self, state: Any) -> Any:
        """``state`` without its cached law outputs (after a parameter swap)."""
        return state
