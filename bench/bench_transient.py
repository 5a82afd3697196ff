"""Transient benchmark: one ``step`` of 4 wheels per model, as ratios (issues 3, 9).

Every model with and without turn slip, at a realistic operating point (four wheels at
different speeds and slips), after a warm-up; also the steady-state law alone per wheel
(``forces_solver``) and the model's own bookkeeping (a frozen law, on the Python path).
``rows`` is ``step_rows`` (the node's path), ``step()`` adds the TireForces arrays.  Also
the vertical load from deflection of 4 hub wheels (``TireWheels.set_loads``, the MuJoCo car's
path).
Times are printed in scalar Magic Formula blocks (the unit: the least disturbed of three
timings before the run, so a noisy moment can only raise the counts; printed again after),
``y = D·sin(C·atan(B·x − E·(B·x − atan(B·x))))`` on Python floats, timed in the same run
(issue 9 target: contact mass + turn slip, 4 wheels <= 60 blocks), for the ``python`` and
the ``compiled`` (numba) backend.
The machine may be shared: compare ratios, not microseconds.  Not collected by pytest.
Run: ``python bench/bench_transient.py [--tir FILE] [--steps N]``.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
import sys
import time

import numpy as np

from pac2002_ros.model import kernels
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import forces_row, forces_solver
from pac2002_ros.model.transient import MODELS, TireLaw, WheelState, make_model
from pac2002_ros.resources import default_tir_path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_steady import scalar_block_s

TARGET_CM_TS_BLOCKS = 60.0


def wheel_inputs(params) -> WheelState:
    """Four wheels: cornering, braking, driving, creeping."""
    Vx = np.array([20.0, 15.0, 30.0, 0.5])
    return WheelState(Vx, np.array([1.0, -0.5, 0.3, 0.05]), Vx * np.array([1.0, 0.9, 1.05, 1.0])
                      / (0.97 * params.UNLOADED_RADIUS), np.array([0.1, -0.05, 0.0, 0.3]),
                      np.array([0.02, -0.01, 0.0, 0.0]), np.full(4, params.FNOMIN))


BLOCK = 20   # steps timed together (the clock call would be ~2 % of a compiled step)


def median_step_us(model, wheel: WheelState, steps: int, rows: bool = False) -> float:
    """Median over blocks of BLOCK consecutive steps: wall time of one step [us].

    ``rows``: ``model.step_rows`` (the node's path: per-wheel rows), else ``model.step``
    (TireForces of arrays: the rows plus ~3 us of array assembly).
    """
    fn = model.step_rows if rows else model.step
    for _ in range(200):
        fn(1e-3, wheel)
    n = max(steps // BLOCK, 5)
    times = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        for _ in range(BLOCK):
            fn(1e-3, wheel)
        times[i] = (time.perf_counter() - t0) / BLOCK
    return float(np.median(times)) * 1e6


class _FrozenLaw(TireLaw):
    """A law returning one precomputed row: isolates the model's own cost."""

    def __init__(self, row: tuple) -> None:
        self._row = row

    def row(self, *args) -> tuple:
        return self._row


def set_loads_us(params, calls: int) -> float:
    """Median time [us] of one ``TireWheels.set_loads`` of 4 hub wheels (Fz from deflection).

    Compiled: one call of the step module's ``loads``; Python: ``VerticalModel.force`` per
    wheel (the same ``vertical.vertical_load``).
    """
    from pac2002_ros.wheels import TireWheels

    w = TireWheels.for_hub([params] * 4, ['left', 'right', 'left', 'right'], 'contact_mass')
    for i, rho in enumerate((0.010, 0.012, 0.008, 0.011)):
        w.inputs.rho[i], w.inputs.rho_dot[i], w.inputs.omega[i] = rho, 0.05, 60.0
    stepping = [True] * 4
    times = []
    for _ in range(max(calls // BLOCK, 5)):
        t0 = time.perf_counter()
        for _ in range(BLOCK):
            w.set_loads(stepping)
        times.append((time.perf_counter() - t0) / BLOCK)
    return float(np.median(times)) * 1e6


def main() -> None:
    """Run the benchmark and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--tir', default=str(default_tir_path()))
    parser.add_argument('--steps', type=int, default=2000)
    args = parser.parse_args()
    logging.disable(logging.WARNING)
    params = read_tir(args.tir)
    wheel = wheel_inputs(params)
    backends = ['python', 'compiled'] if kernels._numba() is not None else ['python']
    units = [scalar_block_s() for _ in range(3)]
    blk = min(units)
    print(f'tyre: {args.tir}; 4 wheels; {args.steps} steps, median over blocks of {BLOCK}; '
          f'scalar MF block '
          f'{blk * 1e9:.0f} ns (the unit below; a shared machine adds noise)')
    M = Mode.transient(True)
    for name in backends:
        kernels.set_enabled(name == 'compiled')
        row = forces_row(params, M, params.FNOMIN, -0.05, 0.05, 0.0, 0.01, 20.0, 60.0, 0.01)
        solve = forces_solver(params, M)
        for _ in range(200):
            solve(params.FNOMIN, -0.05, 0.05, 0.0, 0.01, 20.0, 60.0, 0.01)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            solve(params.FNOMIN, -0.05, 0.05, 0.0, 0.01, 20.0, 60.0, 0.01)
        law = (time.perf_counter() - t0) / args.steps
        print(f'[{name}] steady-state law per wheel (forces_solver, turn slip): '
              f'{law * 1e6:6.1f} us = {law / blk:5.1f} blocks')
        print(f'[{name}] {"model":18s} {"turn slip":>9s} {"rows [us]":>10s} {"blocks":>7s} '
              f'{"step() [us]":>11s} {"own [us]":>9s}')
        for mname in MODELS:
            for ts in (False, True):
                model = make_model(mname, params, 4, turn_slip=ts)
                rows = median_step_us(model, wheel, args.steps, rows=True)
                full = median_step_us(model, wheel, args.steps)
                own = median_step_us(make_model(mname, params, 4, turn_slip=ts,
                                                law=_FrozenLaw(row)), wheel, args.steps,
                                     rows=True)
                note = (f'  (target <= {TARGET_CM_TS_BLOCKS:g} blocks)'
                        if mname == 'contact_mass' and ts else '')
                print(f'[{name}] {mname:18s} {"on" if ts else "off":>9s} {rows:10.1f} '
                      f'{rows * 1e-6 / blk:7.1f} {full:11.1f} {own:9.1f}{note}')
        loads = set_loads_us(params, args.steps)
        print(f'[{name}] vertical load from deflection, 4 hub wheels (TireWheels.set_loads): '
              f'{loads:6.2f} us = {loads * 1e-6 / blk:5.1f} blocks')
    kernels.set_enabled(None)
    units += [scalar_block_s() for _ in range(3)]
    print(f'unit after the run: {min(units[3:]) * 1e9:.0f} ns (before {min(units[:3]) * 1e9:.0f})')


if __name__ == '__main__':
    main()
