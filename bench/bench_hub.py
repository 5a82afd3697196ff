"""Hub-geometry benchmark: cost of model/hub.py per wheel (issue 10).

Prints the median time of one call of ``hub_kinematics_one`` and ``road_wrench_one`` (the
float path, one wheel) and of ``hub_kinematics`` / ``road_wrench`` (numpy) for N = 1, 4, 64
and 10 000 wheels.  Not collected by pytest.  Run: ``python bench/bench_hub.py``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from pac2002_ros.model.hub import (
    hub_kinematics,
    hub_kinematics_one,
    road_wrench,
    road_wrench_one,
)


def median_s(fn, repeat: int = 7, number: int = 200) -> float:
    """Median over `repeat` runs of the mean time of `number` calls of `fn` [s]."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return sorted(times)[len(times) // 2]


def main() -> None:
    """Print the timings."""
    g, psi = 0.03, 0.4
    q = (math.sin(g / 2) * math.cos(psi / 2), -math.sin(g / 2) * math.sin(psi / 2),
         math.cos(g / 2) * math.sin(psi / 2), math.cos(g / 2) * math.cos(psi / 2))
    args = ((1.0, 2.0, 0.33), q, (12.0, 0.4, -0.02), (0.1, 38.0, 0.2), 0.0, 0.344)
    k = hub_kinematics_one(*args)
    t1 = median_s(lambda: hub_kinematics_one(*args), number=5000)
    F1, M1 = (1.0, 2.0, 3.0), (4.0, 5.0, 6.0)
    t2 = median_s(lambda: road_wrench_one(k.axes, k.contact, args[0], F1, M1), number=5000)
    print(f'hub_kinematics_one  {t1 * 1e6:8.2f} µs')
    print(f'road_wrench_one     {t2 * 1e6:8.2f} µs')
    for n in (1, 4, 64, 10_000):
        P, Q, V, W = (np.tile(a, (n, 1)) for a in args[:4])
        kv = hub_kinematics(P, Q, V, W, 0.0, 0.344)
        F = np.tile((1.0, 2.0, 3.0), (n, 1))
        number = 20 if n > 1000 else 500
        tk = median_s(lambda P=P, Q=Q, V=V, W=W: hub_kinematics(P, Q, V, W, 0.0, 0.344),
                      number=number)
        tw = median_s(lambda kv=kv, P=P, F=F: road_wrench(kv.axes, kv.contact, P, F, F),
                      number=number)
        print(f'numpy N={n:<6d}      kinematics {tk * 1e6:10.1f} µs ({tk / n * 1e6:8.3f} µs/wheel)'
              f'  wrench {tw * 1e6:9.1f} µs')


if __name__ == '__main__':
    main()
