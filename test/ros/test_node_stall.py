"""Stall of the step loop during a live tir_file change (issue 12), in a subprocess.

bench/bench_rebuild_stall.py runs the node (4 wheels, 1 kHz, contact mass, EventsExecutor)
and measures, in the same run, the longest timer-callback interval while a tir_file change
is built and swapped in and the longest in the quiet windows between the changes (the
baseline). Machine-independent contract: a change stalls the loop by at most 3 periods more
than the baseline's worst. Tires used before (``--warm``): the node's part (read, build and
GC off the stepping thread, an O(1) swap). A first-time tire (bench_rebuild_stall without
``--warm``) costs the same with the compiled step: no per-tyre kernels, numba compiles in a
child process (wheels.build_model); the bench prints it.
"""

import pytest

BAD_BASELINE = 20.0   # periods: a machine this loaded cannot judge a 3-period contract


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_tir_file_change_stalls_at_most_3_periods_over_the_same_run_baseline(run_bench):
    proc, res = run_bench('bench_rebuild_stall.py', ['--warm', '--no-extras', '--every', '0.5'],
                          220)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-3000:]
    assert len(res['changes']) == 8, res
    assert res['frozen_objects'] > 10_000, res   # the start-up heap frozen, as tire_node does
    assert res['baseline_n'] >= 1000, res
    if res['baseline_max'] > BAD_BASELINE:
        pytest.skip(f"baseline max {res['baseline_max']:.1f} periods: machine too loaded")
    assert res['stall_max'] <= res['baseline_max'] + 3.0, res
