"""Stability at dt = 5 ms, finite outputs under any finite input sequence (issue 3)."""

import logging
import math
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.transient import MODELS, WheelState, make_model

logging.getLogger('pac2002_ros').setLevel(logging.ERROR)
SPEEDS = np.array([0.0, 1.0, 20.0, 60.0])
TIR = Path(__file__).resolve().parents[2] / 'data' / 'tir'
FUZZ_TIRE = read_tir(TIR / 'pac2002_235_60R16.tir')


@pytest.mark.parametrize('model', sorted(MODELS))
def test_dt_5ms_60s_bounded_and_settled(params, model):
    """4 wheels at 0, 1, 20, 60 m/s; braking 5 %, slip angle 4°, camber, yaw rate, turn slip.

    The standstill wheel spins at 0.5 rad/s forever: its tread slides and winds up towards
    the state bound, so it is only required to stay bounded.  Every output stays finite and
    physically bounded (|Fx|, |Fy| <= 2.5·Fz, moments <= 2.5·Fz·R0), and the wheels at speed
    are settled over the last 5 s (no limit cycle): peak-to-peak < 1e-3·Fz.
    """
    P = params
    Fz = P.FNOMIN
    Re = 0.97 * P.UNLOADED_RADIUS
    omega = np.where(SPEEDS > 0.0, 0.95 * SPEEDS / Re, 0.5)
    w = WheelState(SPEEDS, np.where(SPEEDS > 0.0, SPEEDS * math.tan(math.radians(4.0)), 0.0),
                   omega, np.full(4, 0.05), np.full(4, 0.02), np.full(4, Fz))
    m = make_model(model, P, 4, turn_slip=True)
    dt, n = 5e-3, 12000
    hist = np.empty((n, 5, 4))
    for i in range(n):
        out = m.step(dt, w)
        hist[i] = (out.Fx, out.Fy, out.Mz, out.Mx, out.My)
    assert np.all(np.isfinite(hist))
    assert np.abs(hist[:, :2]).max() <= 2.5 * Fz
    assert np.abs(hist[:, 2:]).max() <= 2.5 * Fz * P.UNLOADED_RADIUS
    tail = hist[-1000:, :, 1:]
    ptp = tail.max(axis=0) - tail.min(axis=0)
    assert ptp.max() < 1e-3 * Fz, ptp


finite = st.floats(allow_nan=False, allow_infinity=False)


def _value(lo, hi, specials=(0.0,)):
    return st.one_of(st.floats(lo, hi), st.sampled_from(specials))


step_inputs = st.tuples(
    _value(-70.0, 70.0, (0.0, 1e-300, -1e-12)),        # Vx
    _value(-30.0, 30.0),                               # Vy
    _value(-400.0, 400.0),                             # omega
    _value(-5.0, 5.0),                                 # yaw rate
    _value(-0.5, 0.5),                                 # gamma
    _value(-2000.0, 40000.0, (0.0, -1.0, 1e-9)),       # Fz
    st.floats(1e-5, 0.05),                             # dt
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seq=st.lists(st.tuples(step_inputs, step_inputs), min_size=1, max_size=25),
       model=st.sampled_from(sorted(MODELS)), turn_slip=st.booleans())
def test_fuzzed_sequences_stay_finite(seq, model, turn_slip):
    P = FUZZ_TIRE
    m = make_model(model, P, 2, turn_slip=turn_slip)
    for a, b in seq:
        dt = a[6]
        cols = [np.array([a[j], b[j]]) for j in range(6)]
        out = m.step(dt, WheelState(*cols))
        assert np.all(np.isfinite(np.array(out)))
        assert np.all(out.Fz >= 0.0)


@pytest.mark.parametrize('model', sorted(MODELS))
def test_absurd_but_finite_inputs(load_tire, model):
    P = load_tire('HMMWV_Pac02Tire')
    m = make_model(model, P, 3, turn_slip=True)
    big = np.array([1e12, -1e300, 1e-300])
    for w in (WheelState(big, big, big, big, np.array([1e3, -1e3, 0.0]), np.abs(big)),
              WheelState(0.0, 0.0, 0.0, 0.0, 0.0, 1e300),
              WheelState(-1e5, 1e5, 1e7, -1e6, 3.0, P.FNOMIN)):
        for _ in range(3):
            out = m.step(1e-3, w)
            assert np.all(np.isfinite(np.array(out)))
        out = m.step(1e-3, WheelState(10.0, 0.0, 30.0, 0.0, 0.0, P.FNOMIN))
        assert np.all(np.isfinite(np.array(out)))


@pytest.mark.parametrize('bad', [0.0, -1e-3, math.nan, math.inf, '1e-3', None])
def test_dt_must_be_positive_finite(load_tire, bad):
    m = make_model('steady_state', load_tire('HMMWV_Pac02Tire'))
    with pytest.raises(ModelInputError):
        m.step(bad, WheelState(1.0, 0.0, 3.0, 0.0, 0.0, 1000.0))


def test_non_finite_inputs_are_rejected(load_tire):
    m = make_model('contact_mass', load_tire('HMMWV_Pac02Tire'), 2)
    with pytest.raises(ModelInputError, match='Vy'):
        m.step(1e-3, WheelState(1.0, np.array([0.0, math.nan]), 3.0, 0.0, 0.0, 1000.0))
