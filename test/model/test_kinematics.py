"""Kinematics (spec §1.2-§1.3, E2-E8): slip conventions, low-speed guards, spin sign."""

import math

import numpy as np
import pytest

from pac2002_ros.model import backend
from pac2002_ros.model.common import low_speed_alpha
from pac2002_ros.model.kinematics import (
    PSIDOT_SIGN,
    eps_gamma_at_load,
    guarded_speed,
    slips,
    wheel_slips,
)
from pac2002_ros.model.transient import WheelState, make_model
from pac2002_ros.model.turn_slip import eps_gamma

PY = backend.PY
RE = 0.3


def ws(Vx, Vy=0.0, omega=0.0, yaw=0.0, gamma=0.0, eps=0.5, v_low=1.0):
    return wheel_slips(PY, Vx, Vy, omega, yaw, gamma, RE, eps, v_low)


@pytest.mark.parametrize(('Vx', 'rolling', 'kappa'), [
    (20.0, 18.0, -0.1),     # forward braking
    (20.0, 22.0, 0.1),      # forward driving
    (-20.0, -18.0, -0.1),   # reverse braking: kappa < 0 relative to the travel direction
    (-20.0, -22.0, 0.1),    # reverse driving
])
def test_kappa_convention(Vx, rolling, kappa):
    s = ws(Vx, omega=rolling / RE)
    assert s.Vsx == pytest.approx(Vx - rolling)            # E2
    assert s.kappa == pytest.approx(kappa, rel=1e-12)     # E5 with the §1.2 decision


def test_kappa_low_speed_floor_and_continuity():
    # |Vx| floored at v_low; continuous through Vx = 0 from above (sgn+), finite everywhere
    k0 = ws(0.0, omega=1.0 / RE).kappa
    assert k0 == pytest.approx(1.0)                      # -Vsx/VXLOW = Re·Omega/1
    assert ws(1e-9, omega=1.0 / RE).kappa == pytest.approx(k0, rel=1e-8)
    assert ws(0.5, omega=1.0 / RE).kappa == pytest.approx(0.5)
    assert ws(2.0, omega=1.0 / RE).kappa == pytest.approx(-0.5)


@pytest.mark.parametrize(('Vx', 'Vy', 'alpha'), [
    (10.0, 1.0, math.atan(0.1)), (-10.0, 1.0, math.atan(0.1)), (0.0, 1.0, math.pi / 2),
    (0.0, -1.0, -math.pi / 2), (0.0, 0.0, 0.0), (10.0, -10.0, -math.pi / 4)])
def test_slip_angle(Vx, Vy, alpha):
    assert ws(Vx, Vy).alpha == pytest.approx(alpha, abs=1e-15)   # E6: tan = Vsy/|Vx|


def test_low_speed_alpha_reduction():
    # P9: alpha·S/VXLOW for S = |Vx| + |Vsy| < VXLOW, untouched above
    assert low_speed_alpha(PY, 0.5, 0.2, 0.3, 1.0) == pytest.approx(0.25)
    assert low_speed_alpha(PY, 0.5, 2.0, 0.3, 1.0) == 0.5


def test_guarded_speed():
    assert guarded_speed(PY, 0.0, 1.0) == 1.0
    assert guarded_speed(PY, -0.3, 1.0) == -1.0
    assert guarded_speed(PY, -3.0, 1.0) == -3.0


def test_turn_slip_and_spin_formulas():
    # E7/E8 with psidot = PSIDOT_SIGN·yaw_rate (book axes, z down)
    Vx, yaw, om, g, eps = 10.0, 0.2, 30.0, 0.05, 0.6
    s = ws(Vx, omega=om, yaw=yaw, gamma=g, eps=eps)
    psidot = PSIDOT_SIGN * yaw
    assert s.phit == pytest.approx(-psidot / Vx)
    assert s.phi == pytest.approx(-(psidot - (1 - eps) * om * math.sin(g)) / Vx)


def test_spin_is_one_quantity():
    """Camber and yaw rate add up in the spin (the contact patch's angular velocity about the
    road normal is yaw_rate + Omega·sin(gamma) for a wheel inclined about +x_W)."""
    om, g, eps, Vx = 30.0, 0.05, 0.6, 10.0
    camber_only = ws(Vx, omega=om, gamma=g, eps=eps).phi
    yaw_equiv = ws(Vx, omega=om, yaw=(1 - eps) * om * math.sin(g), eps=eps).phi
    assert camber_only == pytest.approx(yaw_equiv, rel=1e-12)
    assert camber_only > 0.0


def test_spin_moment_opposes_yaw(load_tire):
    """The turn-slip moment resists the yaw rotation at speed and at standstill (energy is
    dissipated): Mz(yaw_rate > 0) - Mz(yaw_rate = 0) < 0, Mz about z_W (ISO-W, z up)."""
    P = load_tire('pac2002_235_60R16')
    for Vx in (0.0, 0.5, 10.0):
        m = make_model('steady_state', P, 2, turn_slip=True)
        om = Vx / 0.33
        out = m.step(1e-3, WheelState(Vx, 0.0, om, np.array([0.0, 0.3]), 0.0, P.FNOMIN))
        assert out.Mz[1] - out.Mz[0] < -1.0, Vx


def test_eps_gamma():
    class P:
        LFZO, FNOMIN, PECP1, PECP2 = 1.0, 4000.0, 0.5, 0.2
    assert eps_gamma_at_load(PY, P, 6000.0) == pytest.approx(0.5 * (1 + 0.2 * 0.5))   # E9
    assert eps_gamma_at_load(PY, P, 6000.0) == eps_gamma(PY, P, 0.5)        # one formula: E25


def test_array_version_matches_scalar():
    rng = np.random.default_rng(1)
    Vx, Vy, om, yaw, g = (rng.uniform(-20, 20, 50) for _ in range(5))
    Vx[:5] = 0.0
    arr = slips(Vx, Vy, om, yaw, g * 0.01, RE, 0.5, 1.0)
    for i in range(50):
        s = ws(Vx[i], Vy[i], om[i], yaw[i], g[i] * 0.01)
        for a, b in zip(arr, s, strict=True):
            assert a[i] == pytest.approx(b, rel=1e-14, abs=1e-14)
    assert all(np.all(np.isfinite(f)) for f in arr)

