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
    logging.disable(logging.WARNING)
    p = read_tir(TIR)
    ev = evaluate(p, 4000, 0.05, 0.02, 0, 0, 20, P=200000, omega=61.0)
    assert row['Fx'] == pytest.approx(ev.Fx[0], rel=1e-12)


@pytest.mark.parametrize(('content', 'needle'), [
    ('Fz,kappa,alpha\n1,2,3\n', 'missing column'),
    ('Fz,kappa,alpha,gamma,phit,Vx\n1,2,x,0,0,1\n', ':2: column alpha'),
    ('', 'empty file'),
    ('Fz,kappa,alpha,gamma,phit,Vx\nnan,0,0,0,0,10\n', 'NaN'),
])
def test_eval_bad_input_is_one_line_and_exit_2(tmp_path, capsys, content, needle):
    inp = tmp_path / 'in.csv'
    inp.write_text(content)
    assert main(['eval', '--tir', str(TIR), '--input', str(inp)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith('pac2002: error:')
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
