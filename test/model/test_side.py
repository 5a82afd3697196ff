"""Mounting side (spec §1.5): a LEFT tyre mounted right is the mirror image of the left tyre.

The reference is independent of side.py: the spec's odd-coefficient list (flipping those
coefficients is the same tyre mirrored, verified term by term in the spec) and the
steady-state ``evaluate(side=...)``.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.model.params import read_tir
from pac2002_ros.model.side import MirroredModel, mirror_flags
from pac2002_ros.model.transient import WheelState, make_model

TIR = Path(__file__).resolve().parents[1] / 'data' / 'tir'
TIRES = sorted(p.name for p in TIR.glob('*.tir'))
ODD = ('RHX1', 'PHY1', 'PHY2', 'PVY1', 'PVY2', 'PEY3', 'RBY3', 'RVY1', 'RVY2', 'QSX1',
       'QBZ4', 'QDZ3', 'QDZ6', 'QDZ7', 'QEZ4', 'QHZ1', 'QHZ2', 'SSZ1')   # spec §1.5 [C]


def _inputs(P, n=1):
    Fz = P.FNOMIN
    Vx = 15.0
    return WheelState(Vx=[Vx] * n, Vy=[0.6] * n, omega=[1.02 * Vx / P.UNLOADED_RADIUS] * n,
                      yaw_rate=[0.05] * n, gamma=[0.03] * n, Fz=[Fz] * n)


@pytest.mark.parametrize('model', ['steady_state', 'contact_mass'])
@pytest.mark.parametrize('tire', TIRES)
def test_mirrored_equals_flipped_odd_coefficients(tire, model):
    P = read_tir(TIR / tire)
    flipped = dataclasses.replace(P, **{k: -getattr(P, k) for k in ODD})
    mirrored = MirroredModel(make_model(model, [P]), [True])
    reference = make_model(model, [flipped])
    u = _inputs(P)
    for _ in range(30):
        a = np.array(mirrored.step_rows(1e-3, u)[0][:6])
        b = np.array(reference.step_rows(1e-3, u)[0][:6])
    scale = P.FNOMIN * np.array([1, 1, 1, P.UNLOADED_RADIUS, P.UNLOADED_RADIUS,
                                 P.UNLOADED_RADIUS])
    assert np.all(np.abs(a - b) <= 1e-9 * scale), (a, b)
    # and it is not the unmirrored tyre (the odd terms matter for these tyres)
    plain = np.array(make_model(model, [P]).step_rows(1e-3, u)[0][:6])
    assert np.max(np.abs(plain - a) / scale) > 1e-6


@pytest.mark.parametrize('tire', TIRES)
def test_left_tyre_mounted_right_is_the_mirror_at_mirrored_inputs(tire):
    # E10-E11 stated directly: right(u) = S_out · left(S_in · u)
    P = read_tir(TIR / tire)
    assert mirror_flags([P], ['right']) == (P.USE_MODE >= 0,)
    assert mirror_flags([P], ['left']) == (P.USE_MODE < 0,)
    right = MirroredModel(make_model('steady_state', [P]), [True])
    left = make_model('steady_state', [P])
    u = _inputs(P)
    um = u._replace(Vy=[-u.Vy[0]], yaw_rate=[-u.yaw_rate[0]], gamma=[-u.gamma[0]])
    r = right.step_rows(1e-3, u)[0]
    lm = left.step_rows(1e-3, um)[0]
    Fx, Fy, Fz, Mx, My, Mz = lm[:6]
    assert r[:6] == pytest.approx((Fx, -Fy, Fz, -Mx, My, -Mz), rel=1e-12, abs=1e-9)
    assert r[6] == pytest.approx(lm[6])          # kappa unchanged
    assert r[7] == pytest.approx(-lm[7])         # alpha of the right wheel = -alpha mirrored


def test_side_flags_follow_tyreside():
    P = read_tir(TIR / 'pac2002_235_60R16.tir')
    R = dataclasses.replace(P, TYRESIDE='RIGHT')
    U = dataclasses.replace(P, TYRESIDE='UNKNOWN')
    assert mirror_flags([P, P, P], ['', 'left', 'right']) == (False, False, True)
    assert mirror_flags([R, R, R], ['', 'left', 'right']) == (False, True, False)
    assert mirror_flags([U, U], ['left', 'right']) == (False, True)   # UNKNOWN = LEFT [C]


def test_only_flagged_wheels_mirror_and_step_matches_step_rows():
    P = read_tir(TIR / 'pac2002_235_60R16.tir')
    m = MirroredModel(make_model('steady_state', [P, P], n_wheels=2), [False, True])
    u = _inputs(P, 2)
    rows = m.step_rows(1e-3, u)
    plain = make_model('steady_state', [P]).step_rows(1e-3, _inputs(P))[0]
    assert rows[0] == plain
    out = m.step(1e-3, u)
    assert out.Fy[1] == pytest.approx(rows[1][1])
    assert u.Vy == [0.6, 0.6]                     # the caller's inputs are not modified


def test_info_shows_the_side(capsys):
    from pac2002_ros.cli import main

    assert main(['info', '--tir', str(TIR / 'HMMWV_Pac02Tire.tir'), '--no-table']) == 0
    assert 'side:      measured LEFT; mounted right (W.side) it is mirrored' in \
        capsys.readouterr().out
