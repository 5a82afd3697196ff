"""The tire node's process: executor, spin loop, signals and the ``tire_node`` entry point.

ROS glue (rclpy), apart from the node itself (node.py): :func:`make_executor` and
:func:`spin` are also used by ``vehicle_sim`` and the demo, :func:`run` is ``tire_node``'s
``main`` (node.py re-exports all three). The shape is the Jazzy ``main`` of ros2/demos:
``rclpy.init``; spin in ``try``; ``KeyboardInterrupt`` and ``ExternalShutdownException`` end
it cleanly; ``destroy_node()`` then ``rclpy.try_shutdown()`` in ``finally``.
"""

import argparse
from collections.abc import Callable, Sequence
import signal
import sys
import threading
from typing import Any

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from pac2002_ros.errors import Pac2002Error
from pac2002_ros.rebuild import freeze_heap

EXECUTORS = ('events', 'single')
SPIN_BATCH = 1000            # spin_once calls between two Context.ok() checks (spin)

__all__ = ['EXECUTORS', 'SPIN_BATCH', 'make_executor', 'run', 'spin']


def make_executor(kind: str = 'events', context: Any = None) -> Any:
    """Return an executor: ``'events'`` (rclpy.experimental.EventsExecutor) or ``'single'``.

    The EventsExecutor needs about half the CPU at 1 kHz, but on rclpy 7.1.6 a call into it
    from another thread of the same process (a service call, a publish to one of its
    subscriptions) never completes: use it only when everything runs on its thread.
    """
    if kind == 'events':
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    if kind == 'single':
        return SingleThreadedExecutor(context=context)
    raise ValueError(f'executor must be one of {EXECUTORS}, got {kind!r}')


def spin(executor: Any, context: Any = None, stop: threading.Event | None = None) -> None:
    """Spin `executor` until its context shuts down (or `stop` is set).

    A ``spin_once`` loop: on rclpy 7.1.6 ``EventsExecutor.spin()`` did not fire timers in our
    runs (a 1 kHz timer stayed silent for seconds), while ``spin_once`` serves them at the full
    rate.  The loop watches a flag set by the context's shutdown callback (``Context.ok()``
    takes two locks: ~2 % of a core at 1 kHz) and re-checks ``ok()`` every SPIN_BATCH calls.
    """
    ctx = context if context is not None else rclpy.get_default_context()
    down = []
    ctx.on_shutdown(lambda: down.append(True))
    stopped = stop.is_set if stop is not None else (lambda: False)
    spin_once = executor.spin_once
    while not down and not stopped() and ctx.ok():
        try:
            for _ in range(SPIN_BATCH):
                spin_once(timeout_sec=0.5)
                if down or stopped():
                    break
        except Exception:
            if ctx.ok() and not stopped():
                raise
            break   # a callback that raced with shutdown


class _Signals:
    """SIGINT and SIGTERM as a stop request: no exception is raised inside a callback.

    rclpy's own handlers are off (``SignalHandlerOptions.NO``): Python's default SIGINT
    handler raised KeyboardInterrupt wherever the main thread was, often inside the timer
    callback (the EventsExecutor then logged ``[FATAL] ... Exception in 'timers' callback``
    and a traceback). Here a signal sets :attr:`stop`, which ends :func:`spin` after the
    callback in progress. Before spinning (startup), a signal aborts with KeyboardInterrupt
    (caught by :func:`run`); while cleaning up it is ignored; a third signal while spinning
    raises KeyboardInterrupt (a callback that never returns).
    """

    def __init__(self) -> None:
        self.stop = threading.Event()
        self.phase = 'start'           # 'start' | 'spin' | 'stop'
        self._count = 0
        self._old: dict[int, Any] = {}

    def install(self) -> bool:
        """Install the handlers (main thread only); return False when they could not be."""
        if threading.current_thread() is not threading.main_thread():
            return False
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return True

    def restore(self) -> None:
        """Put the previous handlers back."""
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()

    def _handle(self, signum: int, frame: Any) -> None:
        self._count += 1
        self.stop.set()
        if self.phase == 'start' or (self.phase == 'spin' and self._count >= 3):
            raise KeyboardInterrupt


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='tire_node', description='PAC2002 tire-force node (parameters: --ros-args -p '
        'name:=value or --params-file; see README "ROS 2 node").')
    p.add_argument('--executor', choices=EXECUTORS, default='events',
                   help='events (default: least CPU) or single (SingleThreadedExecutor)')
    return p


def run(node_class: Callable[[], Any], args: Sequence[str] | None = None) -> int:
    """Run a node until Ctrl-C or shutdown (the Jazzy ``main`` of ros2/demos).

    Parameters
    ----------
    node_class : callable
        Makes the node once rclpy is initialised (``node.TireNode``).
    args : sequence of str, optional
        Command line including the program name; default ``sys.argv``.

    Returns
    -------
    int
        0 on a normal end, 2 on an invalid startup parameter or tire file.
    """
    argv = list(sys.argv if args is None else args)
    opts = _parser().parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    signals = _Signals()
    own = signals.install()
    node = None
    code = 0
    try:
        rclpy.init(args=argv, signal_handler_options=(
            SignalHandlerOptions.NO if own else SignalHandlerOptions.ALL))
        node = node_class()
        executor = make_executor(opts.executor)
        executor.add_node(node)
        freeze_heap()   # no full GC pass over the start-up heap while stepping (rebuild.py)
        signals.phase = 'spin'
        spin(executor, stop=signals.stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (Pac2002Error, ParameterException) as err:
        print(f'tire_node: error: {err}', file=sys.stderr)
        code = 2
    finally:
        signals.phase = 'stop'
        try:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        finally:
            signals.restore()
    return code
