"""TMPT scenarios T1-T5 (spec §6) with their pass criteria, and `pac2002 simulate`.

Deviations from the letter of spec §6, each measured and explained where it is tested:

* T1 (a) as revised in spec §6: E141-E142 carry the offset left by the start-up transient
  through each turning point multiplied by the saturation factor 1 - (Mz/Mzphi_inf)^2 there,
  so the loop-to-loop change shrinks by (1 - r^2)^2 per cycle, r = max|Mz|/Mzphi_inf (0.06
  for pac2002_235_60R16, 0.04 for suv/mf_185, 0.60 for the HMMWV, whose loop reaches only
  r = 0.48); cycle 2 -> 3 still changes by 2.1 / 1.3 / 1.3 / 1.4 % (pac2002 / HMMWV / suv /
  mf_185), cycle 3 -> 4 by 0.12 / 0.78 / 0.06 / 0.06 %.  (a) is checked from cycle 3 on in
  the 4-cycle set-up of the spec, the decay law itself is tested, and (b) is checked on the
  last cycle of an 8-cycle run (on cycle 4 the HMMWV's remaining start-up memory still makes
  2.07 %).
* T3 (a), (b) as revised in spec §6: a relaxation model lags a sweep.  Near 0° and 180°
  the lag is a time delay of about sigma/V (tested as a delay for the stretched string);
  near 90° E123 relaxes per metre rolled while the wheel rolls little, so the stretched
  string's Mz is point-symmetric within 8 % (|x| <= 30°, 20 s sweep) and the asymmetry
  shrinks as the square root of the sweep rate (6.5 / 3.3 / 1.7 % at 20 / 80 / 320 s,
  pac2002); the asymmetry is shown to be E123's own.  The contact mass meets the 2 % of (b)
  even for |x| <= 75° (checked there), but needs combined-slip weights G >= 0 (see
  ``_gxa_negative``).
* T4 (b): sigma_eff of the contact mass contains sigma_c, which falls with the friction step;
  the bounds use its extremes 0.05·a and a.
* T5 (b): at kappa_m = -0.15 the slope dFx/dkappa is within 0.1-10 % of zero for the shared
  tyres (the peak), so the phase of Fx there is ill defined; the lag is measured on the
  transient slip kappa' (equal to the lag of Fx behind the quasi-static force where F is
  locally linear, checked at the small level).
"""

import csv
import dataclasses
import functools
import itertools
import logging
import math
from pathlib import Path
import sys

import numpy as np
import pytest

from pac2002_ros import cli, scenarios
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import forces
from pac2002_ros.model.transient import make_model

TIR = Path(__file__).resolve().parent / 'data' / 'tir'
TIRES = ('pac2002_235_60R16', 'HMMWV_Pac02Tire')


@functools.cache
def tire(name):
    logging.getLogger('pac2002_ros').setLevel(logging.ERROR)
    return read_tir(TIR / f'{name}.tir')


@functools.cache
def result(name, model, tire_name, **kw):
    return scenarios.run(name, tire(tire_name), model, **kw)


def ss(P, turn_slip=False):
    return functools.partial(forces, P, mode=Mode.transient(turn_slip))


def _gxa_negative(P):
    """True if the law's combined-slip weight Gxa < 0 at large slip angles (RCX1 > 1 without a
    G >= 0 guard): the longitudinal slip stiffness is then negative there, and the contact
    body, a force-feedback model, limit-cycles while sliding sideways (T3)."""
    f = ss(P)(P.FNOMIN, np.array([0.0, 0.02]), math.radians(60.0), 0.0, 0.0, 5.0, None)
    return bool(f.Fx[1] - f.Fx[0] < 0.0)


# -- public contract -----------------------------------------------------------------------
def test_column_names_are_the_public_contract():
    assert scenarios.BASE_COLUMNS == (
        't', 'Vx', 'Vy', 'omega', 'yaw_rate', 'gamma', 'Fz', 'kappa', 'alpha', 'phit', 'Fx',
        'Fy', 'Mx', 'My', 'Mz', 'kappa_t', 'alpha_t')
    assert scenarios.SCENARIO_COLUMNS == {
        'parking': ('steer',), 'spin_up': ('drive_torque',), 'slip_sweep_180': ('slip_angle',),
        'mu_step': ('LMUY',), 'brake_cycle': ('kappa_mean',)}
    assert scenarios.SCENARIOS == ('parking', 'spin_up', 'slip_sweep_180', 'mu_step',
                                   'brake_cycle')


