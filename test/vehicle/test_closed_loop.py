"""The MuJoCo reference vehicle through the tire node's hub path, in process (issue 11).

Expected values come from outside the closed loop: the linear single-track model built from
``evaluate`` at the static axle loads (vehicle/reference.py), the tire's rolling resistance
from ``evaluate`` (My), kinematics.  Maneuvers are shortened to keep the suite fast.
"""

import math

import numpy as np
import pytest

pytest.importorskip('mujoco')
pytest.importorskip('yaml')

from pac2002_ros.model import evaluate
from pac2002_ros.vehicle import loop
from pac2002_ros.vehicle.config import WHEELS, G, load_vehicle
from pac2002_ros.vehicle.maneuvers import make_maneuver
from pac2002_ros.vehicle.reference import single_track
from pac2002_ros.vehicle.tires import InProcessTires, static_loaded_radius, tire_params

DT = 1e-3


def drive(name, vehicle='sedan', **options):
    car = load_vehicle(vehicle)
    m = make_maneuver(name, **options)
    return loop.run(m, car, InProcessTires(car, DT), DT, label='inprocess'), car, m


@pytest.fixture(scope='module')
def step20():
    """Step steer at 20 m/s, small amplitude (ay about 1.5 m/s²)."""
    return drive('step_steer', v0=20.0, steer=0.012, duration=3.5)


def test_step_steer_settles(step20):
    r, _, _ = step20
    m = r.metrics
    assert 1.0 < m['ay_ss_mps2'] < 2.0
    assert m['final_swing_frac'] < 0.01          # no sustained oscillation in the last 1 s
    assert 0.05 < m['response_time_s'] < 0.5
    assert m['overshoot'] < 0.3
    t, yr = r.log['t'], r.log['yaw_rate']
    late = yr[t > t[-1] - 1.0]
    assert np.all(np.abs(late - late.mean()) < 0.01 * abs(late.mean()))


def test_yaw_rate_gain_matches_single_track(step20):
    r, car, m = step20
    ref = single_track(car).yaw_rate_gain(car, m.v0)
    assert r.metrics['yaw_rate_gain_1ps'] == pytest.approx(ref, rel=0.10)


@pytest.mark.slow
def test_understeer_gradient_matches_single_track():
    """ISO 4138 constant radius (50 m), discrete speeds at ay = 0.4 ... 1.6 m/s² (≤ 2)."""
    r, car, _ = drive('circle', levels=4, ay_min=0.4, ay_max=1.6, hold_s=5.0)
    ref = single_track(car)
    K = r.metrics['understeer_gradient_rad_per_mps2']
    assert r.metrics['ay_max_mps2'] <= 2.0
    assert K > 0.0
    assert K == pytest.approx(ref.K, rel=0.10)


def test_grade_holds_without_creep():
    r, _, _ = drive('grade', duration=12.0)
    m = r.metrics
    assert m['creep_distance_m'] <= 1e-3             # ≤ 1 mm over the last 10 s
    assert m['creep_window_s'] >= 9.9
    # no growing oscillation: the second half moves less than the first
    assert m['speed_max_second_half_mps'] <= m['speed_max_first_half_mps'] + 1e-6
    assert m['roll_back_m'] < 0.0                    # it did feel the grade (rolled back)


def test_mu_split_yaws_to_high_mu_and_stops_between():
    dist = {}
    for label, (left, right) in {'high': (1.0, 1.0), 'low': (0.3, 0.3),
                                 'split': (1.0, 0.3)}.items():
        r, _, _ = drive('mu_split', v0=15.0, decel=5.0, mu_left=left, mu_right=right,
                        duration=8.0)
        assert r.metrics['stopped'] == 1.0, label
        dist[label] = r.metrics
    assert dist['split']['yaw_at_stop_rad'] > 0.01           # toward the left (high μ)
    assert abs(dist['high']['yaw_at_stop_rad']) < 0.01
    assert (dist['high']['stopping_distance_m'] < dist['split']['stopping_distance_m']
            < dist['low']['stopping_distance_m'])


def test_coasting_slows_by_rolling_resistance():
    r, car, _ = drive('coast', v0=20.0, duration=3.0)
    a = r.metrics['mean_accel_mps2']
    v = r.metrics['speed_mean_mps']
    # expected: the tires' rolling-resistance moments My (evaluate, free rolling) over the
    # loaded radii, decelerating the car and the wheels' spin inertia
    F, inertia = 0.0, 0.0
    for w, P in zip(WHEELS, tire_params(car), strict=True):
        Fz = car.static_load(w)
        Rl = static_loaded_radius(P, Fz)
        o = evaluate(P, np.array([Fz]), 0.0, 0.0, Vx=np.array([v]))
        F += float(o.My[0]) / Rl
        inertia += car.wheel_inertia[car.axle(w)] / Rl ** 2
    expected = F / (car.mass + inertia)
    assert a < 0.0
    assert expected < 0.0
    assert a == pytest.approx(expected, rel=0.15)
    assert abs(a) < 0.05 * G                          # nothing but rolling resistance


def test_launch_and_csv(tmp_path):
    r, _, _ = drive('launch', duration=2.0)
    assert r.log['speed'][-1] > 2.0
    assert np.all(np.isfinite(np.column_stack([r.log[c] for c in loop.COLUMNS])))
    path = loop.write_csv(r, tmp_path / 'run.csv', every=10)
    head = path.read_text().splitlines()[0].split(',')
    assert tuple(head) == loop.COLUMNS
    assert head[:8] == ['t', 'x', 'y', 'yaw', 'speed', 'yaw_rate', 'ay', 'steer']
    for w in WHEELS:
        for c in ('Fx', 'Fy', 'Fz', 'kappa', 'alpha'):
            assert f'{w}_{c}' in head


def test_static_ride_height_matches_tire_loads():
    """At rest on a level road the tire loads equal the static axle loads (to 1 %)."""
    r, car, _ = drive('grade', grade=0.0, duration=1.0, settle_s=0.5)
    for w in WHEELS:
        assert r.log[f'{w}_Fz'][-1] == pytest.approx(car.static_load(w), rel=0.01)
        assert math.isfinite(r.log[f'{w}_Fx'][-1])
