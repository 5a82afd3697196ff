"""The compiled step of the transient models (compiled.py) against the same source on floats."""

from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import kernels, specialize
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.transient import MODELS, WheelState, compiled, make_model

TIR = Path(__file__).resolve().parents[2] / 'data' / 'tir'
TIRES = sorted(p.stem for p in TIR.glob('*.tir'))
needs_numba = pytest.mark.skipif(kernels._numba() is None, reason='numba not installed (fast)')
DT = 1e-3


def _params(tire):
    logging.disable(logging.WARNING)
    return read_tir(TIR / f'{tire}.tir')


def _script(model, P, steps: int = 160) -> np.ndarray:
    """Four wheels through braking, cornering, reversing, a lift-off, a swap and a reset."""
    low = dataclasses.replace(P, LMUY=0.5 * P.LMUY, LMUX=0.7 * P.LMUX)
    R = 0.97 * P.UNLOADED_RADIUS
    out = []
    for k in range(steps):
        s = k / steps
        Vx = np.array([20.0, 12.0 - 30.0 * s, 0.4 - 0.8 * s, 5.0])      # wheel 2 reverses
        omega = Vx / R * np.array([0.92, 1.04, 1.0, 1.0 + 0.3 * np.sin(20 * s)])
        Vy = np.array([1.5 * np.sin(9 * s), -0.4, 0.05, 0.8])
        yaw = np.array([0.2, -0.1, 0.5, 0.0])
        gamma = np.array([0.03, -0.02, 0.0, 0.05])
        Fz = np.array([P.FNOMIN, 0.6 * P.FNOMIN, 1.3 * P.FNOMIN,
                       0.0 if 40 <= k < 60 else 0.9 * P.FNOMIN])           # wheel 3 lifts off
        if k == 70:
            model.set_params(0, low)                                    # a live friction step
        if k == 90:
            model.set_params(0, dataclasses.replace(low, LMUY=0.3 * P.LMUY))  # during it
        if k == 120:
            model.reset([False, True, False, False])
        out.append(np.array(model.step(DT, WheelState(Vx, Vy, omega, yaw, gamma, Fz))))
    return np.array(out)




@needs_numba
@pytest.mark.backend('python')
@pytest.mark.parametrize('preset', ['mfeval', 'pac2002'])
@pytest.mark.parametrize('turn_slip', [False, True], ids=('no-ts', 'ts'))
@pytest.mark.parametrize('name', sorted(MODELS))
@pytest.mark.parametrize('tire', TIRES)
def test_compiled_step_identical(model_backend, tire, name, turn_slip, preset, identity):
    """Every shared tyre, model, preset, with and without turn slip: identical to 1e-12."""
    P = _params(tire)
    runs = []
    for on in (False, True):
        kernels.set_enabled(on)
        m = make_model(name, P, 4, turn_slip=turn_slip, preset=preset)
        assert m.compiled is on
        runs.append(_script(m, P))
        assert m.compiled is on                       # swaps and resets keep the kernel
    identity.close(*runs, f'{tire} {name} ts={turn_slip} {preset}', finite=True)


@needs_numba
@pytest.mark.backend('compiled')
def test_states_round_trip_and_bad_input(model_backend):
    P = _params(TIRES[0])
    m = make_model('contact_mass', P, 2, turn_slip=True)
    assert m.compiled
    w = WheelState([20.0, 10.0], [1.0, -0.5], [60.0, 30.0], [0.1, 0.0], [0.0, 0.02],
                   [P.FNOMIN, P.FNOMIN])
    for _ in range(20):
        m.step(DT, w)
    before = m.states()
    assert before[0] != m.initial
    assert before[0].fresh == 1.0
    with pytest.raises(ModelInputError, match='Vy'):
        m.step(DT, w._replace(Vy=[1.0, float('nan')]))
    assert m.states() == before                       # a rejected input steps nothing
    with pytest.raises(ModelInputError, match='Fz'):
        m.step(DT, w._replace(Fz=[1.0, 2.0, 3.0]))
    m.step(DT, w._replace(Vx=20.0))                   # floats broadcast (checked path)
    fields = compiled.flat_fields(type(m.initial))
    assert len(fields) == len(compiled.flatten(before[0]))
    assert compiled.unflatten(type(m.initial), compiled.flatten(before[1])) == before[1]