# -- T1 parking --------------------------------------------------------------------------
def _loop_changes(Mz, cycles):
    """max|Mz(cycle k+1) - Mz(cycle k)| / max|Mz|, k = 1 .. cycles - 1."""
    n = len(Mz) // cycles
    return np.array([np.abs(Mz[(k + 1) * n:(k + 2) * n] - Mz[k * n:(k + 1) * n]).max()
                     for k in range(cycles - 1)]) / np.abs(Mz).max()


@pytest.mark.parametrize('tire_name', TIRES)
def test_t1_parking(tire_name):
    """Spec §6 T1 in its own set-up (4 cycles), with (a) as revised: from cycle 3 on."""
    P = tire(tire_name)
    cycles = 4
    r = result('parking', 'contact_mass', tire_name)
    assert r.info['cycles'] == cycles                                 # the spec's set-up
    d = r.data
    Mz, steer = d['Mz'], d['steer']
    n = len(Mz) // cycles
    mx = np.abs(Mz).max()
    last = Mz[-n:]
    change = _loop_changes(Mz, cycles)
    assert np.all(change[2:] < 0.01)                                  # (a) from cycle 3 on
    assert change[1] < 0.03                                           # cycle 2 -> 3: 1-2 %
    inf = ss(P, True)(P.FNOMIN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).Mzphi_inf[0]
    assert mx <= 1.05 * inf                                           # (c)
    q = n // 4
    assert np.abs(Mz[:q] - last[:q]).max() > 0.01 * mx                 # (d) start-up transient
    assert np.all(np.isfinite(r.as_array()))                          # (e)
    assert np.abs(d['Fx']).max() < 0.05 * P.FNOMIN
    assert np.abs(d['Fy']).max() < 0.05 * P.FNOMIN
    # the loop dissipates: the road's moment does negative work on the steering
    assert np.sum(last * np.diff(steer[-n - 1:])) < 0.0


@pytest.mark.parametrize('tire_name', TIRES)
def test_t1_parking_point_symmetry(tire_name):
    """T1 (b) on the periodic loop: the last cycle of an 8-cycle run."""
    cycles = 8
    d = result('parking', 'contact_mass', tire_name, cycles=cycles).data
    Mz, steer = d['Mz'], d['steer']
    n = len(Mz) // cycles
    mx = np.abs(Mz).max()
    last, h = Mz[-n:], n // 2
    assert _loop_changes(Mz, cycles)[-1] < 0.01                      # periodic by now
    assert np.abs(last[:h] + last[h:2 * h]).max() < 0.02 * mx          # (b) point symmetry
    assert np.allclose(steer[-n:][:h], -steer[-n:][h:2 * h], atol=1e-12)


@pytest.mark.parametrize('model', ['contact_mass', 'stretched_string'])
@pytest.mark.parametrize('tire_name', TIRES)
def test_t1_parking_loop_memory_is_that_of_e142(tire_name, model):
    """Why T1 (a) holds only from a tyre-dependent cycle on: at standstill E141 integrates
    the steer angle and E142 saturates it only while loading, with the factor
    g = 1 - (Mzphi/Mzphi_inf)^2.  An offset of the loop (the start-up transient) is carried
    through each turning point multiplied by g there: the loop-to-loop change shrinks by
    (1 - r^2)^2 per cycle, r = max|Mz|/Mzphi_inf of the periodic loop (0.06 for pac2002, r =
    0.87; 0.60 for the HMMWV, whose loop reaches only r = 0.48 at 20 deg of steer)."""
    P = tire(tire_name)
    cycles = 8
    Mz = result('parking', model, tire_name, cycles=cycles).data['Mz']
    n = len(Mz) // cycles
    change = _loop_changes(Mz, cycles)
    inf = ss(P, True)(P.FNOMIN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).Mzphi_inf[0]
    r = np.abs(Mz[-n:]).max() / inf
    use = change[1:] > 1e-7                                          # above round-off
    ratio = change[2:][use[1:]] / change[1:-1][use[1:]]
    assert ratio.size >= 2
    np.testing.assert_allclose(ratio, (1.0 - r * r) ** 2, rtol=0.08)


