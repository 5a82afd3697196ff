"""Vertical load from deflection (vertical.py; spec §4 #17, E115-E117)."""

import dataclasses
import math

import numpy as np
import pytest

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model.steady_state import evaluate
from pac2002_ros.model.vertical import MonotoneCubic, VerticalModel, vertical_force

GOODYEAR = '335_65R22_5_G275MSA_60psi'


def test_mfeval_law_inverts_the_loaded_radius(params):
    """Fz(rho) of the mfeval preset is the inverse of the steady state's deflection (E118)."""
    Fz = np.array([0.3, 0.7, 1.0, 1.6]) * params.FNOMIN
    rho = evaluate(params, Fz, 0.0, 0.0, mode=211).rho          # no limits: Fz_R = Fz
    vm = VerticalModel(params, 'mfeval')
    assert vm.force(rho) == pytest.approx(Fz, rel=1e-9)
    for r, f in zip(rho, Fz, strict=True):
        assert vm.force(float(r)) == pytest.approx(f, rel=1e-9)


def test_pac2002_law_default_qfz1_is_vertical_stiffness(params):
    # QFZ1 absent -> VERTICAL_STIFFNESS·R0/FNOMIN, QFZ2 = QFZ3 = 0: Fz = LCZ·Cz·rho [C]
    vm = VerticalModel(params, 'pac2002')
    rho = np.linspace(0.001, 0.05, 7)
    assert vm.force(rho) == pytest.approx(params.LCZ * params.VERTICAL_STIFFNESS * rho, rel=1e-12)


def test_pac2002_law_with_file_coefficients(params):
    P = dataclasses.replace(params, QFZ1=10.0, QFZ2=50.0, QFZ3=2.0,
                            defaults_used=tuple(n for n in params.defaults_used
                                                if n not in ('QFZ1', 'QFZ2', 'QFZ3')))
    x, g = 0.04, 0.1
    want = (10.0 * x + 50.0 * x * x + 2.0 * g * g * x) * P.LCZ * P.FNOMIN
    assert VerticalModel(P, 'pac2002').force(x * P.UNLOADED_RADIUS, gamma=g) == pytest.approx(
        want, rel=1e-12)


def test_damping_and_non_negative(params):
    vm = VerticalModel(params)
    rho = 0.01
    base = vm.force(rho)
    assert vm.force(rho, 0.2) == pytest.approx(base + params.VERTICAL_DAMPING * 0.2)
    assert vm.force(rho, -1e6) == 0.0                  # the road only pushes
    assert vm.force(-0.01) == 0.0
    assert vm.force(0.0) == 0.0
    out = vm.force(np.array([-1.0, 0.0, 0.01]), np.array([0.0, 5.0, -1e9]))
    assert np.all(out >= 0.0)
    assert out[0] == 0.0
    assert out[1] == 0.0


def test_load_table_is_interpolated_monotonically(load_tire):
    P = load_tire(GOODYEAR)
    table = np.array(P.DEFLECTION_LOAD_CURVE)
    vm = VerticalModel(P)
    # nodes reproduced (the bottoming curve is zero there), strictly increasing in between
    assert vm.force(table[1:, 0]) == pytest.approx(table[1:, 1], rel=1e-12)
    x = np.linspace(1e-4, table[-1, 0], 2001)
    f = vm.elastic(x)
    assert np.all(np.diff(f) > 0.0)
    # scalar path = array path
    assert vm.force(0.0123) == pytest.approx(float(vm.force(np.array([0.0123]))[0]), rel=1e-14)


def test_monotone_cubic_matches_scipy_pchip():
    interp = pytest.importorskip('scipy.interpolate')
    x = [0.0, 0.01, 0.025, 0.03, 0.06, 0.1]
    y = [0.0, 1000.0, 3000.0, 3000.0, 9000.0, 9500.0]
    mc = MonotoneCubic(x, y)
    ref = interp.PchipInterpolator(x, y)
    q = np.linspace(0.0, 0.1, 501)
    assert mc(q) == pytest.approx(ref(q), rel=1e-12, abs=1e-9)


def test_monotone_cubic_linear_data_and_extrapolation():
    mc = MonotoneCubic([0.0, 1.0, 3.0, 4.0], [1.0, 3.0, 7.0, 9.0])
    q = np.linspace(-2.0, 6.0, 81)
    assert mc(q) == pytest.approx(1.0 + 2.0 * q, rel=1e-13)     # a line stays a line
    with pytest.raises(ModelInputError):
        MonotoneCubic([0.0, 0.0], [1.0, 2.0])


def test_bottoming_curve_adds_rim_load(load_tire):
    P = load_tire(GOODYEAR)
    vm = VerticalModel(P)
    assert vm.bottoming(0.10) == 0.0
    assert vm.bottoming(0.30546) == pytest.approx(563080.0, rel=1e-12)
    rho = 0.2
    assert vm.force(rho) == pytest.approx(vm.elastic(rho) + vm.bottoming(rho))
    assert vm.bottoming(0.2) > 0.0


def test_bottoming_law_without_table(load_tire):
    P = load_tire('pac2002_235_60R16')
    assert P.BOTTOMING_CURVE == ()
    vm = VerticalModel(P)
    rho_b = P.UNLOADED_RADIUS - P.RIM_RADIUS - P.BOTTOM_OFFST
    assert vm.bottoming(rho_b - 1e-3) == 0.0
    assert vm.bottoming(rho_b + 1e-3) == pytest.approx(P.BOTTOM_STIFF * 1e-3)


def test_vertical_force_function_and_preset_check(params):
    assert vertical_force(params, 0.01) == pytest.approx(VerticalModel(params).force(0.01))
    with pytest.raises(ModelInputError):
        VerticalModel(params, 'adams')
    assert math.isfinite(vertical_force(params, 1e6, 1e6))


@pytest.mark.parametrize('preset', ['mfeval', 'pac2002'])
def test_floats_and_arrays_go_through_the_same_backend_formulas(params, preset):
    """Floats use backend.PY, arrays backend.NP: the same values; with the mfeval law a float
    rho and an array omega broadcast (the no-contact branch included)."""
    vm = VerticalModel(params, preset)
    rho = np.array([-0.01, 0.0, 0.005, 0.02, 0.08])
    om = np.array([0.0, 10.0, 30.0, 60.0, 90.0])
    arr = vm.force(rho, 0.1, 0.02, om, 500.0, -800.0)
    one = [vm.force(float(r), 0.1, 0.02, float(o), 500.0, -800.0) for r, o in zip(rho, om,
                                                                                   strict=True)]
    assert all(type(v) is float for v in one)
    np.testing.assert_allclose(arr, one, rtol=1e-15, atol=0.0)
    for r in (-0.01, 0.02):
        mixed = vm.force(r, 0.0, 0.0, om)
        if preset == 'mfeval':                  # omega enters E116 (the pac2002 law has none)
            assert np.shape(mixed) == om.shape
        np.testing.assert_allclose(mixed, [vm.force(r, 0.0, 0.0, float(o)) for o in om],
                                   rtol=1e-15)
