"""Base of the fixed-step tyre models: wheel state, outputs, book keeping (spec §5, STYLE §3.3).

Like scipy's ``OdeSolver``: :class:`TransientModel` validates (``dt > 0``, shapes, finite
inputs), handles the airborne wheel (Fz <= 0: states reset, forces zero) and keeps the books
(time, step count, per-wheel parameters and modes); a subclass supplies the pure per-wheel
update ``_update(c, state, dt, u, sl) -> (outputs, new_state)`` on plain floats (the node steps
1-8 wheels at 1 kHz; numpy on 4-element arrays costs ~20x more than floats).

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
from pac2002_ros.model import backend
from pac2002_ros.model.common import pressure_increment, rolling_radius
from pac2002_ros.model.kinematics import Slips, eps_gamma_at_load, wheel_slips
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import Forces, compiled, forces_row, forces_solver
from pac2002_ros.model.transient.transition import Transition

Array = npt.NDArray[np.float64]

SIGMA_MIN = 1e-4  # relaxation lengths below this are "no relaxation" [m] (spec §5.1 guards)
# [R] below: pinned by test_absurd_but_finite_inputs
SLIP_MAX = 1e3    # bound of the transient slip states |kappa'|, |tan alpha'| (finite states) [R]

_IDX = {name: i for i, name in enumerate(Forces._fields)}
I_FX, I_FY, I_MZ, I_MX, I_MY = _IDX['Fx'], _IDX['Fy'], _IDX['Mz'], _IDX['Mx'], _IDX['My']
I_KXK, I_KYA, I_MUY, I_A = _IDX['Kxk'], _IDX['Kya'], _IDX['muy'], _IDX['a']
I_SX, I_SY, I_RL, I_T = _IDX['sigmax'], _IDX['sigmay'], _IDX['Rl'], _IDX['t']
I_MZPHI, I_MZPHI_INF = _IDX['Mzphi'], _IDX['Mzphi_inf']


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
    slips; equal to the guarded kinematic slips for ``steady_state``).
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


class TireLaw:
    """The steady-state tyre law evaluated by the transient models: the Magic Formula.

    ``row`` returns the fields of ``steady_state.Forces`` as floats for one wheel; ``radius``
    the effective and free rolling radius (E19-E21).  Tests substitute simpler laws.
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
        if type(self).row is TireLaw.row:
            return forces_solver(P, M)
        return functools.partial(self.row, P, M)

    def radius(self, P, Fz: float, omega: float, dpi: float) -> tuple[float, float]:
        """Effective rolling radius Re and free radius R_omega [m] (E19-E21)."""
        return rolling_radius(backend.PY, P, Fz, omega, dpi)

    def bind_radius(self, P, M: Mode):
        """``radius`` with P bound: ``f(Fz, omega, dpi) -> (Re, R_omega)``.

        The Magic Formula's is E19-E21 compiled for the tyre (specialize.py).
        """
        if type(self).radius is TireLaw.radius:
            fn = compiled(P, M, 'common.rolling_radius')
            if fn is not None:
                return functools.partial(fn, backend.PY, P)
        return functools.partial(self.radius, P)


class WheelConst:
    """Per-wheel constants derived once from the parameters (rebuilt by ``set_params``)."""

    def __init__(self, P, mode: Mode, law: TireLaw) -> None:
        self.P = P
        self.M = mode
        self.row = law.bind(P, mode)            # the law bound to (P, mode): TireLaw.bind
        self.radius = law.bind_radius(P, mode)  # Re, R_omega (E19-E21)
        fn = compiled(P, mode, 'kinematics.wheel_slips')
        self.slips = functools.partial(fn or wheel_slips, backend.PY)   # E2-E8
        self.turn_slip = mode.turn_slip
        self.dpi = pressure_increment(backend.PY, P, P.INFLPRES)        # E14 [B 4.E2b]
        # [R] below: pinned by test_file_without_vxlow_uses_1_m_s
        self.VXLOW = P.VXLOW if P.VXLOW > 0.0 else 1.0                 # denominator guard [R]
        self.R0 = P.UNLOADED_RADIUS
        self.transition: Transition | None = None    # blend from the previous parameters


