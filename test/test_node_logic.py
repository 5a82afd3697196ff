"""The node's ROS-free logic: stepping.StepClock, liveness.Liveness/Throttle, rebuild.Builder."""

import gc
import sys
import threading
import time

from hypothesis import given, settings
from hypothesis import strategies as st
import pytest

from pac2002_ros.liveness import LIFTED, LIVE, MISSING, STALE, Liveness, Throttle
from pac2002_ros.rebuild import Builder, freeze_heap
from pac2002_ros.stepping import STEP_COUNTERS, StepClock

H = 1_000_000     # 1 kHz [ns]
T = 50 * 10**9


def run(clock: StepClock, now: int) -> list[int]:
    """One tick at `now`: the stamps of the published steps (committed)."""
    tick = clock.tick(now)
    stamps = [tick.t0_ns + k * clock.period_ns for k in range(1, tick.n + 1)
              if k in tick.publish]
    clock.stats['published'] += len(stamps)
    clock.commit(tick)
    return stamps


# ----------------------------------------------------------------- StepClock

def test_first_tick_is_one_step_ending_at_the_clock():
    c = StepClock(H, 100 * H)
    tick = c.tick(T)
    assert (tick.n, tick.t0_ns, tick.first, list(tick.publish)) == (1, T - H, True, [1])
    assert c.t_model_ns is None          # nothing committed before the steps ran
    c.commit(tick)
    assert c.t_model_ns == T
    assert c.tick(T + H).first is False


def test_late_tick_catches_up_with_every_step_on_the_grid():
    c = StepClock(H, 100 * H)
    run(c, T)
    assert run(c, T + H) == [T + H]
    # 3.4 periods late: 3 sub-steps (rounded to the nearest), all published, on the grid
    assert run(c, T + H + 3_400_000) == [T + 2 * H, T + 3 * H, T + 4 * H]
    # 2.5 periods: rounds up, the model may lead the clock by at most half a period
    assert run(c, T + 4 * H + 2_500_000) == [T + 5 * H, T + 6 * H, T + 7 * H]
    assert c.t_model_ns == T + 7 * H
    st = c.stats
    assert (st['ticks'], st['steps'], st['unpublished']) == (4, 8, 0)


