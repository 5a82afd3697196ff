"""``pac2002 info``: what was read from a .tir file (issue 2); ``--list``: the packaged tires.

Format, FITTYP, the file's [UNITS], dimensions, FNOMIN and R0, validity ranges, scaling
factors that differ from 1, which defaults were used, the reader's warnings, and a small
table of steady-state forces at a few slips (nominal load, the file's LONGVL).
"""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path

import numpy as np

from pac2002_ros import resources
from pac2002_ros.commands import TIR_HELP
from pac2002_ros.model.keys import KEY_BY_NAME, SCALING_NAMES
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import evaluate
from pac2002_ros.model.tir import parse_text
from pac2002_ros.resources import DEFAULT_TIR, resolve_tir

UNIT_KEYS = ('LENGTH', 'FORCE', 'ANGLE', 'MASS', 'TIME', 'PRESSURE')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``info`` options."""
    parser.add_argument('--tir', default='', help=TIR_HELP + '; default: the packaged '
                        f'default tire {DEFAULT_TIR}')
    parser.add_argument('--list', action='store_true',
                        help='list the packaged tires (names usable as --tir / tir_file)')
    parser.add_argument('--no-table', action='store_true', help='omit the force table')


def _file_units(path: str | Path) -> dict[str, str]:
    """Return the [UNITS] entries as written in the file."""
    tf = parse_text(Path(path).read_text(encoding='utf-8', errors='replace'), path)
    return {e.key: str(e.value) for e in tf.in_section('UNITS') if e.key in UNIT_KEYS}


def force_table(params) -> list[str]:
    """Lines of Fx, Fy, Mz at FNOMIN and LONGVL for a few pure slips (mode 111)."""
    lines = [f'{"kappa":>8} {"alpha[deg]":>10} {"Fx[N]":>10} {"Fy[N]":>10} {"Mz[Nm]":>9}']
    kappa = np.array([0.0, 0.02, 0.05, 0.1, -0.1, 0.0, 0.0, 0.0, 0.05])
    alpha = np.radians([0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 4.0, 10.0, 4.0])
    out = evaluate(params, params.FNOMIN, kappa, alpha, 0.0, 0.0, params.LONGVL, mode=111)
    for k, a, fx, fy, m in zip(kappa, alpha, out.Fx, out.Fy, out.Mz, strict=True):
        lines.append(f'{k:8.3f} {math.degrees(a):10.1f} {fx:10.1f} {fy:10.1f} {m:9.2f}')
    return lines


def list_tires() -> int:
    """Print the packaged tires: name, size, FNOMIN, R0, LFZO, FITTYP; mark the default."""
    print(f'packaged tires (in {resources.default_tir_path().parent}):')
    print(f'  {"name":<32} {"FNOMIN[N]":>9} {"R0[m]":>6} {"width[m]":>8} {"LFZO":>5} FITTYP')
    quiet = logging.getLogger('pac2002_ros.model.params')
    level = quiet.level
    quiet.setLevel(logging.ERROR)        # `pac2002 info --tir NAME` shows a file's warnings
    try:
        tires = [(n, read_tir(resources.tir_path(n))) for n in resources.list_tires()]
    finally:
        quiet.setLevel(level)
    for name, p in tires:
        mark = '  (default)' if name == DEFAULT_TIR else ''
        print(f'  {name:<32} {p.FNOMIN:9.0f} {p.UNLOADED_RADIUS:6.3f} {p.WIDTH:8.3f} '
              f'{p.LFZO:5.2f} {p.FITTYP:6d}{mark}')
    print('provenance and licences: TIRES.md in the same folder')
    return 0


def main(args: argparse.Namespace) -> int:
    """Run ``pac2002 info``."""
    if args.list:
        return list_tires()
    path = resolve_tir(args.tir)
    p = read_tir(path)
    units = _file_units(path)
    print(f'file:      {Path(path).resolve()}')
    print(f'format:    {p.PROPERTY_FILE_FORMAT or "?"}  FITTYP {p.FITTYP}  USE_MODE {p.USE_MODE}'
          f'  TYRESIDE {p.TYRESIDE}')
    side = 'RIGHT' if str(p.TYRESIDE).upper() == 'RIGHT' else 'LEFT'   # spec §1.5
    other = 'left' if side == 'RIGHT' else 'right'
    note = ' (UNKNOWN counts as LEFT)' if p.TYRESIDE == 'UNKNOWN' else ''
    print(f'side:      measured {side}{note}; mounted {other} (W.side) it is mirrored, spec §1.5')
    print('units:     ' + (', '.join(f'{k}={v}' for k, v in units.items()) or 'none (SI)')
          + '  -> stored in SI')
    print(f'size:      R0 {p.UNLOADED_RADIUS:.4f} m  width {p.WIDTH:.4f} m  '
          f'rim radius {p.RIM_RADIUS:.4f} m')
    print(f"load:      FNOMIN {p.FNOMIN:.1f} N  LFZO {p.LFZO:g}  (Fz0' = "
          f'{p.LFZO * p.FNOMIN:.1f} N)  Cz {p.VERTICAL_STIFFNESS:.0f} N/m')
    print(f'speed:     LONGVL {p.LONGVL:g} m/s  VXLOW {p.VXLOW:g} m/s')
    print(f'ranges:    Fz [{p.FZMIN:g}, {p.FZMAX:g}] N  kappa [{p.KPUMIN:g}, {p.KPUMAX:g}]  '
          f'alpha [{p.ALPMIN:g}, {p.ALPMAX:g}] rad  gamma [{p.CAMMIN:g}, {p.CAMMAX:g}] rad')
    scaled = [f'{n}={getattr(p, n):g}' for n in SCALING_NAMES if getattr(p, n) != 1.0]
    print('scaling:   ' + (', '.join(scaled) if scaled else 'all 1'))
    print(f'defaults:  {len(p.defaults_used)} keys absent from the file took spec §2.6 '
          'defaults' + (f': {", ".join(p.defaults_used)}' if p.defaults_used else ''))
    bold = [f'{n} = {KEY_BY_NAME[n].default!r}' for n in p.defaults_used
            if KEY_BY_NAME[n].non_neutral]
    if bold:
        print(f'non-neutral defaults: {", ".join(bold)}')
    for w in p.warnings:
        print(f'warning:   {w}')
    if not args.no_table:
        print('\nsteady state at Fz = FNOMIN, Vx = LONGVL, gamma = 0 (mode 111):')
        for line in force_table(p):
            print('  ' + line)
    return 0
