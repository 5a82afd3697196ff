"""The specialised plain-float kernels equal the formula code they are generated from."""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.model import specialize, steady_state
from pac2002_ros.model.backend import PY
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.params import read_tir

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
TIRES = ('335_65R22_5_G275MSA_60psi', 'HMMWV_Pac02Tire', 'MagicFormula52_Parameters',
         'mf_185_80R14', 'pac2002_235_60R16', 'suv_Pac02Tire')
MODES = [Mode.from_code(c, preset) for c in (111, 121, 211, 112, 222)
         for preset in ('mfeval', 'pac2002')] + [Mode.transient(False), Mode.transient(True),
                                                 Mode.from_code(111).with_use_mode(3)]


def _rows(p, n=40):
    rng = np.random.default_rng(17)
    rows = [(float(rng.uniform(0, 2.5) * p.FNOMIN), float(rng.uniform(-1.5, 1.5)),
             float(rng.uniform(-1.5, 1.5)), float(rng.uniform(-0.3, 0.3)),
             float(rng.uniform(-1, 1)), float(rng.uniform(-40, 40)), p.INFLPRES,
             float(rng.uniform(-150, 150)) if i % 2 else None) for i in range(n)]
    rows += [(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p.INFLPRES, None),
             (p.FNOMIN, -1.0, math.pi / 2, 0.1, 0.5, 0.0, p.INFLPRES, 0.0),
             (p.FNOMIN, 0.1, 0.05, 0.0, 0.0, p.VXLOW, p.INFLPRES, None)]
    return rows


@pytest.mark.parametrize('mode', MODES, ids=lambda m: f'{m.preset}-{m.limits:d}{m.alpha_star:d}'
                         f'{m.turn_slip:d}{m.combined:d}{m.saturate:d}')
@pytest.mark.parametrize('tire', TIRES)
def test_kernel_equals_formula_code(tire, mode):
    logging.disable(logging.WARNING)
    p = read_tir(TIR / f'{tire}.tir')
    kernel = specialize._build(p, mode)
    for row in _rows(p):
        ref = steady_state._solve(PY, p, mode, *row)
        got = kernel(PY, p, mode, *row)
        for j, (r, g) in enumerate(zip(ref, got, strict=True)):
            if math.isfinite(r):
                assert abs(g - r) <= 1e-12 * max(1.0, abs(r)), (tire, row, j, r, g)


def test_warm_up_and_scaling_factors_stay_live():
    logging.disable(logging.WARNING)
    p = read_tir(TIR / 'pac2002_235_60R16.tir')
    M = Mode.transient(False)
    assert specialize.kernel(p, M) is None                  # first use: formula code
    for _ in range(specialize.WARMUP):
        k = specialize.kernel(p, M)
    assert k is not None
    wet = dataclasses.replace(p, LMUY=0.5, LMUX=0.5)
    for _ in range(specialize.WARMUP):
        k2 = specialize.kernel(wet, M)
    assert k2 is k                                         # same structure: no recompilation
    row = (p.FNOMIN, 0.0, 0.2, 0.0, 0.0, 20.0, p.INFLPRES, None)
    dry_fy = k(PY, p, M, *row)[1]
    wet_fy = k(PY, wet, M, *row)[1]
    assert wet_fy == pytest.approx(steady_state._solve(PY, wet, M, *row)[1], rel=1e-12)
    assert abs(wet_fy) < 0.6 * abs(dry_fy)
    other = dataclasses.replace(p, PDY1=0.9 * p.PDY1)
    for _ in range(specialize.WARMUP):
        k3 = specialize.kernel(other, M)
    assert k3 is not k                                     # a coefficient change recompiles


@pytest.mark.parametrize('mode', [Mode.transient(False), Mode.transient(True)],
                         ids=('transient', 'transient-turn-slip'))
@pytest.mark.parametrize('tire', TIRES)
def test_picked_kernel_equals_formula_code(tire, mode):
    # the forces-only kernel (dead computations removed) and forces_solver (bound kernel)
    logging.disable(logging.WARNING)
    p = read_tir(TIR / f'{tire}.tir')
    pick = steady_state._FORCE_IDX
    kernel = specialize._build(p, mode, pick)
    row_fn = steady_state.forces_solver(p, mode)
    for row in _rows(p):
        ref = steady_state._solve(PY, p, mode, *row)
        got = kernel(PY, p, mode, *row)
        assert len(got) == len(pick)
        for j, g in zip(pick, got, strict=True):
            r = ref[j]
            if math.isfinite(r):
                assert abs(g - r) <= 1e-12 * max(1.0, abs(r)), (tire, row, j, r, g)
        Fz, k, a, g_, pt, vx, _p, om = row
        bound = row_fn(Fz, k, a, g_, pt, vx, om)
        assert bound == steady_state.forces_row(p, mode, Fz, k, a, g_, pt, vx, om)


@pytest.mark.parametrize('tire', TIRES)
def test_radius_and_slip_kernels_equal_formula_code(tire):
    # the per-wheel kinematics of the transient models, compiled from the same source
    from pac2002_ros.model.common import rolling_radius
    from pac2002_ros.model.kinematics import wheel_slips

    logging.disable(logging.WARNING)
    p = read_tir(TIR / f'{tire}.tir')
    M = Mode.transient(False)
    radius = specialize._build(p, M, root='common.rolling_radius')
    slips = specialize._build(p, M, root='kinematics.wheel_slips')
    rng = np.random.default_rng(3)
    for _ in range(200):
        Fz, om, dpi = rng.uniform(0, 3 * p.FNOMIN), rng.uniform(-200, 200), rng.uniform(-.3, .3)
        ref, got = rolling_radius(PY, p, Fz, om, dpi), radius(PY, p, Fz, om, dpi)
        assert got == pytest.approx(ref, rel=1e-12, abs=1e-15)
        u = (*rng.uniform(-40, 40, 3), *rng.uniform(-2, 2, 2), ref[0], rng.uniform(0, 1), 1.0)
        assert slips(PY, *u) == pytest.approx(wheel_slips(PY, *u), rel=1e-12, abs=1e-15)
