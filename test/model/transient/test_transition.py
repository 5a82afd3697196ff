"""Road-condition transition after a live parameter swap (transition.py, spec §6 T4)."""

import dataclasses
import math

import numpy as np
import pytest

from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import forces
from pac2002_ros.model.transient import WheelState, make_model
from pac2002_ros.model.transient.transition import R_END

ALPHA, V, DT = math.radians(6.0), 20.0, 1e-3


def _settle(model, w, n=1500):
    for _ in range(n):
        out = model.step(DT, w)
    return out


def _wheel(P, alpha=ALPHA):
    return WheelState(V, V * math.tan(alpha), V / (0.97 * P.UNLOADED_RADIUS), 0.0, 0.0, P.FNOMIN)


def test_stretched_string_blend_is_the_exponential_in_travel(params):
    """At settled slips the lateral force goes from the old to the new law as
    F_new + (F_old - F_new)·exp(-s/sigma_alpha), s = V·t: the analytic first-order lag."""
    low = dataclasses.replace(params, LMUY=0.5 * params.LMUY, LMUX=0.5 * params.LMUX)
    m = make_model('stretched_string', params)
    w = _wheel(params)
    before = _settle(m, w)
    m.set_params(0, low)
    kt, at = float(before.kappa_t[0]), float(before.alpha_t[0])
    mode = Mode.transient()
    old = forces(params, params.FNOMIN, kt, at, 0.0, 0.0, V, w.omega, mode=mode)
    new = forces(low, params.FNOMIN, kt, at, 0.0, 0.0, V, w.omega, mode=mode)
    sa = float(old.sigmay[0])
    for k in range(1, 200):
        out = m.step(DT, w)
        r = math.exp(-V * k * DT / sa)
        want = new.Fy[0] + r * (old.Fy[0] - new.Fy[0])
        assert out.Fy[0] == pytest.approx(want, rel=1e-9, abs=1e-6)


@pytest.mark.parametrize('model', ['stretched_string', 'contact_mass'])
def test_transition_ends_exactly_on_the_new_law(params, model):
    low = dataclasses.replace(params, LMUY=0.5 * params.LMUY, LMUX=0.5 * params.LMUX)
    w = _wheel(params)
    a = make_model(model, params)
    _settle(a, w)
    a.set_params(0, low)
    assert a.in_transition(0)
    out = _settle(a, w, 2000)                              # 40 m >> 14 sigma
    assert not a.in_transition(0)                          # over: one law evaluation again
    assert a.params[0] is low
    fresh = make_model(model, low)
    ref = _settle(fresh, w, 2000)
    assert out.Fy[0] == pytest.approx(ref.Fy[0], rel=1e-6)
    ss = forces(low, low.FNOMIN, float(out.kappa_t[0]), float(out.alpha_t[0]), 0.0, 0.0, V,
                w.omega, mode=Mode.transient())
    assert out.Fy[0] == pytest.approx(ss.Fy[0], rel=10 * R_END)


@pytest.mark.parametrize('model', ['stretched_string', 'contact_mass'])
def test_transition_is_continuous_and_keeps_states(params, model):
    low = dataclasses.replace(params, LMUY=0.5 * params.LMUY, LMUX=0.5 * params.LMUX)
    w = _wheel(params)
    m = make_model(model, params)
    before = _settle(m, w)
    m.set_params(0, low)
    first = m.step(DT, w)
    dF = abs(before.Fy[0]) * 0.5
    # one step of travel (2 cm) moves the force by ~2 cm / sigma of the change, not by a jump
    assert abs(first.Fy[0] - before.Fy[0]) < 0.2 * dF
    assert first.alpha_t[0] == pytest.approx(before.alpha_t[0], rel=1e-3)   # states kept


def test_swap_during_a_transition_reset_and_airborne(params):
    low = dataclasses.replace(params, LMUY=0.5 * params.LMUY)
    lower = dataclasses.replace(params, LMUY=0.3 * params.LMUY)
    w = _wheel(params)
    m = make_model('contact_mass', params)
    _settle(m, w, 200)
    m.set_params(0, low)
    for _ in range(5):                                     # early: the old law dominates
        m.step(DT, w)
    m.set_params(0, lower)
    assert m.in_transition(0)
    assert m._old[0].P is params                           # the dominant law, no chain
    assert np.all(np.isfinite(np.array(m.step(DT, w))))
    m.reset()
    assert not m.in_transition(0)
    m.set_params(0, low)
    m.step(DT, w._replace(Fz=0.0))                         # airborne: lands on the new road
    assert not m.in_transition(0)


def test_same_parameters_and_steady_state_model_swap_at_once(params):
    w = _wheel(params)
    m = make_model('stretched_string', params)
    _settle(m, w, 50)
    m.set_params(0, dataclasses.replace(params))            # equal values: nothing to blend
    assert not m.in_transition(0)
    s = make_model('steady_state', params)
    low = dataclasses.replace(params, LMUY=0.5 * params.LMUY)
    s.step(DT, w)
    s.set_params(0, low)
    got = s.step(DT, w)
    assert not s.in_transition(0)
    assert got.Fy[0] == pytest.approx(
        forces(low, low.FNOMIN, float(got.kappa_t[0]), float(got.alpha_t[0]), 0.0, 0.0, V,
               w.omega, mode=Mode.transient()).Fy[0], rel=1e-12)      # the new law at once


def test_standstill_transition_completes(params):
    """At Vx = 0 the travel is counted at VXLOW (a parked wheel still takes the new mu)."""
    low = dataclasses.replace(params, LMUY=0.5 * params.LMUY)
    m = make_model('stretched_string', params)
    w = WheelState(0.0, 0.0, 0.0, 0.0, 0.0, params.FNOMIN)
    m.step(DT, w)
    m.set_params(0, low)
    f = forces(params, params.FNOMIN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, mode=Mode.transient())
    sigma = max(float(f.sigmax[0]), float(f.sigmay[0]))
    n = math.ceil(-math.log(R_END) * sigma / params.VXLOW / DT) + 5
    for _ in range(n):
        m.step(DT, w)
    assert not m.in_transition(0)


def test_blend_weights_follow_x_fields():
    """transition.blend uses rx for exactly the X_FIELDS and ry for every other field."""
    from pac2002_ros.model.steady_state import Forces
    from pac2002_ros.model.transient.transition import X_FIELDS, Blend, blend

    n = len(Forces._fields)
    got = blend(Forces(*([1.0] * n)), Forces(*([0.0] * n)), Blend(1.0, 0.25, 0.75))
    want = {f: 0.25 if f in X_FIELDS else 0.75 for f in Forces._fields}
    assert got._asdict() == want
    assert set(X_FIELDS) <= set(Forces._fields)
