"""Transient benchmark: median time of one ``step`` for 4 wheels per model (issue 3).

Every model with and without turn slip, at a realistic operating point (four wheels at
different speeds and slips), after a warm-up; also the share of the steady-state law
(``forces_row``) and of the model's own bookkeeping.  Target: contact mass with turn slip,
4 wheels <= 100 us per step.  Not collected by pytest.
Run: ``python bench/bench_transient.py [--tir FILE] [--steps N]``.
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np

from pac2002_ros.model.modes import Mode
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import forces_row
from pac2002_ros.model.transient import MODELS, TireLaw, WheelState, make_model
from pac2002_ros.resources import default_tir_path


def wheel_inputs(params) -> WheelState:
    """Four wheels: cornering, braking, driving, creeping."""
    Vx = np.array([20.0, 15.0, 30.0, 0.5])
    return WheelState(Vx, np.array([1.0, -0.5, 0.3, 0.05]), Vx * np.array([1.0, 0.9, 1.05, 1.0])
                      / (0.97 * params.UNLOADED_RADIUS), np.array([0.1, -0.05, 0.0, 0.3]),
                      np.array([0.02, -0.01, 0.0, 0.0]), np.full(4, params.FNOMIN))


def median_step_us(model, wheel: WheelState, steps: int) -> float:
    """Median wall time of one ``model.step`` [us]."""
    for _ in range(200):
        model.step(1e-3, wheel)
    times = np.empty(steps)
    for i in range(steps):
        t0 = time.perf_counter()
        model.step(1e-3, wheel)
        times[i] = time.perf_counter() - t0
    return float(np.median(times)) * 1e6


class _FrozenLaw(TireLaw):
    """A law returning one precomputed row: isolates the model's own cost."""

    def __init__(self, row: tuple) -> None:
        self._row = row

    def row(self, *args) -> tuple:
        return self._row


def main() -> None:
    """Run the benchmark and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--tir', default=str(default_tir_path()))
    parser.add_argument('--steps', type=int, default=2000)
    args = parser.parse_args()
    logging.disable(logging.WARNING)
    params = read_tir(args.tir)
    wheel = wheel_inputs(params)
    print(f'tyre: {args.tir}; 4 wheels; median of {args.steps} steps')
    for _ in range(10):     # warm up: the per-tyre kernel is compiled after a few calls
        row = forces_row(params, Mode.transient(True), params.FNOMIN, -0.05, 0.05, 0.0, 0.01,
                         20.0, 60.0, 0.01)
    t0 = time.perf_counter()
    for _ in range(args.steps):
        forces_row(params, Mode.transient(True), params.FNOMIN, -0.05, 0.05, 0.0, 0.01, 20.0,
                   60.0, 0.01)
    law_us = (time.perf_counter() - t0) / args.steps * 1e6
    print(f'steady-state law (forces_row, turn slip): {law_us:7.1f} us per wheel')
    print(f'{"model":18s} {"turn slip":>9s} {"step [us]":>10s} {"own [us]":>9s}')
    for name in MODELS:
        for ts in (False, True):
            full = median_step_us(make_model(name, params, 4, turn_slip=ts), wheel, args.steps)
            own = median_step_us(make_model(name, params, 4, turn_slip=ts,
                                            law=_FrozenLaw(row)), wheel, args.steps)
            print(f'{name:18s} {"on" if ts else "off":>9s} {full:10.1f} {own:9.1f}')


if __name__ == '__main__':
    main()