class TransientModel:
    """Base of the tyre models stepped at a fixed rate; one state tuple per wheel.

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
    """

    name = 'base'
    road_transition = True   # set_params blends the laws over the relaxation length (T4)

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
        self._state = [self._initial_state(c) for c in self._const]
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

    def step_rows(self, dt: float, wheel: WheelState) -> list[tuple[float, ...]]:
        """``step`` without the arrays: per wheel, a tuple of the ``TireForces`` fields.

        The node's path (no numpy on a few wheels); ``wheel`` may hold lists of floats.
        """
        if not (isinstance(dt, (int, float, np.floating)) and 0.0 < dt < math.inf):
            raise ModelInputError(f'dt must be a finite number > 0 s, got {dt!r}')
        dt = float(dt)
        rows = []
        state = self._state
        for i, u in enumerate(zip(*self._columns(wheel), strict=True)):
            out, state[i] = self._wheel_step(i, dt, u)
            rows.append(out)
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
        old = self._const[i]
        new = self._constants(params)
        if self.road_transition and params is not old.P and params != old.P:
            tr = old.transition
            # [R] below: pinned by test_swap_during_a_transition_reset_and_airborne
            prev = tr.old if tr is not None and tr.ry > 0.5 else old    # the dominant law [R]
            prev.transition = None
            new.transition = Transition(prev)
            self._const[i] = new            # cached law outputs stay valid (weight 1 = old)
        else:
            self._const[i] = new
            self._state[i] = self._invalidate(self._state[i])

    def reset(self, mask=None) -> None:
        """Zero the states of the wheels selected by ``mask`` ((N,) bool; None = all)."""
        try:
            sel = [True] * self._n if mask is None else [bool(m) for m in np.broadcast_to(
                np.asarray(mask, dtype=bool), (self._n,))]
        except ValueError:
            raise ModelInputError(f'mask must be broadcastable to ({self._n},)') from None
        for i, s in enumerate(sel):
            if s:
                self._const[i].transition = None
                self._state[i] = self._initial_state(self._const[i])

    # -- per-wheel machinery ----------------------------------------------------------------
    def _constants(self, P) -> WheelConst:
        use = int(P.USE_MODE)
        ts = self._turn_slip or abs(use) == 25                          # spec §2.5, §5.3
        mode = Mode.transient(ts, self._preset).with_use_mode(use)
        return WheelConst(P, mode, self.law)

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

    def _wheel_step(self, i: int, dt: float, u: tuple) -> tuple[tuple, Any]:
        c = self._const[i]
        Vx, Vy, omega, yaw_rate, gamma, Fz = u
        P = c.P
        if Fz <= 0.0:                                                   # airborne (§5.2 reset)
            c.transition = None                                         # lands on the new road
            Re, R_om = c.radius(0.0, omega, c.dpi)
            sl = c.slips(Vx, Vy, omega, yaw_rate, gamma, Re, 0.0, c.VXLOW)
            return ((0.0, 0.0, 0.0, 0.0, 0.0, 0.0, sl.kappa, sl.alpha, sl.phit, 0.0, 0.0, Re,
                     R_om), self._initial_state(c))
        try:
            Re, _ = c.radius(Fz, omega, c.dpi)
            eps_g = eps_gamma_at_load(backend.PY, P, Fz)                # E9
            sl = c.slips(Vx, Vy, omega, yaw_rate, gamma, Re, eps_g, c.VXLOW)
            (Fx, Fy, Mx, My, Mz, kt, at, Rl), state = self._update(c, self._state[i], dt, u, sl)
            ok = math.isfinite(Fx + Fy + Mx + My + Mz + kt + at + Rl + sl.kappa + sl.alpha
                               + sl.phit + Re)
        except (OverflowError, ZeroDivisionError):    # float overflow of absurd inputs
            ok = False
        if not ok:
            # last resort, never reached with physical inputs: drop the state, zero output [R]
            # ... [R] pinned by test_nonfinite_and_absurd_inputs
            c.transition = None
            return ((0.0, 0.0, Fz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, c.R0, c.R0),
                    self._initial_state(c))
        return (Fx, Fy, Fz, Mx, My, Mz, sl.kappa, sl.alpha, sl.phit, kt, at, Re, Rl), state

    def _row(self, c: WheelConst, Fz: float, kappa: float, alpha: float, gamma: float,
             phit: float, Vx: float, omega: float, phi: float | None) -> tuple:
        """Evaluate the law for wheel constants ``c`` (Forces fields), blended in a transition."""
        r = c.row(Fz, kappa, alpha, gamma, phit, Vx, omega, phi)
        tr = c.transition
        if tr is None:
            return r
        return tr.blend(tr.old.row(Fz, kappa, alpha, gamma, phit, Vx, omega, phi), r)

    @staticmethod
    def _advance_transition(c: WheelConst, dt: float, Vx: float, Lx: float, Ly: float) -> None:
        """Relax the transition weights of ``c`` over one step (travel max(|Vx|, VXLOW)·dt)."""
        tr = c.transition
        if tr is not None:
            w = abs(Vx)
            if not tr.advance((w if w > c.VXLOW else c.VXLOW) * dt, Lx, Ly):
                c.transition = None                                     # exactly the new law

    # -- subclass interface -----------------------------------------------------------------
    def _initial_state(self, c: WheelConst) -> Any:
        """State of a wheel at rest, undeflected (also after Fz <= 0)."""
        return None

    def _invalidate(self, state: Any) -> Any:
        """Drop the cached law outputs from ``state`` (after a parameter swap)."""
        return state

    def _update(self, c: WheelConst, state: Any, dt: float, u: tuple,
                sl: Slips) -> tuple[tuple, Any]:
        """Pure update of one wheel: ``((Fx, Fy, Mx, My, Mz, kappa_t, alpha_t, Rl), state)``."""
        raise NotImplementedError