@pytest.mark.parametrize('model', ['stretched_string', 'steady_state'])
def test_t1_parking_other_models_bounded(model):
    r = result('parking', model, 'pac2002_235_60R16')
    P = tire('pac2002_235_60R16')
    inf = ss(P, True)(P.FNOMIN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).Mzphi_inf[0]
    assert np.all(np.isfinite(r.as_array()))
    assert np.abs(r.data['Mz']).max() <= 1.05 * inf


# -- T2 spin-up --------------------------------------------------------------------------
@pytest.mark.parametrize('tire_name', TIRES)
def test_t2_spin_up(tire_name):
    P = tire(tire_name)
    r = result('spin_up', 'contact_mass', tire_name)
    d = r.data
    assert np.all(np.isfinite(r.as_array()))                          # (a)
    Fx = d['Fx']
    e = Fx - Fx[-1]
    # (b) log decrement > 0: the maxima and the minima of Fx - Fx_final each shrink (with a
    # slow, non-oscillating approach superposed, a mixed +/- sequence need not be monotone)
    for sign in (1.0, -1.0):
        y = sign * e
        inner = (y[1:-1] >= y[:-2]) & (y[1:-1] > y[2:]) & (y[1:-1] > 1e-3 * abs(Fx[-1]))
        peaks = y[1:-1][inner]
        assert len(peaks) >= 2
        assert np.all(np.diff(peaks) < 0.0), peaks
    i = -1
    kappa = d['kappa'][i]
    want = ss(P)(P.FNOMIN, kappa, 0.0, 0.0, 0.0, d['Vx'][i], d['omega'][i]).Fx[0]
    assert Fx[i] == pytest.approx(want, rel=0.01)                     # (c)
    assert d['Vx'][0] < 1e-3
    assert d['Vx'][i] > 5.0


# -- T3 slip angle 0 -> 180 deg ---------------------------------------------------------
def _t3_checks(r, x_max_deg=75.0, mz=True):
    d = r.data
    Fy, Mz, ag = d['Fy'], d['Mz'], d['slip_angle']
    x = np.radians(np.linspace(0.0, x_max_deg, 801))
    lo = lambda y: np.interp(math.pi / 2 - x, ag, y)       # noqa: E731
    hi = lambda y: np.interp(math.pi / 2 + x, ag, y)       # noqa: E731
    mFy, mMz = np.abs(Fy).max(), np.abs(Mz).max()
    assert np.abs(lo(Fy) - hi(Fy)).max() <= 0.02 * mFy                 # (a)
    assert abs(np.interp(math.pi / 2, ag, Mz)) <= 0.02 * mMz           # (b) Mz(90°) ~ 0
    if mz:
        assert np.abs(lo(Mz) + hi(Mz)).max() <= 0.02 * mMz             # (b) point symmetry
    assert np.all(np.isfinite(r.as_array()))                          # (c)
    assert np.abs(np.diff(Fy)).max() <= 0.05 * mFy
    assert d['Vx'][0] > 0.0 > d['Vx'][-1]


@pytest.mark.parametrize('tire_name', TIRES)
@pytest.mark.parametrize('model', ['stretched_string', 'steady_state'])
def test_t3_slip_sweep(model, tire_name):
    _t3_checks(result('slip_sweep_180', model, tire_name), mz=model == 'steady_state')


def _t3_asymmetry(r, x_max_deg=30.0):
    """(Fy, Mz) asymmetry about 90° for |x| <= x_max_deg, and |Mz(90°)|, / max|F|, max|Mz|."""
    d = r.data
    Fy, Mz, ag = d['Fy'], d['Mz'], d['slip_angle']
    x = np.radians(np.linspace(0.0, x_max_deg, 301))
    lo = lambda y: np.interp(math.pi / 2 - x, ag, y)       # noqa: E731
    hi = lambda y: np.interp(math.pi / 2 + x, ag, y)       # noqa: E731
    mFy, mMz = np.abs(Fy).max(), np.abs(Mz).max()
    return (np.abs(lo(Fy) - hi(Fy)).max() / mFy, np.abs(lo(Mz) + hi(Mz)).max() / mMz,
            abs(np.interp(math.pi / 2, ag, Mz)) / mMz)


