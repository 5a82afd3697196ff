"""``pac2002 fit`` in-process: files written, report, progress, Ctrl-C, optional matplotlib."""

import sys

import pytest

from pac2002_ros.cli import main
from pac2002_ros.fit import generate, write_measurements
from pac2002_ros.fit import residuals as residuals_module
from pac2002_ros.fit.data import masks
from pac2002_ros.model.params import read_tir, write_tir

PNG = b'\x89PNG\r\n\x1a\n'


@pytest.fixture(scope='module')
def files(tmp_path_factory, load_tire, dims_template):
    """Reduced-program data of the car tire (1 % noise) and a dimensions-only template."""
    d = tmp_path_factory.mktemp('cli')
    truth = load_tire('pac2002_235_60R16')
    data = generate(truth, 'reduced', ('Fx', 'Fy', 'Mz'), noise=0.01, seed=2)
    write_measurements(data, d / 'meas.csv')
    lat = data.subset(masks(data)['lateral'] & (data.gamma == 0.0))
    write_measurements(lat, d / 'lateral.csv')
    write_tir(dims_template(truth), d / 'template.tir')
    return d


def test_fit_writes_tir_report_and_figure(files, capsys):
    out, fig = files / 'fitted.tir', files / 'report.png'
    code = main(['fit', '--data', str(files / 'meas.csv'), '--template',
                 str(files / 'template.tir'), '--output', str(out), '--start', 'generic',
                 '--report', str(fig)])
    assert code == 0
    cap = capsys.readouterr()
    assert 'RMS error (model - measured)' in cap.out
    assert 'combined     fitted' in cap.out
    assert 'pac2002 fit: stage 1/7 longitudinal' in cap.err
    assert 'refine round 1' in cap.err
    p = read_tir(out)
    assert p.FNOMIN == 4850.0
    assert p.PKY1 < 0.0
    assert fig.read_bytes()[:8] == PNG


def test_summary_file_quiet_and_stage_subset(files, capsys):
    out, summary = files / 'lat.tir', files / 'summary.txt'
    code = main(['fit', '--data', str(files / 'lateral.csv'), '--template',
                 str(files / 'template.tir'), '--output', str(out), '--start', 'generic',
                 '--stages', 'lateral', '--summary', str(summary), '-q'])
    assert code == 0
    cap = capsys.readouterr()
    assert cap.out == ''
    assert 'pac2002 fit:' not in cap.err
    text = summary.read_text()
    assert 'lateral      fitted' in text
    assert 'aligning     skipped     not requested' in text


def test_bad_stage_name(files, capsys):
    code = main(['fit', '--data', str(files / 'lateral.csv'), '--template',
                 str(files / 'template.tir'), '--output', str(files / 'x.tir'), '--stages',
                 'lateral,sideways'])
    assert code == 2
    assert 'unknown stage(s) sideways' in capsys.readouterr().err


def test_missing_column_message(files, capsys, tmp_path):
    bad = tmp_path / 'bad.csv'
    bad.write_text('Fz,kappa,alpha,Vx,Fy\n4000,0,0,16,0\n')
    code = main(['fit', '--data', str(bad), '--template', str(files / 'template.tir'),
                 '--output', str(tmp_path / 'x.tir')])
    assert code == 2
    assert 'missing required column(s) gamma' in capsys.readouterr().err


def test_ctrl_c_still_writes_the_file(files, capsys, monkeypatch):
    original = residuals_module.Residuals.__call__
    calls = {'n': 0}

    def interrupting(self, x):
        calls['n'] += 1
        if calls['n'] == 100:
            raise KeyboardInterrupt
        return original(self, x)

    monkeypatch.setattr(residuals_module.Residuals, '__call__', interrupting)
    out = files / 'interrupted.tir'
    code = main(['fit', '--data', str(files / 'lateral.csv'), '--template',
                 str(files / 'template.tir'), '--output', str(out), '--start', 'generic'])
    assert code == 130
    assert 'INTERRUPTED' in capsys.readouterr().out
    assert read_tir(out).FNOMIN == 4850.0


def test_report_without_matplotlib(files, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, 'matplotlib.figure', None)
    out = files / 'nompl.tir'
    code = main(['fit', '--data', str(files / 'lateral.csv'), '--template',
                 str(files / 'template.tir'), '--output', str(out), '--stages', 'lateral',
                 '--report', str(files / 'nompl.png'), '-q'])
    assert code == 1
    err = capsys.readouterr().err
    assert "pip install 'pac2002_ros[plot]'" in err
    assert f'{out} was written' in err
    assert out.exists()
    assert not (files / 'nompl.png').exists()
