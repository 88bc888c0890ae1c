"""Where evaluation runs: SCOOP workers, a process pool, or this process.

:func:`make_map` returns the function to register as ``toolbox.map``:
SCOOP's ``futures.map`` when the script runs under ``python -m scoop``, a
``multiprocessing`` pool's ``map`` when ``workers > 1`` are asked for without
SCOOP, and the built-in ``map`` otherwise. Evaluation results do not depend on
which: every battle's randomness is fixed by its seed and index.
"""

import multiprocessing
import os


def scoop_running():
    """Whether this process is the root of a ``python -m scoop`` run."""
    try:
        import scoop
    except ImportError:
        return False
    return bool(getattr(scoop, "IS_RUNNING", False))


def scoop_workers():
    """The number of SCOOP workers (1 when SCOOP is not running)."""
    if not scoop_running():
        return 1
    import scoop

    return max(1, int(getattr(scoop, "SIZE", 1) or 1))


def _init_worker():
    # Each worker is one core's worth: the engine's own threads would oversubscribe.
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    try:
        import numba

        numba.set_num_threads(1)
    except (ImportError, ValueError):
        pass


def make_map(workers=1):
    """Return ``(map function, number of workers, closer)`` for evaluation.

    ``closer()`` shuts a pool down (a no-op otherwise).
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if scoop_running():
        from scoop import futures

        return futures.map, scoop_workers(), lambda: None
    if workers == 1:
        return map, 1, lambda: None
    context = multiprocessing.get_context("spawn")
    pool = context.Pool(workers, initializer=_init_worker)

    def close():
        pool.terminate()
        pool.join()

    return pool.map, workers, close


def worker_init():
    """Make a SCOOP worker use one engine thread (called at the start of each task)."""
    _init_worker()
