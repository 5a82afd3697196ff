"""The transient interface of DESIGN.md: MODELS, make_model, WheelState, TireForces."""

import dataclasses

import numpy as np
import pytest

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.transient import (
    MODELS,
    TireForces,
    WheelState,
    make_model,
    model_for_use_mode,
)


def test_names_and_fields():
    assert set(MODELS) == {'steady_state', 'stretched_string', 'contact_mass'}
    assert all(cls.name == name for name, cls in MODELS.items())
    assert WheelState._fields == ('Vx', 'Vy', 'omega', 'yaw_rate', 'gamma', 'Fz')
    assert TireForces._fields == ('Fx', 'Fy', 'Fz', 'Mx', 'My', 'Mz', 'kappa', 'alpha', 'phit',
                                  'kappa_t', 'alpha_t', 'Re', 'Rl')
    for name, cls in MODELS.items():
        assert cls.name == name


@pytest.mark.parametrize('model', sorted(MODELS))
def test_shapes_and_broadcast(params, model):
    m = make_model(model, params, n_wheels=4)
    out = m.step(1e-3, WheelState(np.array([0.0, 1.0, 10.0, -5.0]), 0.1, [0.0, 3.0, 30.0, -15.0],
                                  0.0, 0.0, params.FNOMIN))
    assert isinstance(out, TireForces)
    for f in out:
        assert isinstance(f, np.ndarray)
        assert f.shape == (4,)
        assert f.dtype == np.float64
    assert np.all(out.Fz == params.FNOMIN)
    assert m.n_steps == 1
    assert m.t == pytest.approx(1e-3)


def test_input_errors(params):
    m = make_model('contact_mass', params, n_wheels=2)
    with pytest.raises(ModelInputError, match='shape'):
        m.step(1e-3, WheelState(np.zeros(3), 0.0, 0.0, 0.0, 0.0, 1000.0))
    with pytest.raises(ModelInputError, match='3 values'):
        m.step(1e-3, WheelState([1.0, 2.0, 3.0], 0.0, 0.0, 0.0, 0.0, 1000.0))
    with pytest.raises(ModelInputError):
        m.step(1e-3, (1.0, 2.0))
    with pytest.raises(ModelInputError, match='numbers'):
        m.step(1e-3, WheelState('fast', 0.0, 0.0, 0.0, 0.0, 1000.0))


def test_make_model_errors(params):
    with pytest.raises(ModelInputError, match='unknown model'):
        make_model('brush', params)
    with pytest.raises(ModelInputError, match='n_wheels'):
        make_model('steady_state', params, n_wheels=0)
    with pytest.raises(ModelInputError, match='parameter sets'):
        make_model('steady_state', [params, params], n_wheels=3)
    with pytest.raises(ModelInputError, match='preset'):
        make_model('steady_state', params, preset='adams')
    with pytest.raises(ModelInputError, match='low_speed_damping'):
        make_model('steady_state', params, low_speed_damping=True)
    with pytest.raises(ModelInputError, match='damping_ratio'):
        make_model('contact_mass', params, damping_ratio=-1.0)
    m = make_model('steady_state', params)
    with pytest.raises(ModelInputError, match='wheel index'):
        m.set_params(1, params)


def test_make_model_does_not_hide_programming_errors(params, monkeypatch):
    """Only the inputs make_model validates become ModelInputError; a TypeError raised inside
    a model's constructor (a bug) propagates as it is."""
    def broken(self, *args, **kwargs):
        raise TypeError('bug inside the model')

    monkeypatch.setattr(MODELS['steady_state'], '__init__', broken)
    with pytest.raises(TypeError, match='bug inside'):
        make_model('steady_state', params)


def test_per_wheel_params_and_use_mode_25(params):
    p25 = dataclasses.replace(params, USE_MODE=25)
    m = make_model('contact_mass', [params, p25], n_wheels=2)
    assert m.turn_slip == (False, True)
    assert make_model('contact_mass', params, 2, turn_slip=True).turn_slip == (True, True)
    assert m.params[1] is p25


@pytest.mark.parametrize(('use_mode', 'name'), [(4, 'steady_state'), (14, 'stretched_string'),
                                                (-14, 'stretched_string'), (21, 'contact_mass'),
                                                (25, 'contact_mass'), (124, 'contact_mass'),
                                                (3, 'steady_state')])
def test_model_for_use_mode(use_mode, name):
    assert model_for_use_mode(use_mode) == name


def test_channel_selection_from_use_mode(params):
    # file USE_MODE 12: Fy, Mx, Mz only (spec §2.5)
    p = dataclasses.replace(params, USE_MODE=12)
    out = make_model('stretched_string', p).step(1e-3, WheelState(10.0, 1.0, 25.0, 0.0, 0.0,
                                                                  p.FNOMIN))
    assert out.Fx[0] == 0.0
    assert out.My[0] == 0.0
    assert out.Fy[0] != 0.0


def test_reset_and_set_params_validation(params):
    m = make_model('stretched_string', params, 2)
    with pytest.raises(ModelInputError, match='mask'):
        m.reset([True, False, True])
    with pytest.raises(ModelInputError, match='TireParams'):
        m.set_params(0, {'FNOMIN': 1.0}.get)
    with pytest.raises(ModelInputError, match='TireParams'):
        make_model('stretched_string', 3.0)


@pytest.mark.parametrize('model', sorted(MODELS))
def test_step_rows_equal_step_and_list_inputs(params, model):
    # the node's path (lists in, tuples out) is the same computation as step()
    cols = ([0.0, 1.0, 10.0, -5.0], [0.1, -0.2, 0.5, 0.0], [0.0, 3.0, 30.0, -15.0],
            [0.0, 0.1, -0.2, 0.0], [0.0, 0.02, 0.0, -0.01], [params.FNOMIN, 0.0, 3000.0, 5000.0])
    a = make_model(model, params, n_wheels=4, turn_slip=True)
    b = make_model(model, params, n_wheels=4, turn_slip=True)
    for _ in range(20):
        out = a.step(1e-3, WheelState(*(np.array(c) for c in cols)))
        rows = b.step_rows(1e-3, WheelState(*cols))
    assert len(rows) == 4
    assert all(len(r) == len(TireForces._fields) for r in rows)
    np.testing.assert_array_equal(np.array(rows).T, np.array(out))
    assert b.n_steps == 20


def test_nonfinite_and_absurd_inputs(params):
    m = make_model('contact_mass', params, n_wheels=2)
    for bad in ([np.inf, -np.inf], [np.nan, 1.0], np.array([1.0, np.inf])):
        with pytest.raises(ModelInputError, match='NaN or Inf'):
            m.step(1e-3, WheelState(bad, 0.0, 0.0, 0.0, 0.0, 1000.0))
    with pytest.raises(ModelInputError, match='numbers'):
        m.step(1e-3, WheelState(['a', 1.0], 0.0, 0.0, 0.0, 0.0, 1000.0))
    # finite but absurd (their sum overflows): no crash, finite output
    out = m.step(1e-3, WheelState([1e308, 1e308], 0.0, 0.0, 0.0, 0.0, 1000.0))
    assert all(np.all(np.isfinite(f)) for f in out)