@needs_numba
@pytest.mark.backend('compiled')
def test_set_params_never_compiles(model_backend, monkeypatch):
    """A swap that would need another step module (a structural value) steps on the Python path.

    (Its law kernel is loaded by the new wheel constants; the node makes such changes off its
    executor thread, rebuild.py.)
    """
    P = _params(TIRES[0])
    m = make_model('stretched_string', P, 2)
    assert m.compiled
    w = WheelState(15.0, 0.5, 45.0, 0.0, 0.0, P.FNOMIN)
    m.step(DT, w)

    load = kernels.load

    def no_step_compile(spec):
        assert not isinstance(spec, compiled.StepSpec), f'compiled on set_params: {spec}'
        return load(spec)

    monkeypatch.setattr(kernels, 'load', no_step_compile)
    m.set_params(1, dataclasses.replace(P, Q_V1=P.Q_V1 + 1e-3))
    assert not m.compiled
    out = m.step(DT, w)
    assert np.all(np.isfinite(np.array(out)))


@needs_numba
@pytest.mark.backend('compiled')
def test_other_laws_step_on_python(model_backend):
    from pac2002_ros.model.transient import TireLaw

    class Linear(TireLaw):
        def row(self, P, M, Fz, kappa, alpha, gamma, phit, Vx, omega, phi):
            r = list(super().row(P, M, Fz, 0.0, 0.0, gamma, phit, Vx, omega, phi))
            r[0], r[1] = 1e5 * kappa, -8e4 * alpha
            return tuple(r)

    m = make_model('contact_mass', _params(TIRES[0]), law=Linear())
    assert not m.compiled


def test_step_functions_outside_the_subset_fail_loudly(model_backend, monkeypatch):
    """A step function that reads P.X or calls an unknown function is refused at generation."""
    from pac2002_ros.model.modes import Mode
    from pac2002_ros.model.transient import steady

    P = _params(TIRES[0])
    spec = compiled.StepSpec('steady_state', Mode.transient(False), kernels.structure(P))

    def reads_p(law, law_old, P, Po, M, C, dt, Vx, omega, yaw_rate, gamma, Fz, eps_g, Vsx,
                Vsy, kappa, alpha, phit, phi, s):
        return P.FNOMIN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, s

    monkeypatch.setattr(steady.SteadyState, 'update', staticmethod(reads_p))
    reads_p.__module__ = steady.__name__
    with pytest.raises(specialize.SpecializeError, match=r'reads P\.FNOMIN'):
        compiled.generate(spec)

    def calls_print(law, law_old, P, Po, M, C, dt, Vx, omega, yaw_rate, gamma, Fz, eps_g,
                    Vsx, Vsy, kappa, alpha, phit, phi, s):
        x = sorted(s)
        return x, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, s

    calls_print.__module__ = steady.__name__
    monkeypatch.setattr(steady.SteadyState, 'update', staticmethod(calls_print))
    with pytest.raises(specialize.SpecializeError, match=r"call of 'sorted'"):
        compiled.generate(spec)


@needs_numba
@pytest.mark.backend('compiled')
def test_node_builds_compile_in_a_child_process(model_backend, tmp_path, monkeypatch):
    """wheels.build_model (the node's off-thread build) compiles a new step module in a
    child (numba holds the GIL while compiling); this process only loads it from disk."""
    from pac2002_ros.wheels import build_model

    monkeypatch.setenv(kernels.ENV_CACHE, str(tmp_path))
    P = dataclasses.replace(_params(TIRES[0]), Q_V1=2.5e-3)      # a structure of its own
    [spec] = kernels.transient_specs([P], True, 'pac2002', model='steady_state')
    assert isinstance(spec, compiled.StepSpec)
    assert spec not in kernels._LOADED
    model = build_model('steady_state', [P, P], [False, False], turn_slip=True,
                        preset='pac2002')
    assert model.compiled
    path = kernels._write(spec)
    assert path.parent == tmp_path
    assert kernels.compiled_on_disk(path, spec.eager)
    step = kernels.load(spec).step
    assert sum(step.stats.cache_hits.values()) >= 1          # loaded, not compiled here
    assert not step.stats.cache_misses