T3_STEPS = 20000      # steps per sweep: dt = duration/T3_STEPS (1 ms at the spec's 20 s)


@pytest.mark.parametrize('tire_name', TIRES)
def test_t3_slip_sweep_stretched_string_revised(tire_name):
    """Spec §6 T3 (a), (b) as revised for the stretched string: for |x| <= 30° Fy is symmetric
    within 2 %, Mz(90°) ~ 0 and Mz point-symmetric within 8 % at the 20 s sweep (measured:
    6.5 % pac2002, 6.9 % HMMWV)."""
    r = result('slip_sweep_180', 'stretched_string', tire_name)
    assert r.info['duration'] == 20.0                                 # the spec's sweep
    assert r.dt * T3_STEPS == pytest.approx(20.0)
    fy, mz, mz90 = _t3_asymmetry(r)
    assert fy <= 0.02                                                 # (a)
    assert mz90 <= 0.02                                               # (b) Mz(90°) ~ 0
    assert mz <= 0.08                                                 # (b) revised
    assert mz > 0.04                        # the lag of E123 is real (not a vanished effect)


@pytest.mark.parametrize('tire_name', TIRES)
def test_t3_stretched_string_asymmetry_square_root_law(tire_name):
    """Spec §6 T3 (b): the stretched string's Mz asymmetry near 90° scales with the square root
    of the sweep rate.  Near 90° |Vx| ~ V·|x| and E123 relaxes over sigma_alpha/|Vx|, so the lag
    matters where x² ~ sigma·(dalpha_g/dt)/V: a boundary layer of width ~ (sweep rate)^0.5.
    Sweeps of 20, 80 and 320 s with the same number of steps (the asymmetry is
    dt-independent: 6.48 % at 1 ms, 6.46 % at 4 ms for pac2002)."""
    durations = (20.0, 80.0, 320.0)
    asym = [_t3_asymmetry(result('slip_sweep_180', 'stretched_string', tire_name,
                                 **({} if T == 20.0 else dict(duration=T, dt=T / T3_STEPS))))[1]
            for T in durations]
    slope = np.polyfit(np.log(durations), np.log(asym), 1)[0]
    assert slope == pytest.approx(-0.5, abs=0.05)                     # asym ~ (1/T)^0.5
    for a, b in itertools.pairwise(asym):
        assert b / a == pytest.approx(0.5, abs=0.05)                  # x4 slower: half


def _delay(d, lo_deg, hi_deg):
    """Time delay [s] of alpha_t behind the kinematic alpha, rising (near 0°) and falling (near
    180°) side, for kinematic slip angles in [lo_deg, hi_deg] (median over the window)."""
    t, ak, at, ag = d['t'], d['alpha'], d['alpha_t'], d['slip_angle']
    lo, hi = math.radians(lo_deg), math.radians(hi_deg)
    rise, fall = ag < math.pi / 2, ag > math.pi / 2
    m = rise & (ag >= lo) & (ag <= hi)
    t_rise = np.median(t[m] - np.interp(at[m], ak[rise], t[rise]))
    m = fall & (ag >= math.pi - hi) & (ag <= math.pi - lo)
    t_fall = np.median(t[m] - np.interp(at[m], ak[fall][::-1], t[fall][::-1]))
    return t_rise, t_fall


@pytest.mark.parametrize('tire_name', TIRES)
def test_t3_stretched_string_lag_near_0_and_180_is_a_time_delay(tire_name):
    """Spec §6 T3 (b), outside the window: near 0° and 180° the stretched string shows the
    plain relaxation lag of E123, a time delay of sigma_alpha/V whatever the sweep rate
    (measured 0.95-1.05 of sigma_alpha/V for both tyres, both ends, 20 and 80 s)."""
    P = tire(tire_name)
    for T in (20.0, 80.0):
        r = result('slip_sweep_180', 'stretched_string', tire_name,
                   **({} if T == 20.0 else dict(duration=T, dt=T / T3_STEPS)))
        V = r.info['speed']
        sa = ss(P)(P.FNOMIN, 0.0, 0.0, 0.0, 0.0, V, None).sigmay[0]     # E121
        for tau in _delay(r.data, 2.0, 20.0):
            assert tau == pytest.approx(sa / V, rel=0.1), (T, tau, sa / V)


