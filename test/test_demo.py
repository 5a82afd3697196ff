"""The open-loop demo's maneuver and summary tell the truth (issue 13), without ROS."""

import math

import pytest

from pac2002_ros.demo import WHEELS, Maneuver, ManeuverDriver, summary_lines


@pytest.mark.parametrize('duration', [3.0, 12.0, 30.0])
def test_maneuver_stays_above_the_speed_floor(duration):
    m = Maneuver(duration)
    speeds = [m.body(duration * i / 400)[0] for i in range(401)]
    assert speeds[0] == 20.0
    assert min(speeds) >= m.V_end - 1e-9
    # the floor in `body` is never what holds the speed: the integral alone stays above it
    A, B, C, D = (f * duration for f in (0.25, 0.3, 0.55, 0.6))
    drop = -m.ax_max * ((B - A) / 2 + (C - B) + (D - C) / 2)
    assert 20.0 - drop >= m.V_end - 1e-9
    assert -m.ax_max <= 6.0
    for t in (0.0, 0.5 * duration, duration):
        for u in m.inputs(t).values():
            assert u.Vx > 5.0                 # far above any tire's VXLOW (~1 m/s)
            assert all(math.isfinite(x) for x in (u.Vx, u.Vy, u.omega, u.yaw_rate, u.Fz))


def test_default_maneuver_brakes_to_10_and_rolls_out_straight():
    m = Maneuver(12.0)
    assert m.body(12.0)[0] == pytest.approx(10.0)
    assert m.body(12.0)[1] == 0.0            # straight
    assert m.ax_max == pytest.approx(-10.0 / 3.6)
    assert m.phase(11.0) == 'straight'


def _driver(received: int) -> ManeuverDriver:
    d = ManeuverDriver(Maneuver(12.0), WHEELS)
    for w in WHEELS:
        d.received[w] = received
        d.samples[w] = [(0.0, 10.0, -5.0, 4000.0, 1.0, 0.0, 0.01, 20.0),
                        (1.0, 20.0, -50.0, 3500.0, 2.0, -0.01, 0.02, 10.0)]
    return d


def test_summary_accounts_for_every_step_and_wrench():
    stats = {'steps': 12006, 'published': 9809, 'ticks': 9000, 'rejected': 0, 'clamped': 1,
             'nonfinite': 0, 'errors': 0}
    text = '\n'.join(summary_lines(_driver(9800), stats, 1000.0, 12.5))
    assert '12006 model steps per wheel in 12.50 s' in text
    assert '= 9809 published as wrenches' in text
    assert '+ 2197 integrated without a wrench' in text    # 12006 = 9809 + 2197
    assert '1 gaps longer than max_catchup,' in text
    # a node that counts unpublished and skipped steps itself (stepping.StepClock)
    stats.update(unpublished=2197, skipped=40)
    text = '\n'.join(summary_lines(_driver(9800), stats, 1000.0, 12.5))
    assert '+ 2197 integrated without a wrench' in text
    assert '1 gaps longer than max_catchup (40 grid steps not integrated)' in text
    assert 'received 9800..9800 of the 9809 wrenches per wheel (9..9 ' in text
    assert 'Vx min..max' in text
    assert '10.00..20.00' in text


def test_table_has_a_speed_column():
    d = _driver(1)
    d.t0 = None
    m = d.maneuver
    for w, u in m.inputs(0.0).items():
        d.sent[w] = u
        d.latest[w] = (1.0, 2.0, 3000.0, 0.0, 0.0, 4.0)
    lines = d.table()
    assert 'Vx [m/s]' in lines[0]
    assert '20.0' in lines[1]
