"""Generic start values: physically plausible, own numbers, template data preserved."""

import dataclasses

import pytest

from pac2002_ros.fit.generic import GENERIC, generic_kind, generic_start, generic_values

SHARED = ('pac2002_235_60R16', 'HMMWV_Pac02Tire', 'mf_185_80R14', 'suv_Pac02Tire',
          '335_65R22_5_G275MSA_60psi', 'MagicFormula52_Parameters')


def test_kind_by_nominal_load(load_tire):
    assert generic_kind(load_tire('pac2002_235_60R16')) == 'car'       # 4850 N
    assert generic_kind(load_tire('HMMWV_Pac02Tire')) == 'truck'       # 35 kN
    with pytest.raises(ValueError, match='generic kind'):
        generic_values(load_tire('HMMWV_Pac02Tire'), 'bus')


@pytest.mark.parametrize('kind', ['car', 'truck'])
def test_plausible_magnitudes(kind):
    g = GENERIC[kind]
    assert 0.6 <= g['PDX1'] <= 1.5
    assert 0.6 <= g['PDY1'] <= 1.5
    assert 1.0 < g['PCX1'] < 2.0
    assert 1.0 < g['PCY1'] < 2.0
    assert g['PKY1'] < 0.0 < g['PKX1']                                  # ISO-W signs
    assert g['PKY2'] > 0.0
    assert g['QBZ1'] > 0.0
    assert g['QDZ1'] > 0.0
    t = 0.3 * g['QDZ1']                     # trail [m] of a 0.3 m tire: 1..5 cm
    assert 0.01 <= t <= 0.05


def test_template_data_kept_and_scaling_reset(load_tire):
    t = load_tire('HMMWV_Pac02Tire')                  # LFZO = 0.58 in the file
    g = generic_start(t)
    for name in ('FNOMIN', 'UNLOADED_RADIUS', 'VERTICAL_STIFFNESS', 'FZMAX', 'PTX1', 'PTY1',
                 'LONGVL'):
        assert getattr(g, name) == getattr(t, name), name
    assert g.LFZO == 1.0
    assert g.LMUY == 1.0
    assert g.PKY1 == GENERIC['truck']['PKY1']


@pytest.mark.parametrize('name', SHARED)
def test_not_a_copy_of_a_shared_tire(load_tire, name):
    p = load_tire(name)
    g = generic_values(p)
    coefs = [k for k in g if k[0] in 'PQRS' and not k.startswith('PP') and g[k] != 0.0]
    same = [k for k in coefs if getattr(p, k) == g[k]]
    assert len(same) <= 0.25 * len(coefs), same
    assert dataclasses.replace(p, **g) != p
