"""Ctrl-C around code that would swallow it: the Exudyn solver.

A :class:`KeyboardInterrupt` raised inside a Python user function called from Exudyn's C++ solver
comes back as an ordinary solver exception ("solver failure"): a Ctrl-C would end a run as
*failed* (exit status 3, a failed result file written) instead of *interrupted*. Inside
:func:`deferred_interrupt` a SIGINT only sets a flag; the code polls it (the post-step hook stops
the solver) and on leaving the block a :class:`KeyboardInterrupt` is raised, whatever the solver
made of the stop. A second Ctrl-C raises at once.

Only the main thread can handle signals, so elsewhere (a Dask worker's task thread, a process
that ignores SIGINT like a forked chunk worker) the block changes nothing. Blocks nest (the inner
one shares the outer flag). Standard library only.
"""
from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["deferred_interrupt", "InterruptFlag", "swallowed_interrupts"]


class InterruptFlag:
    """``requested`` is True once a SIGINT arrived inside the block."""

    __slots__ = ("requested",)

    def __init__(self):
        self.requested = False


_active: list[InterruptFlag] = []


@contextlib.contextmanager
def deferred_interrupt():
    """Defer Ctrl-C to the end of the block; yields the :class:`InterruptFlag` to poll."""
    if _active:
        yield _active[-1]
        return
    flag = InterruptFlag()
    installed = False
    if threading.current_thread() is threading.main_thread():
        try:
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                def handler(signum, frame):
                    if flag.requested:          # the second Ctrl-C: at once
                        raise KeyboardInterrupt
                    flag.requested = True

                signal.signal(signal.SIGINT, handler)
                installed = True
        except ValueError:      # pragma: no cover - not the main interpreter
            installed = False
    _active.append(flag)
    try:
        yield flag
    finally:
        _active.pop()
        if installed:
            signal.signal(signal.SIGINT, signal.default_int_handler)
        if flag.requested:
            raise KeyboardInterrupt from None


@contextlib.contextmanager
def swallowed_interrupts():
    """Catch the Ctrl-C that Python cannot raise: a SIGINT that lands while a weakref callback
    or ``__del__`` runs (e.g. ``WeakValueDictionary``'s removal during garbage collection) raises
    its :class:`KeyboardInterrupt` there, and Python prints "Exception ignored in …" and goes
    on, so the interrupt is lost and the command ends as if nothing happened. Inside the block
    such an interrupt is not printed but counted; yields a list whose length is that count, for
    the caller to treat the command as interrupted. Other unraisable exceptions go to the hook
    that was there."""
    import sys

    seen: list = []
    previous = sys.unraisablehook

    def hook(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            seen.append(unraisable.object)
            return
        previous(unraisable)

    sys.unraisablehook = hook
    try:
        yield seen
    finally:
        sys.unraisablehook = previous
