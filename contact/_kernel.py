"""The decorator of railwear's innermost compiled functions: ``@kernel`` = numba ``njit`` with
``cache=True`` and numba's reference counting switched off (``_nrt=False``).

Why. numba counts references of every array argument: a compiled function that is not inlined
increments the count of each array it receives on entry and decrements it on exit, each an
atomic (``lock``-prefixed) instruction. The force laws of the wagon model take 5–18 arrays and
are called hundreds of times per right-hand side, so this bookkeeping was 80 % of their run
time (measured with ``perf`` on one suspension connection: 85 % of the samples in
``NRT_incref``/``NRT_decref``). Without it a primary spring-set connection costs 94 ns instead
of 319 ns and the wagon runs 1.3× faster, with bit-identical results.

The price: a ``@kernel`` function may not allocate (no ``np.empty``, ``copy``, array results)
and may call only other ``@kernel`` functions (or numba built-ins that do not allocate). It
works on arrays its caller owns, so it can never free one early. numba refuses to compile a
violation ("NRT required but not enabled" / "Only accept returning of array passed into the
function"), so the rule is checked, not merely documented. Functions that allocate scratch
space stay plain ``njit`` and pass it down.
"""
from __future__ import annotations

from numba import njit


def kernel(fn=None, **options):
    """``njit(cache=True, _nrt=False, **options)``, usable as ``@kernel`` or
    ``@kernel(inline="always")``."""
    def wrap(f):
        return njit(cache=True, _nrt=False, **options)(f)
    return wrap(fn) if fn is not None else wrap