def _deflections(rng, n: int) -> np.ndarray:
    """(6, n) rho, rho_dot, gamma, omega, Fx, Fy: contact, lift-off, bottoming, absurd values."""
    X = np.vstack([rng.uniform(-0.02, 0.15, n), rng.normal(0.0, 2.0, n),
                   rng.normal(0.0, 0.1, n), rng.normal(0.0, 100.0, n),
                   rng.normal(0.0, 8000.0, n), rng.normal(0.0, 8000.0, n)])
    X[0, :8] = [0.0, -1e-9, 1e-9, 1e3, 0.01, 0.01, 0.01, math.nan]
    X[1, 4], X[3, 5], X[4, 6] = -1e9, math.inf, math.nan         # pulls off, non-finite terms
    return X


@needs_numba
@pytest.mark.backend('compiled')
@pytest.mark.parametrize('preset', ['mfeval', 'pac2002'])
def test_compiled_vertical_load_identical(model_backend, preset, identity):
    """The step modules' ``loads`` is vertical.vertical_load on floats, for every shared tyre
    at once (tables of different lengths in one call, spec §4 #17, E115-E117)."""
    from pac2002_ros.model.vertical import VerticalModel

    tires = [_params(t) for t in TIRES]
    rng = np.random.default_rng(3)
    for tire, P in zip(TIRES, tires, strict=True):   # each tyre's module, all tyres' rows
        step = make_model('steady_state', [P] * len(tires), len(tires),
                          preset=preset).compiled_step
        assert step is not None, tire
        vms = [VerticalModel(Q, preset) for Q in tires]
        VC, T = compiled.vertical_arrays(vms)
        step.PA[:] = [kernels.pack(Q) for Q in tires]     # each wheel its own tyre (E116)
        n = len(tires)
        D = _deflections(rng, 10 * n)
        for k in range(10):                          # the edge cases first, then random
            X = D[:, k * n:(k + 1) * n].copy()
            got = np.empty(n)
            step.vertical_loads(X, VC, T, got)
            ref = [vms[i].force(*X[:, i].tolist()) for i in range(n)]
            identity.close(ref, got, f'{tire} {preset}', finite=True)
            assert (got >= 0.0).all()


@needs_numba
@pytest.mark.backend('python')
def test_wheels_take_the_compiled_vertical_load(model_backend, identity):
    """TireWheels.set_loads: the compiled loads and the Python vertical models agree, hub and
    road-deflection wheels beside a load wheel, E116 terms from the recorded Fx, Fy."""
    from pac2002_ros.wheels import TireWheels, WheelSetup, build_model

    P = _params('pac2002_235_60R16')
    G = _params('335_65R22_5_G275MSA_60psi')
    params = (P, G, P, G)
    setup = WheelSetup(params, ('hub', 'road', 'road', 'road'),
                       ('deflection', 'deflection', 'load', 'deflection'))
    X = _deflections(np.random.default_rng(4), 8)[:, 8 - 4:]

    def loads():
        w = TireWheels(build_model('contact_mass', params, [False] * 4), setup)
        assert (w.model.compiled_step is not None) == kernels.available()
        inp = w.inputs
        for i in range(4):
            inp.rho[i], inp.rho_dot[i], inp.gamma[i], inp.omega[i] = X[:4, i].tolist()
            inp.Fz[i] = 1234.0
        w.record([(X[4, i], X[5, i], *(0.0,) * 11) for i in range(4)])
        w.set_loads([True, True, True, False])
        return list(w.fz)

    ref, got = identity.both(loads)
    identity.close(ref, got, 'set_loads', finite=True)
    assert got[2] == 1234.0                           # the load wheel
    assert got[3] == 0.0                              # a wheel not stepped
