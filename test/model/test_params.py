"""Key table, defaults (spec §2.6), FITTYP policy (§2.4), TireParams, check_scaling."""

import dataclasses
import logging
import math
from pathlib import Path
import re

import pytest

from pac2002_ros.errors import ParamError
from pac2002_ros.model import SCALING_NAMES, TireParams, check_scaling, parse_tir, read_tir
from pac2002_ros.model.keys import DIMENSIONS, KEY_BY_NAME, KEYS, SECTION_ORDER, TABLES

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / 'test' / 'data' / 'tir'
SHARED_SIX = ('pac2002_235_60R16', 'HMMWV_Pac02Tire', 'mf_185_80R14',
              '335_65R22_5_G275MSA_60psi', 'MagicFormula52_Parameters', 'suv_Pac02Tire')

MINI = """[UNITS]
LENGTH = 'meter'
FORCE = 'newton'
ANGLE = 'radian'
MASS = 'kg'
TIME = 'second'
[MODEL]
PROPERTY_FILE_FORMAT = 'PAC2002'
[DIMENSION]
UNLOADED_RADIUS = 0.3
[VERTICAL]
FNOMIN = 4000
"""

# ------------------------------------------------------------------ the key table

def test_key_table_is_consistent():
    assert len(KEY_BY_NAME) == len(KEYS)
    for k in KEYS:
        assert k.name == k.name.upper()
        assert re.fullmatch(r'[A-Z][A-Z0-9_]*', k.name)
        assert k.dimension in DIMENSIONS, k
        assert k.section in SECTION_ORDER, k
        assert k.kind in ('float', 'int', 'str'), k
        assert isinstance(k.default, {'float': float, 'int': int, 'str': str}[k.kind]), k
        assert k.description, k
    assert not set(TABLES) & set(KEY_BY_NAME)


def test_every_numeric_key_of_the_shared_files_is_known():
    for name in SHARED_SIX:
        text = (DATA / f'{name}.tir').read_text(encoding='latin-1')
        for m in re.finditer(r'^\s*([A-Za-z_0-9]+)\s*=\s*([-+.\d][^\s$]*)', text, re.M):
            assert m.group(1).upper() in KEY_BY_NAME, (name, m.group(1))


