"""``pac2002 simulate``: run a TMPT scenario (spec §6) and write its time series as CSV.

Thin layer over :mod:`pac2002_ros.scenarios` (ros2cli style): ``add_arguments`` + ``main``.
"""

from __future__ import annotations

import argparse
import io
import math
import sys

import numpy as np

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.modes import PRESETS
from pac2002_ros.model.transient import MODELS
from pac2002_ros.scenarios import (
    FX,
    FY,
    KAPPA,
    KAPPA_MEAN,
    LMUY,
    MZ,
    OMEGA,
    SCENARIOS,
    SLIP_ANGLE,
    STEER,
    VX,
    ScenarioResult,
    T,
    run,
)

PLOT_HINT = "--plot needs matplotlib: pip install 'pac2002_ros[plot]'"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``pac2002 simulate`` to ``parser``."""
    parser.add_argument('--tir', required=True, help='tyre property file (.tir)')
    parser.add_argument('--scenario', required=True, choices=SCENARIOS,
                        help='TMPT scenario (spec §6): parking T1, spin_up T2, '
                             'slip_sweep_180 T3, mu_step T4, brake_cycle T5')
    parser.add_argument('--model', default='contact_mass', choices=sorted(MODELS),
                        help='tyre model (default: contact_mass)')
    parser.add_argument('--dt', type=float, default=1e-3, help='fixed step [s] (default 0.001)')
    parser.add_argument('--output', '-o', metavar='CSV',
                        help='write the time series here (default: stdout unless --plot)')
    parser.add_argument('--plot', metavar='PNG', help='save the characteristic view (matplotlib)')
    parser.add_argument('--turn-slip', action=argparse.BooleanOptionalAction, default=None,
                        help='turn slip / parking torque (default: on for parking only)')
    parser.add_argument('--preset', default='mfeval', choices=PRESETS,
                        help='steady-state law flavour (spec §4)')


def main(args: argparse.Namespace) -> int:
    """Run the scenario; returns 0 on success, 2 if a plot was asked for without matplotlib.

    Model and file errors propagate as ``Pac2002Error`` (``cli.main`` reports them).
    """
    from pac2002_ros.model.params import read_tir

    if not (math.isfinite(args.dt) and args.dt > 0.0):
        raise ModelInputError(f'--dt must be a finite number > 0 s, got {args.dt!r}')
    params = read_tir(args.tir)
    result = run(args.scenario, params, model=args.model, dt=args.dt, turn_slip=args.turn_slip,
                 preset=args.preset)
    if args.output:
        with open(args.output, 'w', encoding='utf-8', newline='') as fh:
            write_csv(result, fh)
    elif not args.plot:
        write_csv(result, sys.stdout)
    if args.plot:
        try:
            plot(result, args.plot)
        except ImportError:
            print(f'pac2002: error: {PLOT_HINT}', file=sys.stderr)
            return 2
    return 0


def write_csv(result: ScenarioResult, fh: io.TextIOBase) -> None:
    """Write ``result`` as CSV (header = column names, SI units, 12 significant digits)."""
    fh.write(','.join(result.columns) + '\n')
    np.savetxt(fh, result.as_array(), fmt='%.12g', delimiter=',')


def plot(result: ScenarioResult, path: str) -> None:
    """Save the characteristic view of ``result`` to ``path`` (needs matplotlib)."""
    from matplotlib.figure import Figure  # optional dependency, imported lazily

    d, deg = result.data, 180.0 / math.pi
    fig = Figure(figsize=(7.0, 5.0), layout='constrained')
    ax = fig.add_subplot()
    name = result.name
    if name == 'parking':
        ax.plot(d[STEER] * deg, d[MZ])
        ax.set(xlabel='steer angle [deg]', ylabel='Mz [N m]')
    elif name == 'spin_up':
        ax.plot(d[T], d[FX], label='Fx [N]')
        ax.set(xlabel='t [s]', ylabel='Fx [N]')
        ax2 = ax.twinx()
        ax2.plot(d[T], d[VX], 'C1', label='Vx [m/s]')
        ax2.plot(d[T], d[OMEGA], 'C2', label='omega [rad/s]')
        ax2.set_ylabel('Vx [m/s], omega [rad/s]')
        ax2.legend(loc='lower right')
    elif name == 'slip_sweep_180':
        ax.plot(d[SLIP_ANGLE] * deg, d[FY], label='Fy [N]')
        ax.set(xlabel='slip angle of the velocity [deg]', ylabel='Fy [N]')
        ax2 = ax.twinx()
        ax2.plot(d[SLIP_ANGLE] * deg, d[MZ], 'C1', label='Mz [N m]')
        ax2.set_ylabel('Mz [N m]')
    elif name == 'mu_step':
        ax.plot(d[T], d[FY], label='Fy [N]')
        ax.set(xlabel='t [s]', ylabel='Fy [N]')
        ax2 = ax.twinx()
        ax2.plot(d[T], d[LMUY], 'C1', label='LMUY')
        ax2.set_ylabel('LMUY [-]')
    else:  # brake_cycle
        for km in np.unique(d[KAPPA_MEAN]):
            m = d[KAPPA_MEAN] == km
            ax.plot(d[KAPPA][m], d[FX][m], label=f'kappa_m = {km:g}')
        ax.set(xlabel='kappa [-]', ylabel='Fx [N]')
        ax.legend()
    ax.set_title(f'{name}: {result.model}, dt = {result.dt:g} s')
    ax.grid(True)
    fig.savefig(path)
