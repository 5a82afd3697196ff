"""Synthetic round trip (issue 5): reduced program + 1 % noise -> fit from generic -> checks.

Noise definition, used both to make the data and to check the fit: channel c gets Gaussian
noise of sigma_c = 1 % of max|c| over the noise-free reduced data set (`program.generate`).

Checks:
* fitted data: RMS(model - noisy data) <= 1.5 sigma_c for every channel;
* prediction of the full program (seed Table 1, incl. driving slip and camber under
  longitudinal slip, which the reduced Table 2 lacks), noise free: |error| <= 5 % of the
  channel's peak for Fx and Fy on every row; for Mz on every row except those with both
  gamma != 0 and kappa != 0. Those rows are governed by SSZ3/SSZ4 (camber term of the Fx
  moment arm s, spec E98) and RVY3/RBX3/RBY4, which only combined-slip data *with* camber
  can identify; the reduced program has none, so the fit must report them as kept (checked).
  The fitted file's validity ranges are widened to the full program before predicting, as
  for the truth: the test is about the coefficients, not about KPUMAX.
"""

import dataclasses
import math

import numpy as np
import pytest

from pac2002_ros.fit import fit, generate
from pac2002_ros.fit.residuals import widen_ranges
from pac2002_ros.model.params import read_tir, write_tir
from pac2002_ros.model.steady_state import evaluate

NOISE = 0.01
TIRES = ('pac2002_235_60R16', 'HMMWV_Pac02Tire')        # passenger car, truck (FNOMIN 35 kN)
CHANNELS = ('Fx', 'Fy', 'Mz')


@pytest.fixture(scope='module', params=TIRES)
def fitted(request, load_tire, dims_template):
    truth = load_tire(request.param)
    noisy = generate(truth, 'reduced', CHANNELS, noise=NOISE, seed=20261213)
    clean = generate(truth, 'reduced', CHANNELS, noise=0.0)
    result = fit(noisy, dims_template(truth), start='generic')
    return request.param, truth, noisy, clean, result


def _outputs(p, d):
    return evaluate(p, d.Fz, d.kappa, d.alpha, d.gamma, 0.0, d.Vx, mode=111)


def test_generic_start_is_not_the_tire(fitted):
    _, truth, _, _, result = fitted
    same = [n for n in ('PDX1', 'PKX1', 'PDY1', 'PKY1', 'QBZ1', 'QDZ1', 'RBX1', 'RBY1')
            if getattr(result.start, n) == getattr(truth, n)]
    assert same == []


def test_all_force_and_moment_stages_ran(fitted):
    _, _, _, _, result = fitted
    status = {s.name: s.status for s in result.stages}
    assert status == {'longitudinal': 'fitted', 'lateral': 'fitted', 'aligning': 'fitted',
                      'combined': 'fitted', 'refine': 'fitted', 'overturning': 'skipped',
                      'rolling': 'skipped'}
    assert not result.interrupted


@pytest.mark.parametrize('channel', CHANNELS)
def test_rms_on_fitted_data_within_noise(fitted, channel):
    name, _, noisy, clean, result = fitted
    sigma = NOISE * np.max(np.abs(clean.channels[channel]))
    err = getattr(_outputs(result.params, noisy), channel) - noisy.channels[channel]
    rms = math.sqrt(np.mean(err ** 2))
    assert rms <= 1.5 * sigma, f'{name} {channel}: RMS {rms:.4g} > 1.5 sigma {sigma:.4g}'


@pytest.mark.parametrize('channel', CHANNELS)
def test_full_program_prediction(fitted, channel):
    name, truth, _, _, result = fitted
    full = generate(truth, 'full', CHANNELS, noise=0.0)
    pred = getattr(_outputs(widen_ranges(result.params, full)[0], full), channel)
    ref = full.channels[channel]
    rel = np.abs(pred - ref) / np.max(np.abs(ref))
    rows = np.ones(rel.shape, dtype=bool)
    if channel == 'Mz':
        rows = ~((np.abs(full.gamma) > 0.0) & (np.abs(full.kappa) > 0.0))
    worst = int(np.flatnonzero(rows)[np.argmax(rel[rows])])
    assert rel[worst] <= 0.05, (
        f'{name} {channel}: {100 * rel[worst]:.2f} % of peak at {full.sweep[worst]}, '
        f'kappa {full.kappa[worst]:.3g}')


def test_unidentifiable_camber_terms_are_kept_not_fabricated(fitted):
    _, _, _, _, result = fitted
    comb = next(s for s in result.stages if s.name == 'combined')
    kept = {k.split()[0] for k in comb.kept}
    assert {'SSZ3', 'SSZ4', 'RVY3', 'RBX3', 'RBY4'} <= kept
    lon = next(s for s in result.stages if s.name == 'longitudinal')
    assert {'PDX3', 'PEX4', 'PVX1', 'PVX2'} <= {k.split()[0] for k in lon.kept}
    for n in ('SSZ3', 'SSZ4', 'RVY3', 'PDX3', 'PEX4'):
        assert getattr(result.params, n) == getattr(result.start, n)


def test_fitted_file_reads_back_identically(fitted, tmp_path):
    _, _, _, _, result = fitted
    path = tmp_path / 'fitted.tir'
    write_tir(result.params, path)
    back = read_tir(path)
    names = [n for s in result.stages for n in s.fitted]
    names += ['FNOMIN', 'UNLOADED_RADIUS', 'FZMIN', 'FZMAX', 'KPUMIN', 'KPUMAX', 'ALPMIN',
              'ALPMAX', 'CAMMIN', 'CAMMAX']
    assert {n: getattr(back, n) for n in names} == {n: getattr(result.params, n)
                                                   for n in names}
    floats = [f.name for f in dataclasses.fields(back)
              if isinstance(getattr(back, f.name), float)]
    assert all(math.isfinite(getattr(back, n)) for n in floats)
