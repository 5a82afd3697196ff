"""Constant inputs converge to the steady-state forces (spec §5.1/§5.2 "steady-state check").

The reference is the steady-state law called directly, ``forces()`` in ``Mode.transient``, at
the kinematic slips kappa = -Vsx/Vx, tan(alpha) = Vy/|Vx| (E5, E6), and with turn slip at the
spin phi of E8 for both phit and phi (E144; psidot = -yaw_rate, see kinematics.py):
phi = (yaw_rate + (1 - eps_gamma)·Omega·sin(gamma))/Vx, eps_gamma = PECP1·(1 + PECP2·dfz).
Tolerance 1e-6 relative to the magnitude, floored at 1e-6·Fz [N] and 1e-6·Fz·R0 [N m].
"""

import math

import pytest

from pac2002_ros.model.extras import effective_rolling_radius
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import forces
from pac2002_ros.model.transient import WheelState, make_model

# (Vx, Vy, rolling speed Re·Omega as a factor of Vx, yaw_rate, gamma)
CASES = {
    'braking-cornering': (20.0, 1.5, 0.95, 0.0, 0.02),
    'driving': (8.0, -0.3, 1.04, 0.0, -0.03),
    'reverse-braking': (-10.0, 0.5, 0.9, 0.0, 0.0),
    'slow': (1.5, 0.1, 0.97, 0.0, 0.0),
    'turning': (15.0, 0.0, 1.0, 0.4, 0.0),      # yaw rate without sliding (no Coriolis term)
}


def reference(P, Fz, Vx, Vy, omega, yaw, gamma, Re, turn_slip):
    kappa = -(Vx - Re * omega) / Vx
    alpha = math.atan(Vy / abs(Vx))
    M = Mode.transient(turn_slip)
    if turn_slip:
        Fz0p = P.LFZO * P.FNOMIN
        eps = P.PECP1 * (1.0 + P.PECP2 * (Fz - Fz0p) / Fz0p)
        phi = (yaw + (1.0 - eps) * omega * math.sin(gamma)) / Vx
        return forces(P, Fz, kappa, alpha, gamma, phi, Vx, omega, phi=phi, mode=M)
    return forces(P, Fz, kappa, alpha, gamma, 0.0, Vx, omega, mode=M)


COMBOS = [pytest.param(case, ts, id=f'{case}-{"turnslip" if ts else "plain"}')
          for case in sorted(CASES) for ts in (False, True) if ts or case != 'turning']


@pytest.mark.parametrize(('case', 'turn_slip'), COMBOS)
@pytest.mark.parametrize('model', ['stretched_string', 'contact_mass', 'steady_state'])
def test_converges_to_steady_state(params, model, case, turn_slip):
    Vx, Vy, roll, yaw, gamma = CASES[case]
    P = params
    Fz = 0.9 * P.FNOMIN
    omega0 = Vx / P.UNLOADED_RADIUS
    Re = float(effective_rolling_radius(P, Fz, omega0)[0])
    omega = roll * Vx / Re
    Re = float(effective_rolling_radius(P, Fz, omega)[0])
    m = make_model(model, P, 1, turn_slip=turn_slip)
    w = WheelState(Vx, Vy, omega, yaw, gamma, Fz)
    dt = 5e-3                                   # the fixed point does not depend on dt
    n = int(20.0 / abs(Vx) / dt) + 100          # 20 m of travel: > 20 relaxation lengths
    for _ in range(n):
        out = m.step(dt, w)
    ref = reference(P, Fz, Vx, Vy, omega, yaw, gamma, Re, turn_slip)
    for name, floor in (('Fx', Fz), ('Fy', Fz), ('Mz', Fz * P.UNLOADED_RADIUS),
                        ('Mx', Fz * P.UNLOADED_RADIUS), ('My', Fz * P.UNLOADED_RADIUS)):
        got, want = float(getattr(out, name)[0]), float(getattr(ref, name)[0])
        assert abs(got - want) <= 1e-6 * max(abs(want), floor), (name, got, want)
    assert out.kappa_t[0] == pytest.approx(-(Vx - Re * omega) / Vx, rel=1e-6, abs=1e-9)
