"""Closed loop over DDS in lock-step equals the in-process run (issue 11 determinism)."""

import numpy as np
import pytest

pytest.importorskip('mujoco')
pytest.importorskip('yaml')

from pac2002_ros.rebuild import freeze_heap
from pac2002_ros.vehicle import loop
from pac2002_ros.vehicle.config import load_vehicle
from pac2002_ros.vehicle.maneuvers import make_maneuver
from pac2002_ros.vehicle.tires import InProcessTires
from pac2002_ros.vehicle_sim import DdsTires

DT = 1e-3


def _both(domain_id, name, **options):
    car = load_vehicle('sedan')
    ref = loop.run(make_maneuver(name, **options), car, InProcessTires(car, DT), DT)
    tires = DdsTires(car, DT, timeout_s=20.0, domain_id=domain_id)
    try:
        dds = loop.run(make_maneuver(name, **options), car, tires, DT)
    finally:
        tires.close()
    return ref, dds


def _assert_equal_logs(ref, dds, tol=1e-9):
    assert dds.steps == ref.steps
    for c in loop.COLUMNS:
        a, b = ref.log[c], dds.log[c]
        err = np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a)))
        assert err <= tol, f'{c}: DDS and in-process differ by {err:.3g}'


@pytest.mark.timeout(240)
def test_step_steer_dds_lockstep_equals_inprocess(ros_context):
    ref, dds = _both(ros_context.get_domain_id(), 'step_steer', duration=2.0, steer=0.02)
    assert abs(ref.log['yaw_rate'][-1]) > 0.05          # it did turn
    _assert_equal_logs(ref, dds)


@pytest.mark.timeout(240)
def test_mu_split_set_parameters_over_dds_equals_inprocess(ros_context):
    ref, dds = _both(ros_context.get_domain_id(), 'mu_split', v0=6.0, decel=5.0, duration=1.2)
    assert ref.log['yaw'][-1] > 0.0                      # toward the high-μ side
    _assert_equal_logs(ref, dds)


@pytest.mark.timeout(120)
def test_realtime_mode_runs_and_stays_finite(ros_context):
    """Free running on wall time: no lock-step, latest wrenches; a smoke test."""
    car = load_vehicle('sedan')
    tires = DdsTires(car, DT, realtime=True, timeout_s=20.0,
                     domain_id=ros_context.get_domain_id())
    # as vehicle_sim's main: no full GC pass over the start-up heap while free running (late
    # in the suite that heap is the whole test session's: one pass stalled the node 0.23 s,
    # the car ran on a stale wrench and was thrown off the road)
    freeze_heap()
    try:
        r = loop.run(make_maneuver('coast', duration=1.3), car, tires, DT)
    finally:
        tires.close()
    assert r.steps == 1300
    assert all(np.all(np.isfinite(r.log[c])) for c in loop.COLUMNS)
    # the node's loads hold the car: over the second half of the run (a single late sample
    # may catch a wheel in a bounce, which free running on a loaded machine allows), the
    # four wheels carry about the car's weight
    half = slice(r.steps // 2, None)
    total = sum(r.log[f'{w}_Fz'][half] for w in ('fl', 'fr', 'rl', 'rr'))
    weight = car.mass * 9.81
    assert 0.5 * weight < float(np.median(total)) < 1.5 * weight, np.median(total)
