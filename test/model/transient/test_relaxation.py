"""Stretched-string relaxation (spec §5.1, E123-E126): analytic step responses at any dt."""

import math

import numpy as np
import pytest

from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import forces
from pac2002_ros.model.transient import WheelState, make_model

DTS = (1e-4, 1e-3, 5e-3)


def sigmas(P, Fz, gamma=0.0):
    f = forces(P, Fz, 0.0, 0.0, gamma, 0.0, 10.0, 30.0, mode=Mode.transient())
    return float(f.sigmax[0]), float(f.sigmay[0])


@pytest.mark.parametrize('dt', DTS)
@pytest.mark.parametrize('Vx', [20.0, 3.0, -8.0])
def test_lateral_step_response(params, dt, Vx):
    """tan(alpha') / tan(alpha) = 1 - exp(-|Vx|·t/sigma_alpha) after a step of Vsy."""
    Fz, gamma = params.FNOMIN * 0.8, 0.03
    _, sa = sigmas(params, Fz, gamma)
    m = make_model('stretched_string', params)
    Vy = 0.05 * abs(Vx)
    Re = 0.3
    n = round(6 * sa / abs(Vx) / dt) + 1
    for k in range(1, n + 1):
        out = m.step(dt, WheelState(Vx, Vy, Vx / Re, 0.0, gamma, Fz))
        want = 1.0 - math.exp(-abs(Vx) * k * dt / sa)
        got = math.tan(out.alpha_t[0]) / (Vy / abs(Vx))
        assert got == pytest.approx(want, abs=1e-6), k


@pytest.mark.parametrize('dt', DTS)
@pytest.mark.parametrize('Vx', [20.0, -8.0])
def test_longitudinal_step_response(params, dt, Vx):
    """kappa' / kappa = 1 - exp(-|Vx|·t/sigma_kappa) after a step of Vsx (kappa = -Vsx/Vx)."""
    Fz = params.FNOMIN
    sk, _ = sigmas(params, Fz)
    m = make_model('stretched_string', params)
    omega = 0.95 * Vx / 0.31
    kap = None
    n = round(6 * sk / abs(Vx) / dt) + 1
    for k in range(1, n + 1):
        out = m.step(dt, WheelState(Vx, 0.0, omega, 0.0, 0.0, Fz))
        kap = out.kappa[0] if kap is None else kap
        want = 1.0 - math.exp(-abs(Vx) * k * dt / sk)
        assert out.kappa_t[0] / kap == pytest.approx(want, abs=1e-6), k


def test_standstill_is_an_integrator_and_a_spring(load_tire):
    """At Vx = 0, dv1/dt = Vsy (v1 = Vsy·t) and Fy = Kya·v1/sigma_alpha for small deflection."""
    P = load_tire('pac2002_235_60R16')
    Fz = P.FNOMIN
    _, sa = sigmas(P, Fz)
    m = make_model('stretched_string', P)
    Vy, dt = 1e-3, 1e-3
    for k in range(1, 51):
        out = m.step(dt, WheelState(0.0, Vy, 0.0, 0.0, 0.0, Fz))
        assert math.tan(out.alpha_t[0]) == pytest.approx(Vy * k * dt / sa, rel=1e-12)
    Kya = forces(P, Fz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, mode=Mode.transient()).Kya[0]
    v1 = Vy * 50 * dt
    assert out.Fy[0] == pytest.approx(Kya * v1 / sa, rel=1e-3)


def test_no_relaxation_data_means_no_lag(load_tire):
    """PTX1 = PTY1 = 0 (Goodyear G275): sigma < SIGMA_MIN, the slips are the steady model's."""
    P = load_tire('335_65R22_5_G275MSA_60psi')
    assert P.PTX1 == 0.0
    assert P.PTY1 == 0.0
    w = WheelState(15.0, 1.0, 0.9 * 15.0 / 0.48, 0.0, 0.01, P.FNOMIN)
    ss = make_model('stretched_string', P).step(1e-3, w)
    st = make_model('steady_state', P).step(1e-3, w)
    for a, b in zip(ss, st, strict=True):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-9)
    assert abs(ss.Fx[0]) > 1000.0
    assert abs(ss.Fy[0]) > 1000.0


def test_low_speed_damping_option(load_tire):
    """E128 (off by default): below VXLOW a viscous force opposes the slip velocity."""
    P = load_tire('pac2002_235_60R16')
    w = WheelState(0.0, 0.01, 0.0, 0.0, 0.0, P.FNOMIN)
    plain = make_model('stretched_string', P).step(1e-3, w)
    damped = make_model('stretched_string', P, low_speed_damping=True).step(1e-3, w)
    _, sa = sigmas(P, P.FNOMIN)
    Kya = forces(P, P.FNOMIN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, mode=Mode.transient()).Kya[0]
    k_vlow = P.DAMP_VLOW * abs(Kya) / sa                      # w_Vlow = 1 at Vx = 0
    assert damped.Fy[0] - plain.Fy[0] == pytest.approx(-k_vlow * 0.01, rel=1e-9)
    fast = WheelState(5.0, 0.2, 5.0 / 0.33, 0.0, 0.0, P.FNOMIN)
    a = make_model('stretched_string', P).step(1e-3, fast)
    b = make_model('stretched_string', P, low_speed_damping=True).step(1e-3, fast)
    assert np.array_equal(np.array(a), np.array(b))
