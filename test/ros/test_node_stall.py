"""Stall of the step loop during a live tir_file change (issue 12), in a subprocess.

bench/bench_rebuild_stall.py runs the node (4 wheels, 1 kHz, contact mass, EventsExecutor)
and measures, in the same run, the longest timer-callback interval while a tir_file change
is built and swapped in and the longest in the quiet windows between the changes (the
baseline). Machine-independent contract: a change stalls the loop by at most 3 periods more
than the baseline's worst. Tires used before (``--warm``): the node's part (read, build and
GC off the stepping thread, an O(1) swap). A first-time tire also generates and compiles its
specialised kernels (model/specialize.py), which holds the GIL for milliseconds per
compile(): not covered here (bench prints it; issue 12).
"""

import json
import os
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[2]
BAD_BASELINE = 20.0   # periods: a machine this loaded cannot judge a 3-period contract


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_tir_file_change_stalls_at_most_3_periods_over_the_same_run_baseline(
        ros_context, tmp_path):
    out = tmp_path / 'stall.json'
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_context.get_domain_id()),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.run([sys.executable, str(ROOT / 'bench' / 'bench_rebuild_stall.py'),
                           '--warm', '--no-extras', '--every', '0.5', '--json', str(out)],
                          env=env, cwd=ROOT, capture_output=True, text=True, timeout=220)
    print(proc.stdout)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-3000:]
    res = json.loads(out.read_text())
    assert len(res['changes']) == 8, res
    assert res['frozen_objects'] > 10_000, res   # the start-up heap frozen, as tire_node does
    assert res['baseline_n'] >= 1000, res
    if res['baseline_max'] > BAD_BASELINE:
        pytest.skip(f"baseline max {res['baseline_max']:.1f} periods: machine too loaded")
    assert res['stall_max'] <= res['baseline_max'] + 3.0, res
