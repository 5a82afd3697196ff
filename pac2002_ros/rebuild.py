"""Background builds for the tire node: a new model is prepared while the old one steps.

ROS-free (no rclpy). Reading a .tir file takes milliseconds and building a model tens of
milliseconds to seconds (code generation, compiled kernels); neither may run on the thread
that steps the model at 1 kHz. :class:`Builder` runs one build function at a time on a daemon
thread; the newest request wins (a build that finishes after a newer request was made is
dropped). The stepping thread polls :attr:`Builder.ready` (a plain attribute) once per tick and
takes the result with :meth:`Builder.take`, then swaps the model in whole.

While a build runs, the interpreter's thread switch interval is lowered (CPython hands the GIL
to a waiting thread only after ``sys.getswitchinterval()``, 5 ms by default), so the stepping
thread waits at most about ``switch_interval_s`` for the GIL between two bytecodes of the
build; it is restored when the build ends. ``pause_gc`` also pauses the cyclic garbage
collector during a build (off by default: a stream of builds would leave it off for long).

The cyclic collector is the other stall: a build allocates hundreds of thousands of objects
(ASTs of the specialised kernels), so it triggers collections, and a full (generation 2)
collection traverses every object of the process (numpy, numba, rclpy, the model: ~10^5
objects) in one C call holding the GIL, 40-100 ms here, i.e. 40-100 periods at 1 kHz.
:func:`freeze_heap`, called once when the node has started, moves everything alive then into
the collector's permanent generation (``gc.freeze``): later collections, on any thread, see
only the objects created since, and take microseconds.
"""

from collections.abc import Callable
import gc
import sys
import threading
from typing import Any, NamedTuple

__all__ = ['Builder', 'Done', 'freeze_heap']


def freeze_heap() -> int:
    """Collect once, then exclude every object alive now from later cyclic collections.

    For a long-running process after its start (imports done, first model built): a full
    collection then no longer traverses the ~10^5 start-up objects, so no collection stalls
    the stepping thread (module docstring).  Frozen objects are still freed by reference
    counting; only reference cycles among them stay (e.g. the first model, once replaced:
    once, bounded).  Costs one full collection now (tens of milliseconds).

    Returns
    -------
    int
        The number of objects frozen (``gc.get_freeze_count()``).
    """
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


class Done(NamedTuple):
    """A finished build: its tag, its result, or the exception it raised (result None)."""

    tag: Any
    result: Any
    error: BaseException | None


class Builder:
    """One background build at a time; the newest request wins.

    Parameters
    ----------
    name : str
        Name of the worker thread.
    switch_interval_s : float
        ``sys.setswitchinterval`` while a build runs [s] (0 leaves it alone).
    pause_gc : bool
        Pause the cyclic garbage collector while a build runs (default False).
    """

    def __init__(self, name: str = 'pac2002-builder', switch_interval_s: float = 1e-4,
                 pause_gc: bool = False) -> None:
        self._name = name
        self._switch = switch_interval_s
        self._pause_gc = pause_gc
        self._cv = threading.Condition()
        self._job: tuple[int, Any, Callable[[], Any]] | None = None   # queued, not started
        self._seq = 0                       # number of the newest request
        self._done: Done | None = None
        self._thread: threading.Thread | None = None
        self._closed = False
        self.ready = False                  # a result waits in take() (read without a lock)
        self.busy = False                   # a request is queued or running

    def submit(self, tag: Any, build: Callable[[], Any]) -> None:
        """Request `build()` (tagged `tag`); supersedes any earlier request not yet taken."""
        with self._cv:
            if self._closed:
                return
            self._seq += 1
            self._job = (self._seq, tag, build)
            self._done = None
            self.ready = False
            self.busy = True
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name=self._name, daemon=True)
                self._thread.start()
            self._cv.notify()

    def cancel(self) -> None:
        """Drop any queued or running request (a running build finishes; its result is lost)."""
        with self._cv:
            self._seq += 1
            self._job = None
            self._done = None
            self.ready = self.busy = False

    def take(self) -> Done | None:
        """Return the newest request's finished build (once), or None when none is ready."""
        with self._cv:
            done, self._done = self._done, None
            self.ready = False
            return done

    def close(self, timeout_s: float = 0.0) -> None:
        """Stop the worker (after its current build); wait at most `timeout_s` for it."""
        with self._cv:
            self._closed = True
            self._job = None
            self._cv.notify()
            thread = self._thread
        if thread is not None and timeout_s > 0:
            thread.join(timeout_s)

    def _run(self) -> None:
        while True:
            with self._cv:
                while self._job is None and not self._closed:
                    self._cv.wait()
                if self._closed:
                    return
                seq, tag, build = self._job
                self._job = None
            result, error = self._call(build)
            with self._cv:
                if seq == self._seq and not self._closed:
                    self._done = Done(tag, result, error)
                    self.ready = True
                    self.busy = False

    def _call(self, build: Callable[[], Any]) -> tuple[Any, BaseException | None]:
        """Run `build` with the switch interval lowered and the collector paused."""
        old_switch = sys.getswitchinterval()
        gc_was = gc.isenabled()
        if self._switch > 0:
            sys.setswitchinterval(min(old_switch, self._switch))
        if self._pause_gc:
            gc.disable()
        try:
            return build(), None
        except Exception as err:   # reported to the stepping thread through take()
            return None, err
        finally:
            if self._pause_gc and gc_was:
                gc.enable()
            if self._switch > 0:
                sys.setswitchinterval(old_switch)
