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


def _scoop_siblings(parent):
    """The process ids of the other SCOOP workers started by our ``scoop.launch`` parent."""
    siblings = []
    try:
        entries = os.listdir("/proc")
    except OSError:
        return siblings
    for entry in entries:
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as handle:
                fields = handle.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{entry}/cmdline", "rb") as handle:
                command = handle.read()
        except OSError:
            continue
        if int(fields[1]) == parent and b"scoop.bootstrap" in command:
            siblings.append(int(entry))
    return siblings


def exit_status(status):
    """End a script with exit ``status``, also under ``python -m scoop``.

    Without SCOOP this is ``sys.exit(status)``. SCOOP's launcher reports
    ``SystemExit`` as a traceback and exits 0 whatever the root's status
    (its ``scoop.launch`` process waits for the root and drops the status),
    so under SCOOP a status 0 returns quietly, and any other ends the other
    local workers and that ``scoop.launch`` process (SIGTERM), which makes
    the launcher exit non-zero (its own status, 241, not ``status``), then
    ends this process with ``status``. Linux only (``/proc``); elsewhere SCOOP
    exits 0 after the one-line message.
    """
    import signal
    import sys

    if not scoop_running():
        sys.exit(status)
    if not status:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getppid()
    try:
        with open(f"/proc/{parent}/cmdline", "rb") as handle:
            is_launch = b"scoop.launch" in handle.read()
    except OSError:
        is_launch = False
    if is_launch:
        for pid in _scoop_siblings(parent):
            try:
                os.kill(pid, signal.SIGTERM)
            except OSError:
                pass
        try:
            os.kill(parent, signal.SIGTERM)
        except OSError:
            pass
    os._exit(status)
