"""The ``pac2002`` command line, in-process (ros2cli style: main(argv) -> int)."""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np
import pytest

from pac2002_ros.cli import main
from pac2002_ros.model.params import read_tir
from pac2002_ros.model.steady_state import COLUMNS, evaluate

DATA = Path(__file__).resolve().parent / 'data'
TIR = DATA / 'tir' / 'pac2002_235_60R16.tir'
REF = DATA / 'mfeval' / 'pac2002_235_60R16__combined__mode111.csv'


def _write_inputs(path: Path, rows: list[list[float]], header='Fz,kappa,alpha,gamma,phit,Vx'):
    path.write_text(header + '\n' + '\n'.join(','.join(map(str, r)) for r in rows) + '\n')


def test_eval_matches_mfeval_reference(tmp_path):
    ref = np.genfromtxt(REF, delimiter=',', names=True)
    sweep1 = ref[ref['sweep'] == 1]
    rows = [[r['in_Fz'], r['in_kappa'], r['in_alpha'], r['in_gamma'], r['in_phit'], r['in_Vx']]
            for r in sweep1]
    inp, out = tmp_path / 'in.csv', tmp_path / 'out.csv'
    _write_inputs(inp, rows)
    assert main(['eval', '--tir', str(TIR), '--input', str(inp), '--output', str(out)]) == 0
    with out.open() as fh:
        reader = csv.reader(fh)
        header = next(reader)
        got = np.array([[float(x) for x in row] for row in reader])
    assert tuple(header) == COLUMNS
    assert got.shape == (len(rows), 30)
    for j, name in enumerate(('Fx', 'Fy', 'Mz', 'My', 'Re', 'Kya')):
        col = COLUMNS.index(name)
        np.testing.assert_allclose(got[:, col], sweep1[name], rtol=1e-9, atol=1e-6,
                                   err_msg=name)
        assert j >= 0


def test_eval_optional_pressure_and_omega_columns(tmp_path):
    inp, out = tmp_path / 'in.csv', tmp_path / 'out.csv'
    _write_inputs(inp, [[4000, 0.05, 0.02, 0, 0, 20, 200000, 61.0]],
                  header='Fz,kappa,alpha,gamma,phit,Vx,P,omega')
    assert main(['eval', '--tir', str(TIR), '--input', str(inp), '--output', str(out)]) == 0
    row = np.genfromtxt(out, delimiter=',', names=True)
    assert row['P'] == 200000.0
    assert abs(row['omega'] - 61.0) < 1e-9
    p = read_tir(TIR)
    ev = evaluate(p, 4000, 0.05, 0.02, 0, 0, 20, P=200000, omega=61.0)
    assert row['Fx'] == pytest.approx(ev.Fx[0], rel=1e-12)


