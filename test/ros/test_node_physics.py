"""Steady inputs give the model's steady-state forces; frames, signs and the output point."""

import math

import numpy as np
import pytest

VX, VY, GAMMA, FZ = 15.0, 0.9, 0.02, 3800.0


def wrench_of(out):
    return np.array([out.Fx[0], out.Fy[0], out.Fz[0], out.Mx[0], out.My[0], out.Mz[0]])


@pytest.mark.parametrize('model', ['steady_state', 'stretched_string', 'contact_mass'])
def test_steady_input_gives_steady_state_forces(make_tire, wait_until, direct, tire_params,
                                                free_rolling_omega, model):
    P = tire_params
    omega = 1.03 * free_rolling_omega(P, VX, FZ)   # kappa ~ +0.03, driving: all channels != 0
    node, probe = make_tire(wheels=('fl',), transient_model=model, rate_hz=500.0)
    feed = dict(Vx=VX, Vy=VY, omega=omega, yaw_rate=0.0, Fz=FZ, gamma=GAMMA)
    got = np.array(probe.fresh(node, 'fl', n_after=300, **feed))   # 0.6 s later: settled
    # the model called directly, stateless: the reference for every transient model
    ref = wrench_of(direct(P, 'steady_state', 1, 2e-3, VX, VY, omega, 0.0, GAMMA, FZ))
    assert np.all(np.isfinite(got))
    assert got[2] == FZ
    assert ref[0] > 0, 'driving: Fx > 0'
    assert ref[1] < 0, 'positive Vy (alpha > 0): Fy < 0 (ISO-W)'
    scale = np.array([FZ, FZ, FZ, FZ * P.UNLOADED_RADIUS, FZ * P.UNLOADED_RADIUS,
                      FZ * P.UNLOADED_RADIUS])
    tol = 1e-9 if model == 'steady_state' else 2e-3
    assert np.all(np.abs(got - ref) <= tol * scale), f'{model}: {got} vs {ref}'


def test_slip_topic_kinematics(make_tire, wait_until, tire_params):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0,
                            slip_decimation=1)
    probe.fresh(node, 'fl', Vx=VX, Vy=VY, omega=40.0, Fz=FZ)
    probe.clear()   # then more slips than their queue depth (5): all from the new inputs
    assert wait_until(lambda: len(probe.slips['fl']) > 10, 5.0)
    kappa, alpha, phit, kappa_t, alpha_t, Re, Rl = probe.slips['fl'][-1][1]
    assert alpha == pytest.approx(math.atan2(VY, VX), rel=1e-12)   # tan(alpha) = Vy/|Vx| (E6)
    assert kappa == pytest.approx((Re * 40.0 - VX) / VX, rel=1e-12)  # kappa = -Vsx/Vx (E2, E5)
    assert phit == 0.0
    assert alpha_t == alpha
    assert kappa_t == kappa
    assert 0.25 < Rl < tire_params.UNLOADED_RADIUS
    assert 0.25 < Re < tire_params.UNLOADED_RADIUS


def test_output_point_wheel_center(make_tire, wait_until):
    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0,
                            slip_decimation=1)
    feed = dict(Vx=VX, Vy=VY, omega=0.95 * VX / 0.31, Fz=FZ, gamma=GAMMA)
    at_c = probe.fresh(node, 'fl', **feed)
    probe.clear()
    assert wait_until(lambda: len(probe.slips['fl']) > 10, 5.0)
    Rl = probe.slips['fl'][-1][1][6]
    assert probe.set_params(output_point='wheel_center')[0].successful
    at_w = probe.fresh(node, 'fl', **feed)
    Fx, Fy, _Fz, Mx, My, Mz = at_c
    # r x F with r = C - centre = (0, 0, -Rl)
    assert at_w[:3] == at_c[:3]
    assert at_w[3] == pytest.approx(Mx + Rl * Fy, rel=1e-12)
    assert at_w[4] == pytest.approx(My - Rl * Fx, rel=1e-12)
    assert at_w[5] == Mz


def test_deflection_mode(make_tire, wait_until, tire_params):
    from pac2002_ros.model.vertical import VerticalModel

    node, probe = make_tire(wheels=('fl',), transient_model='steady_state', rate_hz=200.0,
                            fl__vertical='deflection')
    rho, omega = 0.012, VX / 0.3
    # the same deflection repeatedly: rate 0
    got = probe.fresh(node, 'fl', n_after=20, Vx=VX, omega=omega, rho=rho)
    ref = VerticalModel(tire_params, 'mfeval').force(rho, 0.0, 0.0, omega, got[0], got[1])
    assert ref > 1000.0
    assert got[2] == pytest.approx(ref, rel=1e-9)
    # a load message does not matter in deflection mode
    got = probe.fresh(node, 'fl', n_after=2, Vx=VX, omega=omega, rho=rho, Fz=10.0)
    assert got[2] == pytest.approx(ref, rel=1e-6)
