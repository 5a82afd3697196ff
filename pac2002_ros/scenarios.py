"""TMPT validation scenarios T1-T5 (seed §4, spec §6) over the transient models.

Pure drivers: each runs one wheel of a model from :data:`pac2002_ros.model.transient.MODELS`
at a fixed step and returns the time series as arrays (:class:`ScenarioResult`); the CLI
(``pac2002 simulate``) writes them to CSV and the tests check the pass criteria of spec §6.

Conventions: SI, ISO-W; each output row is the state at the end of a step, ``t = (k+1)·dt``,
with the inputs held over the step (the yaw rate is the mean over the step, so the steer angle
is integrated exactly).  Load Fz = FNOMIN, camber 0 throughout.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.extras import effective_rolling_radius
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import forces
from pac2002_ros.model.transient import MODELS, TireForces, WheelState, make_model

Array = npt.NDArray[np.float64]

# -- public column names (the CSV contract of `pac2002 simulate`) ------------------------------
T, VX, VY, OMEGA, YAW_RATE, GAMMA, FZ = 't', 'Vx', 'Vy', 'omega', 'yaw_rate', 'gamma', 'Fz'
KAPPA, ALPHA, PHIT, FX, FY, MX, MY, MZ = 'kappa', 'alpha', 'phit', 'Fx', 'Fy', 'Mx', 'My', 'Mz'
KAPPA_T, ALPHA_T = 'kappa_t', 'alpha_t'
STEER, DRIVE_TORQUE, SLIP_ANGLE, LMUY, KAPPA_MEAN = (
    'steer', 'drive_torque', 'slip_angle', 'LMUY', 'kappa_mean')

BASE_COLUMNS = (T, VX, VY, OMEGA, YAW_RATE, GAMMA, FZ, KAPPA, ALPHA, PHIT, FX, FY, MX, MY, MZ,
                KAPPA_T, ALPHA_T)
"""Columns of every scenario, SI: t [s], Vx Vy [m/s], omega yaw_rate [rad/s], gamma [rad],
Fz Fx Fy [N], kappa [-], alpha [rad], phit [1/m], Mx My Mz [N m], kappa_t [-], alpha_t [rad]."""

SCENARIO_COLUMNS = {
    'parking': (STEER,),               # steer angle about the vertical axis through C [rad]
    'spin_up': (DRIVE_TORQUE,),        # drive torque on the wheel [N m]
    'slip_sweep_180': (SLIP_ANGLE,),   # direction of the wheel-centre velocity vs heading [rad]
    'mu_step': (LMUY,),                # friction scale factor in effect [-]
    'brake_cycle': (KAPPA_MEAN,),      # mean slip of the current cycle level [-]
}
SCENARIOS = tuple(SCENARIO_COLUMNS)
TURN_SLIP_DEFAULT = {'parking': True}  # T1 is defined with turn slip (USE_MODE 25 equivalent)
GRAVITY = 9.81  # [m/s²], spin-up rig vehicle mass = Fz/g


class ScenarioResult(NamedTuple):
    """Time series of one scenario run.

    Attributes
    ----------
    name : str
        Scenario name (:data:`SCENARIOS`).
    model : str
        Model name.
    dt : float
        Step [s].
    columns : tuple of str
        Column names in CSV order (BASE_COLUMNS + the scenario's own).
    data : dict
        Column name -> (n_steps,) float array.
    info : dict
        Scenario constants (amplitudes, speeds, step times, ...), SI.
    """

    name: str
    model: str
    dt: float
    columns: tuple[str, ...]
    data: dict[str, Array]
    info: dict[str, float]

    def as_array(self) -> Array:
        """(n_steps, n_columns) matrix in ``columns`` order."""
        return np.column_stack([self.data[c] for c in self.columns])


class _Recorder:
    """Collects one row per step (plain lists, converted once at the end)."""

    def __init__(self, extra: tuple[str, ...]) -> None:
        self.columns = BASE_COLUMNS + extra
        self.rows: list[tuple] = []

    def add(self, t: float, w: WheelState, out: TireForces, *extra: float) -> None:
        self.rows.append((t, w.Vx, w.Vy, w.omega, w.yaw_rate, w.gamma, float(out.Fz[0]),
                          float(out.kappa[0]), float(out.alpha[0]), float(out.phit[0]),
                          float(out.Fx[0]), float(out.Fy[0]), float(out.Mx[0]),
                          float(out.My[0]), float(out.Mz[0]), float(out.kappa_t[0]),
                          float(out.alpha_t[0]), *extra))

    def data(self) -> dict[str, Array]:
        arr = np.array(self.rows, dtype=float).reshape(-1, len(self.columns))
        return {c: arr[:, j].copy() for j, c in enumerate(self.columns)}


def _steps(duration: float, dt: float) -> int:
    return max(1, round(duration / dt))


def _free_rolling_radius(P, Fz: float, Vx: float) -> float:
    Re, _ = effective_rolling_radius(P, Fz, Vx / P.UNLOADED_RADIUS)     # E21
    return float(Re)


def parking(model, P, dt: float, steer_amplitude: float = math.radians(20.0),
            frequency: float = 0.25, cycles: int = 4) -> tuple[_Recorder, dict]:
    """T1: steer sinusoidally about the vertical axis through C at standstill (spec §6)."""
    rec = _Recorder(SCENARIO_COLUMNS['parking'])
    Fz, d0, wf = P.FNOMIN, steer_amplitude, 2.0 * math.pi * frequency
    n = _steps(cycles / frequency, dt)
    delta_old = 0.0
    for k in range(n):
        t = (k + 1) * dt
        delta = d0 * math.sin(wf * t)
        w = WheelState(0.0, 0.0, 0.0, (delta - delta_old) / dt, 0.0, Fz)  # mean yaw rate
        out = model.step(dt, w)
        rec.add(t, w, out, delta)
        delta_old = delta
    info = {'steer_amplitude': d0, 'frequency': frequency, 'cycles': float(cycles)}
    return rec, info


def spin_up(model, P, dt: float, duration: float = 3.0, torque: float | None = None,
            vehicle_mass: float | None = None) -> tuple[_Recorder, dict]:
    """T2: drive-torque step on a wheel (inertia IYY) that carries a vehicle mass from rest.

    Rig (semi-implicit Euler, explicit coupling with the last tyre forces):
    ``IYY·dOmega/dt = T - Rl·Fx + My``, ``m_v·dVx/dt = Fx`` with m_v = Fz/g [R];
    T = 0.5·mux·Fz·R0 (spec §6), mux from the steady-state law at Fz = FNOMIN.

    [R] pinned by test_t2_spin_up.
    """
    rec = _Recorder(SCENARIO_COLUMNS['spin_up'])
    Fz, R0, Iyy = P.FNOMIN, P.UNLOADED_RADIUS, P.IYY
    if torque is None:
        mux = float(forces(P, Fz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, mode=Mode.transient()).mux[0])
        torque = 0.5 * mux * Fz * R0
    m_v = Fz / GRAVITY if vehicle_mass is None else vehicle_mass
    Vx = omega = 0.0
    Fx = My = 0.0
    Rl = R0
    for k in range(_steps(duration, dt)):
        t = (k + 1) * dt
        omega += dt * (torque - Rl * Fx + My) / Iyy
        Vx += dt * Fx / m_v
        w = WheelState(Vx, 0.0, omega, 0.0, 0.0, Fz)
        out = model.step(dt, w)
        Fx, My, Rl = float(out.Fx[0]), float(out.My[0]), float(out.Rl[0])
        rec.add(t, w, out, torque)
    return rec, {'drive_torque': torque, 'vehicle_mass': m_v, 'IYY': Iyy}


def slip_sweep_180(model, P, dt: float, speed: float = 10.0,
                   duration: float = 20.0) -> tuple[_Recorder, dict]:
    """T3: rotate the velocity direction 0 -> 180 deg relative to the wheel, free rolling."""
    rec = _Recorder(SCENARIO_COLUMNS['slip_sweep_180'])
    Fz = P.FNOMIN
    Re = _free_rolling_radius(P, Fz, speed)
    n = _steps(duration, dt)
    for k in range(n):
        t = (k + 1) * dt
        ag = math.pi * t / (n * dt)
        Vx, Vy = speed * math.cos(ag), speed * math.sin(ag)
        w = WheelState(Vx, Vy, Vx / Re, 0.0, 0.0, Fz)                   # Omega follows Vx
        out = model.step(dt, w)
        rec.add(t, w, out, ag)
    return rec, {'speed': speed, 'duration': duration}


def mu_step(model, P, dt: float, slip_angle: float = math.radians(6.0), speed: float = 20.0,
            t_step: float = 0.5, duration: float = 2.0,
            factor: float = 0.5) -> tuple[_Recorder, dict]:
    """T4: constant slip angle, LMUY and LMUX stepped to ``factor`` times their value at t0.

    The step is one ``set_params`` (one new parameter object): the transient models then roll
    from the old onto the new law over their relaxation length (transition.py).
    """
    rec = _Recorder(SCENARIO_COLUMNS['mu_step'])
    Fz = P.FNOMIN
    Re = _free_rolling_radius(P, Fz, speed)
    P_low = dataclasses.replace(P, LMUY=factor * P.LMUY, LMUX=factor * P.LMUX)
    w = WheelState(speed, speed * math.tan(slip_angle), speed / Re, 0.0, 0.0, Fz)
    lmuy = P.LMUY
    for k in range(_steps(duration, dt)):
        t = (k + 1) * dt
        if lmuy == P.LMUY and t > t_step + 0.5 * dt:
            model.set_params(0, P_low)
            lmuy = P_low.LMUY
        out = model.step(dt, w)
        rec.add(t, w, out, lmuy)
    return rec, {'slip_angle': slip_angle, 'speed': speed, 't_step': t_step, 'factor': factor}


def brake_cycle(model, P, dt: float, speed: float = 20.0, amplitude: float = 0.02,
                frequency: float = 8.0, levels: tuple[float, ...] = (-0.02, -0.15),
                duration: float = 1.0) -> tuple[_Recorder, dict]:
    """T5: imposed slip kappa(t) = kappa_m + amplitude·sin(2π f t), one level after the other."""
    rec = _Recorder(SCENARIO_COLUMNS['brake_cycle'])
    Fz = P.FNOMIN
    Re = _free_rolling_radius(P, Fz, speed)
    n = _steps(duration, dt)
    wf = 2.0 * math.pi * frequency
    k_all = 0
    for km in levels:
        for _ in range(n):
            t = (k_all + 1) * dt
            kap = km + amplitude * math.sin(wf * t)
            w = WheelState(speed, 0.0, (1.0 + kap) * speed / Re, 0.0, 0.0, Fz)  # E5
            out = model.step(dt, w)
            rec.add(t, w, out, km)
            k_all += 1
    return rec, {'speed': speed, 'amplitude': amplitude, 'frequency': frequency,
                 'level_duration': n * dt}


_DRIVERS = {'parking': parking, 'spin_up': spin_up, 'slip_sweep_180': slip_sweep_180,
            'mu_step': mu_step, 'brake_cycle': brake_cycle}


def run(name: str, params, model: str = 'contact_mass', dt: float = 1e-3,
        turn_slip: bool | None = None, preset: str = 'mfeval', **options) -> ScenarioResult:
    """Run scenario ``name`` (spec §6 T1-T5) with one wheel of ``model``.

    Parameters
    ----------
    name : str
        One of :data:`SCENARIOS`.
    params : TireParams
        Tyre parameters.
    model : str
        Model name (:data:`MODELS`).
    dt : float
        Fixed step [s], > 0.
    turn_slip : bool, optional
        Turn slip on/off; default: on for ``parking`` (T1), off otherwise.
    preset : str
        'mfeval' or 'pac2002'.
    **options
        Scenario options (e.g. ``duration``, ``speed``); see the driver functions.

    Returns
    -------
    ScenarioResult
        Columns :data:`BASE_COLUMNS` + ``SCENARIO_COLUMNS[name]``.
    """
    if name not in _DRIVERS:
        raise ModelInputError(f'unknown scenario {name!r}; choose one of {list(SCENARIOS)}')
    if model not in MODELS:
        raise ModelInputError(f'unknown model {model!r}; choose one of {sorted(MODELS)}')
    if not (isinstance(dt, (int, float)) and 0.0 < dt < math.inf):
        raise ModelInputError(f'dt must be a finite number > 0 s, got {dt!r}')
    ts = TURN_SLIP_DEFAULT.get(name, False) if turn_slip is None else bool(turn_slip)
    m = make_model(model, params, 1, turn_slip=ts, preset=preset)
    rec, info = _DRIVERS[name](m, params, float(dt), **options)
    info = {**info, 'turn_slip': float(ts)}
    return ScenarioResult(name, model, float(dt), rec.columns, rec.data(), info)