@pytest.mark.parametrize(('content', 'needle'), [
    ('Fz,kappa,alpha\n1,2,3\n', 'missing column'),
    ('Fz,kappa,alpha,gamma,phit,Vx\n1,2,x,0,0,1\n', ':2: column alpha'),
    ('', 'empty input file'),
    ('Fz,kappa,alpha,gamma,phit,Vx\nnan,0,0,0,0,10\n', 'NaN'),
])
def test_eval_bad_input_is_one_line_and_exit_2(tmp_path, capsys, content, needle):
    inp = tmp_path / 'in.csv'
    inp.write_text(content)
    assert main(['eval', '--tir', str(TIR), '--input', str(inp)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith('pac2002 eval: error:')
    assert needle in err[-1]
    assert 'Traceback' not in ''.join(err)


def test_eval_bad_mode_and_missing_file(tmp_path, capsys):
    inp = tmp_path / 'in.csv'
    _write_inputs(inp, [[4000, 0, 0, 0, 0, 10]])
    assert main(['eval', '--tir', str(TIR), '--input', str(inp), '--mode', '131']) == 2
    assert 'useMode' in capsys.readouterr().err
    assert main(['eval', '--tir', str(tmp_path / 'none.tir'), '--input', str(inp)]) == 2
    assert 'none.tir' in capsys.readouterr().err


def test_info_prints_what_was_read(capsys):
    assert main(['info', '--tir', str(TIR)]) == 0
    out = capsys.readouterr().out
    for needle in ('FNOMIN 4850.0 N', 'R0 0.3440 m', 'LONGVL 16.6', 'FITTYP 6', 'kappa',
                   'LENGTH=meter'):
        assert needle in out


def test_no_command_prints_help(capsys):
    assert main([]) == 2


# ------------------------------------------------------------------ first-ten-minutes inputs
# (issue 13): case-insensitive names, delimiters, one-line errors, packaged names, --deg

def _eval(tmp_path, text, *extra):
    inp = tmp_path / 'in.csv'
    inp.write_text(text)
    out = tmp_path / 'out.csv'
    code = main(['eval', '--tir', 'pac2002_235_60R16', '--input', str(inp), '--output', str(out),
                 *extra])
    return code, (np.genfromtxt(out, delimiter=',', names=True) if code == 0 else None)


def _expected(alpha=0.05):
    return evaluate(read_tir(TIR), 4000.0, 0.02, alpha, 0.0, 0.0, 20.0)


@pytest.mark.parametrize('text', [
    'Fz,kappa,alpha,gamma,phit,Vx\n4000,0.02,0.05,0,0,20\n',
    'FZ,Kappa,ALPHA,gamma,PHIT,vx\n4000,0.02,0.05,0,0,20\n',
    'fz;kappa;alpha;gamma;phit;vx\n4000;0.02;0.05;0;0;20\n',
    'fz;kappa;alpha;gamma;phit;vx\n4000;0,02;0,05;0;0;20\n',          # decimal commas
    '# a comment\nFz\tkappa\talpha\tgamma\tphit\tVx\n4000\t0.02\t0.05\t0\t0\t20\n',
])
def test_eval_reads_any_case_and_delimiter(tmp_path, text):
    code, row = _eval(tmp_path, text)
    assert code == 0
    assert row['Fy'] == pytest.approx(_expected().Fy[0], rel=1e-12)
    assert row['Fx'] == pytest.approx(_expected().Fx[0], rel=1e-12)


def test_eval_space_separated_gets_a_delimiter_hint(tmp_path, capsys):
    code, _ = _eval(tmp_path, 'Fz kappa alpha gamma phit Vx\n4000 0 0 0 0 20\n')
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith('pac2002 eval: error: ')
    assert 'cannot tell the column delimiter' in err[0]
    assert 'semicolon' in err[0]


def test_eval_deg_converts_and_radians_that_look_like_degrees_warn(tmp_path, caplog):
    text = 'Fz,kappa,alpha,gamma,phit,Vx\n4000,0.02,4,0,0,20\n'
    with caplog.at_level(logging.WARNING, logger='pac2002_ros'):
        code, _ = _eval(tmp_path, text)
    assert code == 0
    assert any('column alpha' in r.getMessage() and '--deg' in r.getMessage()
               for r in caplog.records)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger='pac2002_ros'):
        code, row = _eval(tmp_path, text, '--deg')
    assert code == 0
    assert not any('column alpha' in r.getMessage() for r in caplog.records)
    assert row['alpha'] == pytest.approx(np.radians(4.0), rel=1e-12)
    assert row['Fy'] == pytest.approx(_expected(np.radians(4.0)).Fy[0], rel=1e-12)


def test_a_few_large_angles_do_not_warn(tmp_path, caplog):
    rows = '\n'.join(['4000,0,0.05,0,0,20'] * 19 + ['4000,0,1.7,0,0,20'])
    with caplog.at_level(logging.WARNING, logger='pac2002_ros'):
        code, _ = _eval(tmp_path, 'Fz,kappa,alpha,gamma,phit,Vx\n' + rows + '\n')
    assert code == 0
    assert not any('column alpha' in r.getMessage() for r in caplog.records)


@pytest.mark.parametrize(('argv', 'needle'), [
    (['eval', '--tir', 'pac2002_235_60R16.tir', '--input', 'no_such.csv'],
     'no_such.csv: no such input file'),
    (['eval', '--tir', 'no_such.tir', '--input', 'x.csv'],
     'no_such.tir: no such file, and not a packaged tire (packaged: '),
    (['plot', '--tir', 'pac2002_235_60R16.tir'], 'the following arguments are required: --output'),
    (['eval', '--tir', 'x', '--input', 'y', '--mode', 'abc'], 'argument --mode: invalid int'),
    (['simulate', '--tir', 'x', '--scenario', 'nope'], 'argument --scenario: invalid choice'),
    (['info', '--bogus'], 'unrecognized arguments: --bogus'),
    (['fit', '--data', 'no_such.csv', '--template', 'pac2002_235_60R16', '--output', 'o.tir'],
     'no_such.csv: no such measurement file'),
])
def test_errors_are_one_line_with_the_command_and_exit_2(argv, needle, capsys, tmp_path,
                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    if argv[0] == 'fit':
        pytest.importorskip('scipy')
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f'pac2002 {argv[0]}: error: ')
    assert needle in err[0]
    assert 'Errno' not in err[0]


def test_unreadable_file_is_one_line(tmp_path, capsys):
    folder = tmp_path / 'a_folder.csv'
    folder.mkdir()
    assert main(['eval', '--tir', 'pac2002_235_60R16', '--input', str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith('pac2002 eval: error: ')
    assert 'cannot read input file' in err[0]


def test_help_and_version_exit_0(capsys):
    assert main(['--version']) == 0
    assert main(['eval', '--help']) == 0
    assert '--deg' in capsys.readouterr().out


def test_info_list_and_packaged_names(capsys):
    from pac2002_ros import resources

    assert main(['info', '--list']) == 0
    out = capsys.readouterr().out
    for name in resources.list_tires():
        assert name in out
    assert '(default)' in out
    assert main(['info', '--tir', 'HMMWV_Pac02Tire', '--no-table']) == 0
    assert 'FNOMIN 35000.0 N' in capsys.readouterr().out
    assert main(['info', '--no-table']) == 0              # no --tir: the default tire
    out = capsys.readouterr().out
    assert 'FNOMIN 4850.0 N' in out
    assert 'warning:' not in out                          # the packaged default raises none


def test_tir_warnings_once_per_process_and_q_silences_them(tmp_path, caplog, monkeypatch):
    from pac2002_ros.model import params as params_module

    monkeypatch.setattr(params_module, '_LOGGED', set())
    inp = tmp_path / 'in.csv'
    inp.write_text('Fz,kappa,alpha,gamma,phit,Vx\n4000,0,0,0,0,20\n')
    argv = ['eval', '--tir', 'HMMWV_Pac02Tire', '--input', str(inp), '--output',
            str(tmp_path / 'o.csv')]

    def tire_warnings() -> list[str]:
        out = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING
               and r.getMessage().startswith('HMMWV_Pac02Tire.tir: ')]
        caplog.clear()
        return out

    assert main(['-q', *argv]) == 0
    assert main([*argv, '-q']) == 0
    assert tire_warnings() == []
    assert main(argv) == 0
    got = tire_warnings()
    assert len(got) == 2                         # FITTYP + non-neutral defaults, one line each
    assert all(len(m) < 200 for m in got)
    assert main(argv) == 0
    assert tire_warnings() == []                 # once per file and process
    logging.getLogger('pac2002_ros').setLevel(logging.NOTSET)


def test_measurements_share_the_csv_rules(tmp_path, caplog):
    from pac2002_ros.errors import FitError
    from pac2002_ros.fit.data import read_measurements

    p = tmp_path / 'm.csv'
    p.write_text('# rig export\nFZ;Kappa;ALPHA;gamma;vx;fy\n4000;0;2,5;0;16;-2000\n'
                 '4000;0;5;0;16;-3500\n')
    m = read_measurements(p, degrees=True)
    assert m.alpha == pytest.approx(np.radians([2.5, 5.0]))
    assert m.channels['Fy'].tolist() == [-2000.0, -3500.0]
    with caplog.at_level(logging.WARNING, logger='pac2002_ros'):
        read_measurements(p)
    assert any('column alpha' in r.getMessage() for r in caplog.records)
    p.write_text('# rig export\nFz|kappa|alpha|gamma|Vx|Fy\n')
    with pytest.raises(FitError, match=r'm\.csv:2: cannot tell the column delimiter'):
        read_measurements(p)
    p.write_text('# x\nFz,kappa,alpha,Vx,Fy\n4000,0,0,16,0\n')
    with pytest.raises(FitError, match=r'm\.csv:2: missing required column\(s\) gamma'):
        read_measurements(p)