@pytest.mark.parametrize('tire_name', TIRES)
def test_t3_stretched_string_asymmetry_is_that_of_e123(tire_name):
    """The stretched string's Mz asymmetry in T3 is E123-E127's, not the discretisation's or
    the sign handling's: an independent, tight integration of E123 (sigma_alpha at FNOMIN,
    |Vx| through the sign change) gives the same alpha' and, through the law, the same Mz."""
    solve_ivp = pytest.importorskip('scipy.integrate').solve_ivp
    P = tire(tire_name)
    r = result('slip_sweep_180', 'stretched_string', tire_name)
    d = r.data
    V, T = r.info['speed'], r.info['duration']
    sa = ss(P)(P.FNOMIN, 0.0, 0.0, 0.0, 0.0, V, None).sigmay[0]

    def rhs(t, y):                                                    # E123 [S 38]
        ag = math.pi * t / T
        return [V * math.sin(ag) - abs(V * math.cos(ag)) * y[0] / sa]

    sol = solve_ivp(rhs, (0.0, T), [0.0], t_eval=d['t'], method='LSODA', rtol=1e-10,
                    atol=1e-12)
    alpha_t = np.arctan(sol.y[0] / sa)                                # E126 [S 41]
    assert np.abs(alpha_t - d['alpha_t']).max() < math.radians(0.02)
    Mz = ss(P)(P.FNOMIN, d['kappa_t'], alpha_t, 0.0, 0.0, d['Vx'], d['omega']).Mz  # E127
    mMz = np.abs(d['Mz']).max()
    assert np.abs(Mz - d['Mz']).max() < 0.005 * mMz
    x = np.radians(np.linspace(0.0, 75.0, 801))
    ag = d['slip_angle']

    def asym(y):
        return np.abs(np.interp(math.pi / 2 - x, ag, y) + np.interp(math.pi / 2 + x, ag, y))

    assert asym(Mz).max() > 0.04 * mMz                                # genuinely asymmetric
    assert asym(d['Mz']).max() == pytest.approx(asym(Mz).max(), rel=0.02)


@pytest.mark.parametrize('tire_name', TIRES)
def test_t3_slip_sweep_contact_mass(tire_name):
    P = tire(tire_name)
    if _gxa_negative(P):
        pytest.xfail('law has Gxa < 0 at large alpha (RCX1 > 1): negative longitudinal slip '
                     'stiffness, the contact body limit-cycles; needs G >= 0 in Mode.transient')
    _t3_checks(result('slip_sweep_180', 'contact_mass', tire_name))


# -- T4 step of mu -----------------------------------------------------------------------
def _t4(r, P):
    d, info = r.data, r.info
    t, Fy = d['t'], d['Fy']
    i0 = int(np.searchsorted(t, info['t_step']))
    low = dataclasses.replace(P, LMUY=0.5 * P.LMUY, LMUX=0.5 * P.LMUX)
    want = ss(low)(P.FNOMIN, d['kappa'][-1], d['alpha'][-1], 0.0, 0.0, d['Vx'][-1],
                   d['omega'][-1]).Fy[0]
    F0 = Fy[i0 - 1]
    frac = (Fy[i0:] - F0) / (Fy[-1] - F0)
    j = int(np.argmax(frac >= 0.9))
    travel = t[i0 + j] - info['t_step']
    return want, Fy, frac, travel * info['speed'], d


@pytest.mark.parametrize('tire_name', TIRES)
@pytest.mark.parametrize('model', ['contact_mass', 'stretched_string', 'steady_state'])
def test_t4_mu_step_final_value(model, tire_name):
    P = tire(tire_name)
    r = result('mu_step', model, tire_name)
    want, Fy, _frac, _travel, d = _t4(r, P)
    f0 = ss(P)(P.FNOMIN, 0.0, d['alpha'][0], 0.0, 0.0, d['Vx'][0], d['omega'][0])
    Dy = f0.muy[0] * P.FNOMIN
    assert abs(Fy[0] if model == 'steady_state' else Fy[int(0.4 / r.dt)]) >= 0.6 * Dy
    assert Fy[-1] == pytest.approx(want, rel=0.005)                   # (a)
    assert np.all(np.isfinite(r.as_array()))
    assert np.all(r.data['LMUY'][-10:] == 0.5 * P.LMUY)