def test_early_tick_does_nothing_and_small_jitter_back_is_not_a_jump():
    c = StepClock(H, 100 * H)
    run(c, T)
    tick = c.tick(T - H // 2)
    assert (tick.n, tick.jump_back_ns) == (0, 0)
    assert c.t_model_ns == T
    assert c.stats['jumps_back'] == 0


def test_clamped_gap_integrates_max_catchup_and_publishes_its_last_step():
    c = StepClock(H, 5 * H)
    run(c, T)
    tick = c.tick(T + 100 * H)
    assert (tick.n, tick.skipped, list(tick.publish)) == (5, 95, [5])
    assert tick.t0_ns == T + 95 * H
    c.stats['published'] += 1
    c.commit(tick)
    st = c.stats
    assert (st['clamped'], st['skipped'], st['unpublished'], c.t_model_ns) == (
        1, 95, 4, T + 100 * H)


def test_clamped_gap_off_the_grid_keeps_the_grid():
    c = StepClock(H, 5 * H)
    run(c, T)
    tick = c.tick(T + 100 * H + H // 3)       # a pause that ends between two grid points
    assert (tick.n, tick.skipped) == (5, 95)
    assert tick.t0_ns == T + 95 * H           # whole periods skipped, not re-anchored
    c.commit(tick)
    assert c.t_model_ns == T + 100 * H


def test_jump_back_re_anchors_without_a_step():
    c = StepClock(H, 100 * H)
    run(c, T)
    tick = c.tick(T - 10 * H)
    assert (tick.n, tick.jump_back_ns) == (0, 10 * H)
    assert c.t_model_ns == T - 10 * H
    assert c.stats['jumps_back'] == 1
    assert run(c, T - 9 * H) == [T - 9 * H]


def test_wrench_decimation_publishes_every_nth_step_of_the_count():
    c = StepClock(H, 100 * H, wrench_decimation=3)
    stamps = run(c, T)                           # step 1
    for k in (1, 2, 5, 1, 3):                    # steps 2, 3..4, 5..9, 10, 11..13
        stamps += run(c, c.t_model_ns + k * H)
    anchor = T - H
    assert stamps == [anchor + s * H for s in (3, 6, 9, 12)]
    st = c.stats
    assert st['steps'] == 13
    assert st['published'] == 4
    assert st['unpublished'] == 9
    with pytest.raises(ValueError, match='wrench_decimation'):
        c.wrench_decimation = 0


def test_live_settings_and_bad_period():
    c = StepClock(H, 100 * H)
    c.max_catchup_ns = 0          # at least one step per tick
    run(c, T)
    assert c.tick(T + 50 * H).n == 1
    with pytest.raises(ValueError, match='period_ns'):
        StepClock(0, H)
    stats = {}
    StepClock(H, H, stats)
    assert set(STEP_COUNTERS) <= set(stats)


@given(advances=st.lists(st.integers(-30 * H, 300 * H), min_size=1, max_size=60),
       dec=st.integers(1, 7), n_max=st.integers(1, 50))
@settings(max_examples=300, deadline=None)
def test_step_clock_invariants(advances, dec, n_max):
    c = StepClock(H, n_max * H, wrench_decimation=dec)
    now = T
    last = None
    run(c, now)
    for a in advances:
        now += a
        before = c.t_model_ns
        anchors = c.stats['jumps_back']
        stamps = run(c, now)
        st = c.stats
        on_grid = anchors == st['jumps_back']   # else re-anchored at the clock (clamps keep it)
        assert st['steps'] == st['published'] + st['unpublished']
        # caught up: at most half a period behind, less than one ahead (>= 1 step a tick)
        assert -H <= now - c.t_model_ns <= H // 2
        for s in stamps:   # in order, on the grid of the last anchor, never after the model
            assert last is None or s > last or st['jumps_back']
            assert s <= c.t_model_ns
            assert not on_grid or (s - before) % H == 0
            last = s


# ----------------------------------------------------------------- Liveness

def test_classify():
    k = Liveness.classify
    assert k(T, H, 0, T, True) == MISSING
    assert k(T, H, T, 0, True) == MISSING
    assert k(T, H, T - 2 * H, T, True) == STALE
    assert k(T, H, T, T - 2 * H, True) == STALE
    assert k(T, 0, 1, 1, True) == LIVE            # no timeout: never stale
    assert k(T, H, T, T, False) == LIFTED


def test_update_reports_changes_and_resets_only_when_stepping_starts_or_stops():
    lv = Liveness(2)
    stepping = lv.stepping
    assert lv.update(T, H, [0, 0], [0, 0], [True, True]) == []
    (c,) = lv.update(T, H, [T, 0], [T, 0], [True, True])
    assert (c.i, c.old, c.new, c.reset) == (0, MISSING, LIVE, True)
    (c,) = lv.update(T, H, [T, 0], [T, 0], [False, True])
    assert (c.old, c.new, c.reset) == (LIVE, LIFTED, False)    # states kept on a hop
    (c,) = lv.update(T + 5 * H, H, [T, 0], [T, 0], [False, True])
    assert (c.old, c.new, c.reset) == (LIFTED, STALE, True)
    (c,) = lv.update(T + 5 * H, H, [T + 5 * H, 0], [T + 5 * H, 0], [True, True])
    assert (c.new, c.reset) == (LIVE, True)
    assert lv.stepping is stepping
    assert stepping == [True, False]
    lv.reset()
    assert lv.stepping is stepping
    assert stepping == [False, False]
    assert lv.state == [MISSING, MISSING]


def test_throttle():
    now = [0.0]
    th = Throttle(5.0, clock=lambda: now[0])
    assert th('a') == 1
    assert th('a') == 0
    assert th('a') == 0
    assert th('b') == 1
    now[0] = 5.0
    assert th('a') == 3      # this one and the two dropped
    assert th('a') == 0


# ----------------------------------------------------------------- Builder

def wait(pred, timeout_s=10.0):
    end = time.monotonic() + timeout_s
    while not pred():
        assert time.monotonic() < end, 'timed out'
        time.sleep(0.002)


def test_builder_runs_off_the_calling_thread():
    b = Builder()
    try:
        assert b.take() is None
        b.submit('x', lambda: threading.get_ident())
        assert b.busy
        wait(lambda: b.ready)
        done = b.take()
        assert done.tag == 'x'
        assert done.error is None
        assert done.result != threading.get_ident()
        assert not b.ready
        assert not b.busy
        assert b.take() is None
    finally:
        b.close(5.0)


def test_builder_newest_request_wins_and_errors_are_reported():
    b = Builder()
    release = threading.Event()
    try:
        b.submit(1, lambda: release.wait(5.0) and 'first')
        time.sleep(0.05)
        b.submit(2, lambda: 'second')
        release.set()
        wait(lambda: b.ready)
        done = b.take()
        assert (done.tag, done.result) == (2, 'second')
        b.submit(3, lambda: 1 / 0)
        wait(lambda: b.ready)
        done = b.take()
        assert done.tag == 3
        assert isinstance(done.error, ZeroDivisionError)
        b.submit(4, lambda: time.sleep(0.05) or 'late')
        b.cancel()
        time.sleep(0.2)
        assert not b.ready
        assert b.take() is None
    finally:
        b.close(5.0)


def test_builder_restores_switch_interval_and_collector():
    before = sys.getswitchinterval()
    seen = []
    b = Builder(switch_interval_s=1e-4, pause_gc=True)
    try:
        b.submit(0, lambda: seen.append((sys.getswitchinterval(), gc.isenabled())))
        wait(lambda: b.ready)
        b.take()
        assert seen == [(pytest.approx(1e-4), False)]
        assert sys.getswitchinterval() == before
        assert gc.isenabled()
    finally:
        b.close(5.0)
    b.submit(1, lambda: 1)   # closed: ignored
    assert not b.busy


def test_freeze_heap_takes_the_start_up_heap_out_of_full_collections():
    """After freeze_heap, a full collection no longer traverses the objects alive before."""
    keep = [[i] for i in range(200_000)]   # a start-up heap: many long-lived containers

    def full_gc_s() -> float:
        best = float('inf')
        for _ in range(3):
            t = time.perf_counter()
            gc.collect()
            best = min(best, time.perf_counter() - t)
        return best
    before = full_gc_s()
    try:
        n = freeze_heap()
        assert n == gc.get_freeze_count() >= len(keep)
        after = full_gc_s()
        assert after < before / 5.0, (before, after)   # same run: a ratio, not a duration
    finally:
        gc.unfreeze()
    del keep
