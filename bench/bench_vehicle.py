"""Real-time factor of the closed loop (MuJoCo vehicle <-> PAC2002 tires) at 1 kHz.

    python bench/bench_vehicle.py [--duration 3] [--rate-hz 1000] [--skip-dds]

Runs the step steer (sedan) in process and over DDS in lock-step (vehicle_sim.DdsTires: the
tire node on its own executor thread in this process) and prints, per mode, the simulated
time over the wall time and the CPU time of this process (user + system; the DDS run has
one process holding both nodes: the tire node's executor thread, the simulator node's
executor thread and the rest are shown apart), and MuJoCo's share of a step.  Targets on the
project's 2-core machine (issue 11): in-process >= 2x real time, DDS >= 0.5x.  Numbers mean
something only on an otherwise idle machine.
"""

import argparse
import os
import resource
import time

from pac2002_ros.vehicle import loop
from pac2002_ros.vehicle.config import load_vehicle
from pac2002_ros.vehicle.maneuvers import make_maneuver
from pac2002_ros.vehicle.tires import InProcessTires


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _thread_cpu(tid: int) -> float:
    """CPU time [s] of one thread of this process (Linux /proc; 0 elsewhere)."""
    try:
        with open(f'/proc/self/task/{tid}/stat', encoding='ascii') as f:
            fields = f.read().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
    except (OSError, ValueError, IndexError):
        return 0.0


def _run(label: str, car, tires, dt: float, duration: float) -> None:
    threads = getattr(tires, 'threads', {})
    t0 = {n: _thread_cpu(tid) for n, tid in threads.items()}
    c0, w0 = _cpu(), time.perf_counter()
    r = loop.run(make_maneuver('step_steer', duration=duration), car, tires, dt, label=label)
    wall, cpu = time.perf_counter() - w0, _cpu() - c0
    print(f'{label:<22} {r.steps:6d} steps  loop {r.wall_s:7.2f} s  real-time factor '
          f'{r.real_time_factor:6.2f}  CPU {cpu:7.2f} s ({100 * cpu / wall:5.1f} % of one core)'
          f'  per step {1e6 * r.wall_s / r.steps:7.1f} µs')
    rest = cpu
    for n, tid in threads.items():
        c = _thread_cpu(tid) - t0[n]
        rest -= c
        print(f'    thread {n:<12} CPU {c:7.2f} s ({100 * c / wall:5.1f} % of one core)')
    if threads:
        print(f'    {"the rest (MuJoCo, driver, publishing, DDS threads)":<40} CPU {rest:7.2f} s '
              f'({100 * rest / wall:5.1f} %)')


def _mujoco_only(car, dt: float, n: int) -> float:
    plant, _ = loop.build_plant(car, make_maneuver('coast'), dt)
    zero = [(0.0,) * 6] * 4
    t0 = time.perf_counter()
    for _ in range(n):
        plant.odometry()
        plant.apply(zero)
        plant.step()
    return (time.perf_counter() - t0) / n


def main() -> None:
    """Print the benchmark."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--duration', type=float, default=3.0, help='simulated seconds per run')
    p.add_argument('--rate-hz', type=float, default=1000.0)
    p.add_argument('--vehicle', default='sedan')
    p.add_argument('--skip-dds', action='store_true')
    opts = p.parse_args()
    dt = 1.0 / opts.rate_hz
    car = load_vehicle(opts.vehicle)
    print(f'closed loop, {opts.vehicle}, step steer, {opts.rate_hz:g} Hz, '
          f'{opts.duration:g} s simulated; {os.cpu_count()} CPUs')
    print(f'MuJoCo step + odometry alone: {1e6 * _mujoco_only(car, dt, 2000):7.1f} µs per step')
    _run('in process', car, InProcessTires(car, dt), dt, opts.duration)
    if not opts.skip_dds:
        os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        from pac2002_ros.vehicle_sim import DdsTires

        tires = DdsTires(car, dt, timeout_s=30.0)
        try:
            _run('DDS lock-step', car, tires, dt, opts.duration)
        finally:
            tires.close()


if __name__ == '__main__':
    main()