# spec §2.6, transcribed by hand (value, bold)
SPEC_26 = {
    'LONGVL': 16.7, 'VXLOW': 1.0, 'UNLOADED_RADIUS': 0.3135, 'WIDTH': 0.205,
    'ASPECT_RATIO': 0.6, 'RIM_RADIUS': 0.1905, 'RIM_WIDTH': 0.152, 'INFLPRES': 220000.0,
    'NOMPRES': 220000.0, 'PRESMIN': 10000.0, 'PRESMAX': 1e6, 'FNOMIN': 4000.0,
    'VERTICAL_STIFFNESS': 200000.0, 'VERTICAL_DAMPING': 50.0, 'BREFF': 8.4, 'DREFF': 0.27,
    'FREFF': 0.07, 'Q_RE0': 1.0, 'Q_V1': 0.0, 'Q_V2': 0.0, 'Q_FZ2': 1e-4, 'Q_FCX': 0.0,
    'Q_FCY': 0.0, 'PFZ1': 0.0, 'BOTTOM_OFFST': 0.01, 'BOTTOM_STIFF': 2e6,
    'LONGITUDINAL_STIFFNESS': 300000.0, 'LATERAL_STIFFNESS': 100000.0, 'YAW_STIFFNESS': 5000.0,
    'FREQ_LONG': 80.0, 'FREQ_LAT': 40.0, 'FREQ_YAW': 50.0, 'FREQ_WINDUP': 70.0,
    'DAMP_LONG': 0.04, 'DAMP_LAT': 0.04, 'DAMP_YAW': 0.04, 'DAMP_WINDUP': 0.04,
    'DAMP_RESIDUAL': 0.002, 'DAMP_VLOW': 0.001, 'MASS': 9.3, 'IXX': 0.391, 'IYY': 0.736,
    'BELT_MASS': 7.0, 'BELT_IXX': 0.34, 'BELT_IYY': 0.6, 'GRAVITY': -9.81, 'Q_RA1': 0.5,
    'Q_RA2': 1.0, 'Q_RB1': 1.0, 'Q_RB2': -1.0, 'Q_A1': 0.0, 'Q_A2': 0.0, 'FZMIN': 100.0,
    'FZMAX': 10000.0, 'KPUMIN': -1.5, 'KPUMAX': 1.5, 'ALPMIN': -1.5, 'ALPMAX': 1.5,
    'CAMMIN': -0.175, 'CAMMAX': 0.175, 'PCX1': 1.65, 'PDX1': 1.3, 'PDX2': -0.15, 'PKX1': 20.0,
    'RBX1': 20.0, 'RBX2': 15.0, 'RCX1': 1.0, 'PCY1': 1.3, 'PDY1': 1.1, 'PDY2': -0.15,
    'PKY1': -20.0, 'PKY2': 1.0, 'PKY4': 2.0, 'PKY6': -1.0, 'RBY1': 10.0, 'RBY2': 10.0,
    'RCY1': 1.0, 'RVY4': 20.0, 'RVY5': 2.0, 'RVY6': 10.0, 'QSY1': 0.01, 'QSY7': 0.85,
    'QSY8': -0.4, 'QBZ1': 10.0, 'QBZ9': 10.0, 'QCZ1': 1.1, 'QDZ1': 0.12, 'QDZ8': -0.05,
    'PDXP1': 0.4, 'PKYP1': 1.0, 'PDYP1': 0.4, 'PHYP1': 1.0, 'PHYP2': 0.15, 'PHYP4': -4.0,
    'PECP1': 0.5, 'QDTP1': 10.0, 'QCRP1': 0.2, 'QCRP2': 0.1, 'QBRP1': 0.1, 'QDRP1': 1.0,
    # the two spec-decision exceptions
    'QSY3': 0.0, 'QSY4': 0.0, **{f'QSX{i}': 0.0 for i in range(4, 15)},
}
ZERO_26 = ('PDX3 PEX1 PEX2 PEX3 PEX4 PKX2 PKX3 PHX1 PHX2 PVX1 PVX2 PPX1 PPX2 PPX3 PPX4 RBX3 '
           'REX1 REX2 RHX1 PTX1 PTX2 PTX3 QSX1 QSX2 QSX3 PPMX1 PDY3 PEY1 PEY2 PEY3 PEY4 PEY5 '
           'PKY3 PKY5 PKY7 PHY1 PHY2 PHY3 PVY1 PVY2 PVY3 PVY4 PPY1 PPY2 PPY3 PPY4 PPY5 RBY3 '
           'RBY4 REY1 REY2 RHY1 RHY2 RVY1 RVY2 RVY3 PTY1 PTY2 QSY2 QSY5 QSY6 QBZ2 QBZ3 QBZ4 '
           'QBZ5 QBZ10 QDZ2 QDZ3 QDZ4 QDZ6 QDZ7 QDZ9 QDZ10 QDZ11 QEZ1 QEZ2 QEZ3 QEZ4 QEZ5 QHZ1 '
           'QHZ2 QHZ3 QHZ4 PPZ1 PPZ2 SSZ1 SSZ2 SSZ3 SSZ4 PCFX1 PCFX2 PCFX3 PCFY1 PCFY2 PCFY3 '
           'PDXP2 PDXP3 PDYP2 PDYP3 PDYP4 PHYP3 PECP2').split()
BOLD = {'Q_FZ2', 'LONGITUDINAL_STIFFNESS', 'LATERAL_STIFFNESS', 'Q_A1', 'Q_A2', 'PKY4',
        'RVY4', 'RVY5', 'RVY6', 'QSY1', 'QDZ8'}
