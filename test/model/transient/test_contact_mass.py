"""Contact-mass model (spec §5.2, E129-E140): standstill modes, reset, parameter swap."""

import math

import numpy as np
import pytest

from pac2002_ros.model.keys import KEY_BY_NAME
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import forces
from pac2002_ros.model.transient import WheelState, make_model
from pac2002_ros.model.transient.base import SIGMA_MIN


def zero_crossing_period(t, y):
    """Mean period from the upward zero crossings of y (linear interpolation)."""
    s = np.signbit(y)
    idx = np.nonzero(s[:-1] & ~s[1:])[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    assert len(tc) >= 4
    return float(np.mean(np.diff(tc[:4])))


@pytest.mark.parametrize('direction', ['longitudinal', 'lateral'])
def test_standstill_natural_frequency(params, direction):
    """Free oscillation of the contact body at standstill.

    With the wheel fixed (Vx = Vy = Omega = 0) the body moves relative to the rim by u (v):
    the carcass spring c and damper k pull it back, and the tread, anchored to the road,
    acts as a spring: at Vx = 0, E134 gives sigma_c·dkappa~/dt = -du/dt, so kappa~ = -u/sigma_c
    and Fsx = Kxk·kappa~ = -(Kxk/sigma_c)·u (laterally |Kya|/sigma_c).  Hence
    m_c·u'' + k·u' + (c + K/sigma_c)·u = 0 with, from the spec §5.2 defaults (none of the
    stiffness keys in these files): c = K/max(sigma - a, 0.5·sigma) (K = Kxk, sigma =
    sigma_kappa; laterally |Kya|, sigma_alpha), m_c = MASS·2a/(2π·R0) (MASS absent: 9.3 kg),
    k = 2·0.5·sqrt(c·m_c), sigma_c = a (no slip: xi = 0).  Damped natural frequency
    omega_d = sqrt(K_tot/m_c - (k/(2·m_c))²); measured from the zero crossings of Fx - Fx_end
    (Fy) within 1 %.
    """
    P = params
    Fz = P.FNOMIN
    f = forces(P, Fz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, mode=Mode.transient())
    a = float(f.a[0])
    if direction == 'longitudinal':
        K, sigma, out_name = float(f.Kxk[0]), float(f.sigmax[0]), 'Fx'
    else:
        K, sigma, out_name = abs(float(f.Kya[0])), float(f.sigmay[0]), 'Fy'
    assert 'MASS' in P.defaults_used
    c = K / max(sigma - a, 0.5 * sigma)
    m = 9.3 * 2 * a / (2 * math.pi * P.UNLOADED_RADIUS)
    k = 2 * 0.5 * math.sqrt(c * m)
    K_tot = c + K / a
    w_d = math.sqrt(K_tot / m - (k / (2 * m)) ** 2)
    period = 2 * math.pi / w_d
    dt = period / 2000
    model = make_model('contact_mass', P)
    Re = float(f.Re[0])
    pulse = 1e-3   # m/s for one step: a small velocity kick keeps the tread linear
    if direction == 'longitudinal':
        kick = WheelState(0.0, 0.0, pulse / Re, 0.0, 0.0, Fz)
    else:
        kick = WheelState(0.0, pulse, 0.0, 0.0, 0.0, Fz)
    still = WheelState(0.0, 0.0, 0.0, 0.0, 0.0, Fz)
    model.step(dt, kick)
    n = int(8 * period / dt)
    y = np.empty(n)
    for i in range(n):
        y[i] = getattr(model.step(dt, still), out_name)[0]
    t = dt * np.arange(n)
    y_end = y[-1]
    measured = zero_crossing_period(t, y - y_end)
    assert measured == pytest.approx(period, rel=0.01)


def test_airborne_resets_and_zeroes(params):
    m = make_model('contact_mass', params, 2, turn_slip=True)
    fresh = make_model('contact_mass', params, 2, turn_slip=True)
    w = WheelState(10.0, 0.5, 28.0, 0.2, 0.01, params.FNOMIN)
    for _ in range(50):
        m.step(1e-3, w)
    air = m.step(1e-3, WheelState(10.0, 0.5, 28.0, 0.2, 0.01, np.array([0.0, -5.0])))
    for name in ('Fx', 'Fy', 'Fz', 'Mx', 'My', 'Mz', 'kappa_t', 'alpha_t'):
        assert np.all(getattr(air, name) == 0.0), name
    assert np.all(np.isfinite(np.array(air)))
    # after landing the wheel behaves like a fresh one
    for _ in range(5):
        a, b = m.step(1e-3, w), fresh.step(1e-3, w)
        assert np.allclose(np.array(a), np.array(b), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize('model', ['stretched_string', 'contact_mass'])
def test_set_params_keeps_states(params, model):
    w = WheelState(15.0, 1.0, 40.0, 0.0, 0.0, params.FNOMIN)
    a = make_model(model, params)
    b = make_model(model, params)
    for _ in range(30):
        a.step(1e-3, w)
        b.step(1e-3, w)
    b.set_params(0, params)                       # same values: no visible change
    assert np.allclose(np.array(a.step(1e-3, w)), np.array(b.step(1e-3, w)), rtol=1e-12)
    import dataclasses
    low = dataclasses.replace(params, LMUY=0.5)
    b.set_params(0, low)
    out = b.step(1e-3, w)
    assert b.params[0].LMUY == 0.5
    assert np.all(np.isfinite(np.array(out)))


def test_reset_mask(params):
    m = make_model('contact_mass', params, 3)
    w = WheelState(10.0, 1.0, 25.0, 0.0, 0.0, params.FNOMIN)
    for _ in range(20):
        m.step(1e-3, w)
    before = m.states()
    assert before[1] != m.initial
    m.reset([True, False, False])
    after = m.states()
    assert after[0] == m.initial
    assert after[1] == before[1]
    assert after[2] == before[2]
    m.reset()
    assert all(s == m.initial for s in m.states())


def test_yaw_body_at_standstill_carries_the_spin_moment(load_tire):
    """Parking, quasi-static: the yaw spring transmits the spin moment, |Mz| <= Mzphi_inf."""
    P = load_tire('pac2002_235_60R16')
    m = make_model('contact_mass', P, turn_slip=True)
    inf = float(forces(P, P.FNOMIN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                       mode=Mode.transient(True)).Mzphi_inf[0])
    for _ in range(2000):                         # 0.2 rad of yaw at 0.1 rad/s
        out = m.step(1e-3, WheelState(0.0, 0.0, 0.0, 0.1, 0.0, P.FNOMIN))
    assert -inf <= out.Mz[0] < -0.5 * inf        # resists the positive yaw, saturates


def test_no_sigma_falls_back_to_default_carcass_stiffness(load_tire):
    """Goodyear G275: no carcass stiffness in the file and PTX1 = PTY1 = 0 (sigma < SIGMA_MIN):
    c_x, c_y are the spec §2.6 defaults of LONGITUDINAL_STIFFNESS, LATERAL_STIFFNESS [R]."""
    P = load_tire('335_65R22_5_G275MSA_60psi')
    assert {'LONGITUDINAL_STIFFNESS', 'LATERAL_STIFFNESS'} <= set(P.defaults_used)
    m = make_model('contact_mass', P)
    f = forces(P, P.FNOMIN, 0.0, 0.0, 0.0, 0.0, 10.0, mode=Mode.transient())
    aux = tuple(float(v[0]) for v in f)              # the Forces fields, as the model keeps them
    assert max(f.sigmax[0], f.sigmay[0]) < SIGMA_MIN
    body = m.body(m._const[0], aux, P.FNOMIN, 0.0, 0.0)
    assert body.cx == KEY_BY_NAME['LONGITUDINAL_STIFFNESS'].default
    assert body.cy == KEY_BY_NAME['LATERAL_STIFFNESS'].default
    for _ in range(50):
        out = m.step(1e-3, WheelState(10.0, 0.5, 30.0, 0.0, 0.0, P.FNOMIN))
    assert np.all(np.isfinite(np.array(out)))
