"""The reconstructed guards [R] of the steady-state law, each pinned by a check that fails
without it (degenerate parameters, zero load, standstill): the values are the documented clamps
or follow from the spec's formulas, never from our own output."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pac2002_ros.model import steady_state
from pac2002_ros.model.extras import q_fz1
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import evaluate, forces
from pac2002_ros.model.transient import WheelState, make_model

ALPHA = np.array([-0.3, -0.05, 0.0, 0.05, 0.3])
TURN = (Mode.from_code(112), Mode.from_code(212), Mode.transient(True),
        Mode.from_code(112, 'pac2002'), Mode.transient(True, 'pac2002'))


def _finite(P, M, phit=0.5, Vx=10.0):
    n = ALPHA.size
    out = evaluate(P, np.full(n, P.FNOMIN), np.linspace(-0.2, 0.2, n), ALPHA, 0.02,
                   np.full(n, phit), np.full(n, Vx), mode=M, _finite=False).as_array()
    return np.isfinite(out).all()


@pytest.mark.parametrize('M', TURN, ids=str)
def test_spin_moment_guard_qdrp1_zero(params, M):
    """QDRP1 = 0: sin(pi/2·CDrphi) = 0 in E68 is floored at TINY (turn_slip.spin_moment)."""
    assert _finite(dataclasses.replace(params, QDRP1=0.0), M)


@pytest.mark.parametrize('M', TURN, ids=str)
@pytest.mark.parametrize('phit', [0.0, 0.5])
def test_camber_reduction_of_one_guard(params, M, phit):
    """eps_gamma = 1 (PECP1 = 1, PECP2 = 0): the (1 - eps_gamma) denominators of E70 and of the
    turn-slip Fy shift are floored at TINY (turn_slip.spin_moment, fy)."""
    assert _finite(dataclasses.replace(params, PECP1=1.0, PECP2=0.0), M, phit)


@pytest.mark.parametrize('M', TURN, ids=str)
def test_turn_slip_fy_shift_guard_at_standstill(params, M):
    """Vx = 0: sgn(Vx) = 0 zeroes the denominator of BHyp (fy.shy_turnslip, pac2002 preset);
    it is floored at TINY, so the shift stays finite (0·inf would be NaN at phi = 0)."""
    assert _finite(params, M, 0.0, 0.0)
    assert _finite(params, M, 0.5, 0.0)


def test_no_load_no_spin_moment(params):
    """Fz = 0: Drphi = 0 (turn_slip.spin_moment), not the floor of Mzphi_inf (E67)."""
    f = forces(params, 0.0, 0.0, 0.0, 0.0, 0.5, 10.0, mode=Mode.transient(True))
    assert f.Mzphi[0] == 0.0
    assert f.Mz[0] == 0.0


def test_frictionless_road_lmuy_zero(params):
    """LMUY = 0 (mz._lmuy_star floors the divisor): finite, and no lateral force at all."""
    P = dataclasses.replace(params, LMUY=0.0)
    for code in (111, 211):
        out = evaluate(P, np.full(ALPHA.size, P.FNOMIN), 0.05, ALPHA, 0.0, 0.0, 10.0, mode=code,
                       _finite=False)
        assert np.isfinite(out.as_array()).all()
        np.testing.assert_allclose(out.Fy, 0.0, atol=1e-9)


def test_transient_mode_clamps_combined_weights(params):
    """Mode.transient clamps Gxa, Gyk >= 0 (fx, fy; modes.clamp_G); the MFeval mode does not.
    RCX1 = RCY1 = 1.6 > 1 lets cos(C·atan(B·x)) of E56/E59 turn negative at large slip, and
    makes Gxa0/Gyk0 pass through 0 (the TINY floor)."""
    P = dataclasses.replace(params, RCX1=1.6, RCY1=1.6)
    kappa, alpha = 0.05, 1.2
    mfe = evaluate(P, P.FNOMIN, kappa, alpha, 0.0, 0.0, 10.0, mode=211)
    tr = forces(P, P.FNOMIN, kappa, alpha, 0.0, 0.0, 10.0, mode=Mode.transient())
    pure = forces(P, P.FNOMIN, kappa, 0.0, 0.0, 0.0, 10.0, mode=Mode.transient())
    assert mfe.Fx[0] * pure.Fx[0] < 0.0                  # MFeval: Gxa < 0 reverses Fx
    assert tr.Fx[0] * pure.Fx[0] >= 0.0                  # transient: clamped to >= 0
    kappa, alpha = 1.0, 0.1                              # Gyk < 0 at large kappa
    mfe = evaluate(P, P.FNOMIN, kappa, alpha, 0.0, 0.0, 10.0, mode=211)
    tr = forces(P, P.FNOMIN, kappa, alpha, 0.0, 0.0, 10.0, mode=Mode.transient())
    pure = forces(P, P.FNOMIN, 0.0, alpha, 0.0, 0.0, 10.0, mode=Mode.transient())
    assert mfe.Fy[0] * pure.Fy[0] < 0.0                  # MFeval: Gyk < 0 reverses Fy
    assert abs(tr.Fy[0]) < 0.05 * abs(pure.Fy[0])        # transient: Gyk = 0, only SVyk left
    grid = np.linspace(-1.5, 1.5, 61)
    for M in (Mode.from_code(211), Mode.transient()):
        f = forces(P, P.FNOMIN, grid, grid, 0.0, 0.0, 10.0, mode=M)
        assert np.isfinite(f.Fx).all()
        assert np.isfinite(f.Fy).all()


def test_transient_mode_offsets_fade_at_standstill(params):
    """Mode.transient: SHx, SVx, SHy, SVy fade below VXLOW with the P5 factor (common.preprocess):
    at Vx = 0 a tyre with zero slip carries no force; above VXLOW the offsets are back."""
    M = Mode.transient()
    still = forces(params, params.FNOMIN, 0.0, 0.0, 0.0, 0.0, 0.0, mode=M)
    assert still.Fx[0] == 0.0
    assert still.Fy[0] == 0.0
    rolling = forces(params, params.FNOMIN, 0.0, 0.0, 0.0, 0.0, 2.0 * params.VXLOW, mode=M)
    assert abs(rolling.Fy[0]) > 1.0


def test_load_deflection_guards(params):
    """extras.q_fz1 / deflection: a negative discriminant gives Q_FZ1 = 0; Q_FZ2 = 0 is the
    linear law rho = Fz/Cz' (E19, E116 with Q_V2 = Q_FCX = Q_FCY = 0); Fz = 0 gives the
    rho floor 1e-6 m and Cz = 0."""
    k = params.VERTICAL_STIFFNESS * params.UNLOADED_RADIUS / params.FNOMIN
    assert q_fz1(dataclasses.replace(params, Q_FZ2=k * k)) == 0.0
    lin = dataclasses.replace(params, Q_FZ2=0.0, Q_V2=0.0, Q_FCX=0.0, Q_FCY=0.0)
    Fz = np.array([0.5, 1.0, 1.5]) * params.FNOMIN
    rho = evaluate(lin, Fz, 0.0, 0.0, mode=211).rho
    dpi = (lin.INFLPRES - lin.NOMPRES) / lin.NOMPRES
    np.testing.assert_allclose(rho, Fz / (lin.VERTICAL_STIFFNESS * (1.0 + lin.PFZ1 * dpi)),
                               rtol=1e-12)
    zero = evaluate(params, 0.0, 0.0, 0.0, mode=211)
    assert zero.rho[0] == 1e-6
    assert zero.Cz[0] == 0.0
    # E116 < 0 (Q_FCX·Fx > FNOMIN): x of E117 <= 0, rho floored at 1e-6 m, Cz finite
    neg = evaluate(dataclasses.replace(params, Q_FCX=2.0), params.FNOMIN, 0.5, 0.0, mode=211,
                   _finite=False)
    assert neg.rho[0] == 1e-6
    assert neg.Cz[0] == pytest.approx(params.FNOMIN / 1e-6)


def test_last_resort_clamp_zeroes_non_finite_values():
    """steady_state._sanitize: the documented clamp maps NaN/Inf to 0, leaves the rest."""
    out = steady_state._sanitize(np.array([[1.0, math.nan, -math.inf, 2.0]]))
    np.testing.assert_array_equal(out, [[1.0, 0.0, 0.0, 2.0]])


def test_instantaneous_kya_falls_back_to_kya(params):
    """E122 between equal consecutive slip angles: the analytic Kya, not MFeval's ±Inf/NaN."""
    for n in (3, steady_state.SMALL_N + 5):
        alpha = np.zeros(n)
        out = evaluate(params, np.full(n, params.FNOMIN), 0.0, alpha, mode=111)
        np.testing.assert_array_equal(out.instKya, out.Kya)


def test_file_without_vxlow_uses_1_m_s(params):
    """transient.base.WheelConst: VXLOW <= 0 in a file: the slip denominators use 1 m/s."""
    P = dataclasses.replace(params, VXLOW=0.0)
    m = make_model('steady_state', P)
    Vx, Re = 0.5, P.UNLOADED_RADIUS
    out = m.step(1e-3, WheelState(Vx, 0.0, 0.0, 0.0, 0.0, P.FNOMIN))
    assert out.kappa[0] == pytest.approx(-Vx / 1.0)                   # -Vsx/max(|Vx|, 1)
    assert Re > 0.0
