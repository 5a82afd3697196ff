"""``vehicle_sim`` command line, in process (no DDS)."""

import csv

import pytest

pytest.importorskip('mujoco')
pytest.importorskip('yaml')

from pac2002_ros import vehicle_sim
from pac2002_ros.vehicle import loop


def test_inprocess_run_writes_csv_plot_and_summary(tmp_path, capsys):
    pytest.importorskip('matplotlib')
    out, png = tmp_path / 'run.csv', tmp_path / 'run.png'
    rc = vehicle_sim.main(['--maneuver', 'step_steer', '--tires', 'inprocess', '--duration',
                           '1.0', '--output', str(out), '--csv-every', '10', '--plot',
                           str(png), '--quiet'])
    assert rc == 0
    text = capsys.readouterr().out
    assert 'yaw_rate_gain_1ps' in text
    assert 'real-time factor' in text
    rows = list(csv.reader(out.open()))
    assert tuple(rows[0]) == loop.COLUMNS
    assert len(rows) == 1 + 100
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize('args', [['--vehicle', 'no_such_car'], ['--set', 'bogus=1']])
def test_bad_input_exits_2(args, capsys):
    assert vehicle_sim.main(['--tires', 'inprocess', '--quiet', *args]) == 2
    assert 'vehicle_sim: error:' in capsys.readouterr().err


def test_van_description_runs():
    from pac2002_ros.vehicle.config import load_vehicle
    from pac2002_ros.vehicle.maneuvers import make_maneuver
    from pac2002_ros.vehicle.tires import InProcessTires

    car = load_vehicle('van')
    r = loop.run(make_maneuver('step_steer', duration=1.5, steer=0.01), car,
                 InProcessTires(car, 1e-3), 1e-3)
    assert car.layout == 'RWD'
    assert car.mass > 2000
    assert r.log['yaw_rate'][-1] > 0.02
