"""The 60 s soak (bench/soak_node.py, issue 12): machine-independent contracts only."""


import pytest


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_soak_60s(run_bench):
    proc, res = run_bench('soak_node.py', ['--seconds', '60', '--warmup', '5'], 280)
    assert res is not None, proc.stdout + proc.stderr[-3000:]
    assert res['crash'] is None, (res['crash'], res['stderr_tail'])
    assert proc.returncode == 0, proc.stdout + proc.stderr[-3000:]
    assert res['exit_code'] == 0
    assert not res['traceback'], res['stderr_tail']
    # every request answered as it must be: valid ones accepted, invalid ones rejected
    assert res['unanswered'] <= 2
    assert res['valid_ok'] + res['invalid_rejected'] + res['unanswered'] == (
        res['valid_sent'] + res['invalid_sent'])
    assert res['valid_sent'] >= 100
    assert res['swaps'] >= 1
    # malformed payloads reach the node to the end (the sender never stops delivering) and
    # are rejected (logged, counted); the node published on; stale and recovered
    assert res['malformed_sent'] >= 50
    assert res['unreadable_logged']
    rej = res['rejected_counts']
    half = res['malformed_sent'] / 2.0
    assert rej['first_half'] >= 0.5 * half, rej      # best effort: a few may be dropped
    assert rej['second_half'] >= 0.5 * half, rej
    assert rej['min_per_30s'] >= 0.5 * rej['expected_per_30s'], rej
    assert rej['total'] <= res['malformed_sent'], rej   # the valid feed is never rejected
    assert res['stale_cycles'] >= 4
    assert res['stale_ok'] == res['stale_cycles']
    # no leak: RSS flat once warm (the first samples include lazy imports and caches)
    late = [m for t, m, *_ in res['rss'] if t >= 20.0]
    assert max(late) - late[0] <= 3.0, res['rss']
