"""Characteristic plots (`pac2002 plot`) and the fit-report figure."""

import logging
from pathlib import Path
import sys

import pytest

from pac2002_ros.cli import main
from pac2002_ros.fit import generate, write_measurements
from pac2002_ros.model.params import read_tir
from pac2002_ros.plot import plot_fit, plot_tires

pytest.importorskip('matplotlib')

TIR = Path(__file__).resolve().parent / 'data' / 'tir'
PNG = b'\x89PNG\r\n\x1a\n'


@pytest.fixture(scope='module')
def tires():
    logging.getLogger('pac2002_ros.model.params').setLevel(logging.ERROR)
    try:
        return [read_tir(TIR / f'{n}.tir') for n in
                ('pac2002_235_60R16', 'mf_185_80R14', '335_65R22_5_G275MSA_60psi')]
    finally:
        logging.getLogger('pac2002_ros.model.params').setLevel(logging.NOTSET)


def test_plot_tires_overlay_with_data(tires, tmp_path):
    data = generate(tires[0], 'reduced', ('Fx', 'Fy', 'Mz'), noise=0.01, seed=1)
    out = tmp_path / 'fig.png'
    plot_tires(tires, out, data=data)
    assert out.read_bytes()[:8] == PNG


def test_plot_fit_figure(tires, tmp_path):
    data = generate(tires[1], 'full', ('Fx', 'Fy', 'Mz'))
    out = tmp_path / 'fit.svg'
    plot_fit(data, tires[1], out, start=tires[0])
    assert out.read_text().lstrip().startswith('<?xml')


def test_cli_plot(tmp_path, capsys):
    tirs = [str(TIR / 'pac2002_235_60R16.tir'), str(TIR / 'HMMWV_Pac02Tire.tir')]
    logging.disable(logging.WARNING)
    try:
        data = generate(read_tir(tirs[0]), 'reduced', ('Fy', 'Mz'))
    finally:
        logging.disable(logging.NOTSET)
    write_measurements(data, tmp_path / 'meas.csv')
    out = tmp_path / 'cli.png'
    code = main(['plot', '--tir', tirs[0], '--tir', tirs[1], '--data',
                 str(tmp_path / 'meas.csv'), '--output', str(out), '--label', 'car',
                 '--label', 'truck'])
    assert code == 0
    assert out.read_bytes()[:8] == PNG
    assert f'wrote {out}' in capsys.readouterr().err


def test_cli_plot_label_count(tmp_path, capsys):
    code = main(['plot', '--tir', str(TIR / 'pac2002_235_60R16.tir'), '--label', 'a',
                 '--label', 'b', '--output', str(tmp_path / 'x.png')])
    assert code == 2
    assert '2 --label for 1 --tir' in capsys.readouterr().err


def test_cli_plot_without_matplotlib(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, 'matplotlib', None)
    code = main(['plot', '--tir', str(TIR / 'pac2002_235_60R16.tir'), '--output',
                 str(tmp_path / 'x.png')])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == ("pac2002 plot: error: plotting needs matplotlib: pip install "
                       "'pac2002_ros[plot]' (or pip install matplotlib)")
    assert not (tmp_path / 'x.png').exists()