@pytest.mark.parametrize('tire_name', TIRES)
def test_t4_mu_step_contact_mass_is_not_a_jump(tire_name):
    P = tire(tire_name)
    r = result('mu_step', 'contact_mass', tire_name)
    _want, _Fy, frac, travel, d = _t4(r, P)
    f = ss(P)(P.FNOMIN, 0.0, d['alpha'][0], 0.0, 0.0, d['Vx'][0], d['omega'][0])
    a, sa = f.a[0], f.sigmay[0]
    sigma_eff = sa                # sigma_c + |Kya|/c_y = a + (sa - a) at small slip (§5.2)
    assert frac[0] < 0.5                                              # no jump in one step
    assert travel <= 5.0 * sigma_eff                                  # (b) upper bound
    assert a < sa


def _sigma_eff(P, model, d):
    """(lower, upper) estimate of spec §6 T4's sigma_eff at the test's operating point.

    Stretched string: sigma_alpha.  Contact mass: sigma_c + |Kya|/c_y with the contact-body
    c_y of spec §5.2 and sigma_c = a·(1 - theta·xi) somewhere in [0.05·a, a] (it falls with
    the friction step), so the bounds take its extremes."""
    f = ss(P)(P.FNOMIN, 0.0, d['alpha'][0], 0.0, 0.0, d['Vx'][0], d['omega'][0])
    sa, a = f.sigmay[0], f.a[0]
    if model == 'stretched_string':
        return sa, sa
    m = make_model('contact_mass', P)
    aux = tuple(float(v[0]) for v in f)          # the Forces fields, as the model keeps them
    cy = m.body(m._const[0], aux, P.FNOMIN, 0.0, math.tan(d['alpha'][0])).cy
    carcass = abs(f.Kya[0]) / cy
    return 0.05 * a + carcass, a + carcass


@pytest.mark.parametrize('tire_name', TIRES)
@pytest.mark.parametrize('model', ['contact_mass', 'stretched_string'])
def test_t4_mu_step_progressive_spec(model, tire_name):
    """Spec §6 T4 (b), (c): the patch rolls onto the new surface; the law seen by the model
    relaxes over its relaxation length (transition.py), so Fy changes progressively."""
    P = tire(tire_name)
    r = result('mu_step', model, tire_name)
    _want, _Fy, frac, travel, d = _t4(r, P)
    lo, hi = _sigma_eff(P, model, d)
    assert frac[0] < 0.1                                              # (b) not a jump
    assert 0.5 * hi <= travel <= 5.0 * lo                             # (b) progressive
    assert frac.max() <= 1.05                                         # (c) overshoot
    assert frac.min() >= -0.05                                        # no undershoot either


# -- T5 dynamic brake cycle ---------------------------------------------------------------
def _phase(t, y, f):
    w = 2 * math.pi * f
    A = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return math.atan2(c[1], c[0]), math.hypot(c[0], c[1])


def _lag(a, b):
    return (a - b + math.pi) % (2 * math.pi) - math.pi


def _t5(r, P):
    d, info = r.data, r.info
    f = info['frequency']
    out = {}
    for km in np.unique(d['kappa_mean']):
        m = d['kappa_mean'] == km
        t = d['t'][m]
        sel = t > t[0] + 0.5                      # steady cycles only
        t = t[sel]
        ph_k, _ = _phase(t, d['kappa'][m][sel], f)
        ph_kt, _ = _phase(t, d['kappa_t'][m][sel], f)
        Fss = ss(P)(P.FNOMIN, d['kappa'][m][sel], 0.0, 0.0, 0.0, d['Vx'][m][sel],
                    d['omega'][m][sel]).Fx
        ph_ss, amp_ss = _phase(t, Fss, f)
        ph_F, _ = _phase(t, d['Fx'][m][sel], f)
        # loop stability: the last two cycles coincide
        n = round(1.0 / f / r.dt)
        Fx = d['Fx'][m]
        loop = np.abs(Fx[-n:] - Fx[-2 * n:-n]).max() / (np.ptp(Fx[-n:]) + 1.0)
        out[float(km)] = dict(lag_kt=_lag(ph_k, ph_kt), lag_F=_lag(ph_ss, ph_F), loop=loop,
                              amp_ss=amp_ss)
    return out