ONE_26 = ('LFZO LCX LMUX LEX LKX LHX LVX LCY LMUY LEY LKY LHY LVY LTR LRES LXAL LYKA LVYKA LS '
          'LKYC LKZC LVMX LMX LMY LMP LSGKP LSGAL').split()


@pytest.mark.parametrize('name', sorted({*SPEC_26, *ZERO_26, *ONE_26}))
def test_defaults_follow_spec_26(name):
    expect = SPEC_26.get(name, 1.0 if name in ONE_26 else 0.0)
    assert KEY_BY_NAME[name].default == expect
    assert KEY_BY_NAME[name].non_neutral == (name in BOLD)


def test_only_the_bold_defaults_are_non_neutral():
    assert {k.name for k in KEYS if k.non_neutral} == BOLD


def test_scaling_names():
    required = ('LFZO LCX LMUX LEX LKX LHX LVX LGAX LCY LMUY LEY LKY LHY LVY LGAY LTR LRES LGAZ '
                'LXAL LYKA LVYKA LS LSGKP LSGAL LGYR LMX LVMX LMY LKYC LKZC LMP LMUV LCZ LKG '
                'LIP').split()
    assert set(required) <= set(SCALING_NAMES)
    assert all(n.startswith('L') for n in SCALING_NAMES)
    assert KEY_BY_NAME['LMUV'].default == 0.0          # neutral: no slip-speed decay


def test_adams_names_are_separate_fields():
    p = parse_tir(MINI + 'QFZ1 = 12\nQ_FZ2 = 0.5\nQV1 = 0.1\nTIRE_MASS = 11\n'
                  '[TIRE_CONDITIONS]\nIP = 250000\n')
    assert (p.QFZ1, p.Q_FZ1) == (12.0, 0.0)
    assert (p.Q_FZ2, p.QFZ2) == (0.5, 0.0)
    assert (p.QV1, p.Q_V1) == (0.1, 0.0)
    assert (p.TIRE_MASS, p.MASS) == (11.0, 9.3)
    assert (p.IP, p.INFLPRES) == (250000.0, 220000.0)


# ------------------------------------------------------------------ defaults and warnings

def test_absent_keys_take_defaults_and_are_listed():
    p = parse_tir(MINI)
    assert p.QSY3 == 0.0
    assert p.QSX6 == 0.0
    assert p.PKY4 == 2.0
    assert p.LMUY == 1.0
    assert {'QSY3', 'QSX6', 'PKY4', 'LMUY', 'TYRESIDE', 'FITTYP'} <= set(p.defaults_used)
    assert 'FNOMIN' not in p.defaults_used
    assert p.TYRESIDE == 'LEFT'
    assert p.USE_MODE == 4


def test_one_warning_lists_the_non_neutral_defaults(caplog, monkeypatch):
    from pac2002_ros.model import params as params_module

    monkeypatch.setattr(params_module, '_LOGGED', set())
    with caplog.at_level(logging.WARNING, logger='pac2002_ros'):
        p = parse_tir(MINI + 'Q_FZ2 = 0.0\n[ROLLING_COEFFICIENTS]\nQSY1 = 0.0\n', 'w.tir')
    texts = [r.getMessage() for r in caplog.records if 'non-neutral' in r.getMessage()]
    assert len(texts) == 1
    assert texts[0].startswith('w.tir: ')
    for name in ('PKY4', 'RVY4', 'RVY5', 'RVY6', 'QDZ8', 'Q_A1', 'Q_A2',
                 'LONGITUDINAL_STIFFNESS', 'LATERAL_STIFFNESS'):
        assert name in texts[0]
    assert 'Q_FZ2' not in texts[0]
    assert 'QSY1' not in texts[0]
    assert 'QSY3' not in texts[0]
    assert 'QSX4' not in texts[0]
    assert sum('non-neutral' in w for w in p.warnings) == 1


