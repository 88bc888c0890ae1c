"""The numba options of the fast engine, in one place, and a shim for ``NUMBA_DISABLE_JIT=1``.

Every kernel is compiled with ``nopython=True, cache=True, nogil=True`` and no
``fastmath``: the fast engine must repeat the reference engine's floating-point
operations bit for bit, and fastmath would let LLVM reorder them. ``cache=True``
writes the machine code next to the module, so a second process starts playing
without compiling.

With ``NUMBA_DISABLE_JIT=1`` numba hands back the plain Python functions, which
then run on numpy scalars; :func:`kernel_call` silences numpy's overflow
warnings there, because the SplitMix64 arithmetic wraps on purpose.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numba
import numpy as np

DISABLED = bool(numba.config.DISABLE_JIT)
"""Whether numba is switched off (``NUMBA_DISABLE_JIT=1``): kernels run as Python."""

OPTIONS = {"nopython": True, "cache": True, "nogil": True}
"""Options of every serial kernel."""

PARALLEL_OPTIONS = {**OPTIONS, "parallel": True}
"""Options of the kernels that spread battles over the cores with ``prange``."""

prange = numba.prange
"""``numba.prange`` (plain ``range`` when the JIT is disabled)."""


def njit(function):
    """Compile ``function`` with :data:`OPTIONS`."""
    return numba.jit(**OPTIONS)(function)


def njit_inline(function):
    """Compile ``function`` with :data:`OPTIONS`, inlined into its callers in numba's IR.

    Array arguments of an ordinary call cost two atomic reference-count updates
    each; on a helper called per instruction, with two threads sharing the
    arrays, that traffic costs more than the work, so hot helpers are inlined.
    """
    return numba.jit(**OPTIONS, inline="always")(function)


def njit_parallel(function):
    """Compile ``function`` with :data:`PARALLEL_OPTIONS`."""
    return numba.jit(**PARALLEL_OPTIONS)(function)


def thread_count() -> int:
    """Return how many threads a parallel kernel uses now (1 when the JIT is off)."""
    return 1 if DISABLED else int(numba.get_num_threads())


@contextlib.contextmanager
def threads(count: int | None) -> Iterator[int]:
    """Run parallel kernels on ``count`` threads inside the block (``None``: unchanged).

    Yields the thread count in effect. The previous count is restored on exit.
    """
    if DISABLED or count is None:
        yield thread_count()
        return
    previous = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(count), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield numba.get_num_threads()
    finally:
        numba.set_num_threads(previous)


def kernel_call(kernel, *args):
    """Call ``kernel(*args)``; without the JIT, with numpy's wrap-around warnings off."""
    if DISABLED:
        with np.errstate(over="ignore"):
            return kernel(*args)
    return kernel(*args)


def int_table(array: np.ndarray) -> np.ndarray:
    """Return an integer table as the kernels should receive it.

    Compiled, the small dtypes of the arena stay (they keep the tables in cache);
    without the JIT they become ``int64``, so that numpy scalar arithmetic on
    them cannot overflow a small type the way compiled code never does.
    """
    if DISABLED and array.dtype.kind in "iu" and array.dtype != np.int64:
        return array.astype(np.int64)
    return array