@pytest.mark.parametrize('tire_name', TIRES)
def test_t5_brake_cycle_contact_mass(tire_name):
    P = tire(tire_name)
    r = result('brake_cycle', 'contact_mass', tire_name)
    res = _t5(r, P)
    small, large = res[-0.02], res[-0.15]
    assert small['loop'] < 0.01
    assert large['loop'] < 0.01
    assert large['lag_kt'] < 0.5 * small['lag_kt']                    # (b) less lag at large slip
    assert small['lag_F'] == pytest.approx(small['lag_kt'], abs=math.radians(3.0))
    assert np.all(np.isfinite(r.as_array()))                          # (c)


@pytest.mark.parametrize('tire_name', TIRES)
def test_t5_brake_cycle_stretched_string(tire_name):
    """Fz-only sigma_kappa: the same lag at both levels, atan(w·sigma_kappa/V) - w·dt/2 (the
    imposed slip is sampled at the end of each zero-order-hold step)."""
    P = tire(tire_name)
    r = result('brake_cycle', 'stretched_string', tire_name)
    res = _t5(r, P)
    w = 2 * math.pi * r.info['frequency']
    sk = ss(P)(P.FNOMIN, 0.0, 0.0, 0.0, 0.0, 20.0, 60.0).sigmax[0]
    want = math.atan(w * sk / r.info['speed']) - w * r.dt / 2
    for lev in res.values():
        assert lev['loop'] < 0.01
        assert lev['lag_kt'] == pytest.approx(want, abs=math.radians(0.3))
    assert res[-0.02]['lag_F'] == pytest.approx(want, abs=math.radians(1.0))


# -- the command ---------------------------------------------------------------------------
def _run_cli(tmp_path, *extra):
    out = tmp_path / 'out.csv'
    rc = cli.main(['simulate', '--tir', str(TIR / 'pac2002_235_60R16.tir'), '--scenario',
                   'mu_step', '--model', 'stretched_string', '--dt', '0.002', '--output',
                   str(out), *extra])
    return rc, out


def test_cli_writes_csv(tmp_path):
    rc, out = _run_cli(tmp_path)
    assert rc == 0
    with open(out, newline='') as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == (*scenarios.BASE_COLUMNS, 'LMUY')
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (1000, len(rows[0]))
    assert np.all(np.isfinite(data))
    assert data[-1, 0] == pytest.approx(2.0)


def test_cli_plot(tmp_path):
    pytest.importorskip('matplotlib')
    png = tmp_path / 'view.png'
    rc, _ = _run_cli(tmp_path, '--plot', str(png))
    assert rc == 0
    assert png.stat().st_size > 1000


def test_cli_plot_without_matplotlib(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, 'matplotlib', None)
    monkeypatch.setitem(sys.modules, 'matplotlib.figure', None)
    rc, out = _run_cli(tmp_path, '--plot', str(tmp_path / 'x.png'))
    assert rc == 2
    assert "pip install 'pac2002_ros[plot]'" in capsys.readouterr().err
    assert out.exists()                                   # the CSV is still written


def test_cli_errors(tmp_path, capsys):
    rc = cli.main(['simulate', '--tir', str(tmp_path / 'missing.tir'), '--scenario', 'parking'])
    assert rc == 2
    rc = cli.main(['simulate', '--tir', str(TIR / 'pac2002_235_60R16.tir'), '--scenario',
                   'parking', '--dt', '-1'])
    assert rc == 2
    assert 'dt' in capsys.readouterr().err


@pytest.mark.parametrize('name', scenarios.SCENARIOS)
def test_every_scenario_runs_with_every_model_quickly(name):
    P = tire('HMMWV_Pac02Tire')
    short = {'parking': dict(cycles=1, frequency=2.0), 'spin_up': dict(duration=0.2),
             'slip_sweep_180': dict(duration=0.5), 'mu_step': dict(duration=0.3, t_step=0.1),
             'brake_cycle': dict(duration=0.1)}[name]
    for model in ('steady_state', 'stretched_string', 'contact_mass'):
        r = scenarios.run(name, P, model, dt=5e-3, **short)
        assert r.columns == scenarios.BASE_COLUMNS + scenarios.SCENARIO_COLUMNS[name]
        assert np.all(np.isfinite(r.as_array()))