def test_warnings_are_logged_once_per_file_and_process(caplog, monkeypatch):
    from pac2002_ros.model import params as params_module

    monkeypatch.setattr(params_module, '_LOGGED', set())
    with caplog.at_level(logging.WARNING, logger='pac2002_ros'):
        p = read_tir(DATA / 'HMMWV_Pac02Tire.tir')
        read_tir(DATA / 'HMMWV_Pac02Tire.tir')       # a re-read logs nothing
    assert len(caplog.records) == len(p.warnings) >= 2
    assert len({r.getMessage() for r in caplog.records}) == len(caplog.records)
    assert all(r.getMessage().startswith('HMMWV_Pac02Tire.tir: ') for r in caplog.records)
    assert all(len(r.getMessage()) < 200 for r in caplog.records)
    assert read_tir(DATA / 'HMMWV_Pac02Tire.tir').warnings == p.warnings   # still kept


def test_tyreside_upper_case():
    p = parse_tir(MINI.replace('[DIMENSION]', "TYRESIDE = 'right'\n[DIMENSION]"))
    assert p.TYRESIDE == 'RIGHT'


# ------------------------------------------------------------------ FITTYP (spec §2.4)

@pytest.mark.parametrize(('line', 'fittyp', 'warns'), [
    ('FITTYP = 6', 6, False), ('FITTYP = 21', 21, False), ('FITTYP = 6.0', 6, False),
    ('FITTYP = 5', 5, True), ('', 6, True),
])
def test_fittyp_accepted(line, fittyp, warns):
    p = parse_tir(MINI.replace('[DIMENSION]', f'{line}\n[DIMENSION]'))
    assert p.FITTYP == fittyp
    assert any('FITTYP' in w for w in p.warnings) == warns


@pytest.mark.parametrize('fmt', ["'MF_05'", "'pac2002'"])
def test_fittyp_absent_with_mf05_or_lower_case(fmt):
    assert parse_tir(MINI.replace("'PAC2002'", fmt)).FITTYP == 6


# ------------------------------------------------------------------ TireParams

def test_tire_params_is_frozen_slotted_and_replaceable():
    p = read_tir(DATA / 'pac2002_235_60R16.tir')
    assert isinstance(p, TireParams)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.LMUY = 0.5
    assert not hasattr(p, '__dict__')
    q = dataclasses.replace(p, LMUY=0.5)
    assert q.LMUY == 0.5
    assert p.LMUY == 1.0
    assert q.PKY1 == p.PKY1
    assert q != p


def test_all_float_fields_are_finite_floats():
    for name in SHARED_SIX:
        p = read_tir(DATA / f'{name}.tir')
        for k in KEYS:
            v = getattr(p, k.name)
            if k.kind == 'float':
                assert type(v) is float, (name, k.name)
                assert math.isfinite(v), (name, k.name)


def test_default_tire_construction():
    p = TireParams()
    assert p.FNOMIN == 4000.0
    assert p.SHAPE == ()
    assert p.extra == ()


# ------------------------------------------------------------------ check_scaling

@pytest.mark.parametrize(('name', 'value', 'expect'), [
    ('LMUY', 0.5, 0.5), ('LMUY', 1, 1.0), ('LFZO', 0, 0.0), ('LKY', 2.5, 2.5),
    ('LMUV', 0.0, 0.0),
])
def test_check_scaling_ok(name, value, expect):
    got = check_scaling(name, value)
    assert got == expect
    assert type(got) is float


@pytest.mark.parametrize(('name', 'value', 'reason'), [
    ('LMUY', -0.1, '>= 0'), ('LMUY', math.nan, 'finite'), ('LMUY', math.inf, 'finite'),
    ('LMUY', '1', 'number'), ('LMUY', True, 'number'), ('LMUY', None, 'number'),
    ('PKY1', 1.0, 'not a scale factor'), ('lmuy', 1.0, 'not a scale factor'),
])
def test_check_scaling_rejects(name, value, reason):
    with pytest.raises(ParamError) as err:
        check_scaling(name, value)
    assert (err.value.name, err.value.reason.count(reason) > 0) == (name, True)
    assert name in str(err.value)
