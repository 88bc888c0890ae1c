"""Where evaluation runs: SCOOP workers, a process pool, or this process.

:func:`make_map` returns the function to register as ``toolbox.map``:
SCOOP's ``futures.map`` when the script runs under ``python -m scoop``, a
``multiprocessing`` pool's ``map`` when ``workers > 1`` are asked for without
SCOOP, and the built-in ``map`` otherwise. Evaluation results do not depend on
which: every battle's randomness is fixed by its seed and index.
"""

import contextlib
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Sequence

STALL_SECONDS = 600.0
"""Under SCOOP, a generation whose remote results stop coming for this long (and for
20 times as long as this process's longest task) has lost them: this process
plays the missing tasks itself. ``SOLDIER_DEAP_SCOOP_STALL`` (seconds) replaces it."""

IN_FLIGHT = 2
"""Tasks queued at each SCOOP worker at once: one to play, one ready behind it."""

CHUNKS_PER_WORKER = 8
"""Evaluation tasks a generation per worker: enough that the last ones to finish are short."""

DEAD_CHECK_SECONDS = 2.0
"""Under SCOOP, after this long without a result the root checks that its local workers live."""

SEND_TIMEOUT_MS = 10_000
"""Under SCOOP, a send to the broker that blocks this long means the broker is gone."""

# What this process has learnt about SCOOP (one run per process; each list empty or one item)
_ON_OUR_OWN = []  # not empty once SCOOP lost results: every later generation plays here
_ABANDONED = []  # futures whose tasks this process played itself: deleted once they end
_LOCAL_WORKERS = []  # the local SCOOP workers alive at the first call: their process ids
_SENDS_BOUNDED = []  # not empty once sends to the broker are bounded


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
    # The variable only before numba is imported: once numba has launched its threads,
    # a compilation that re-reads a changed NUMBA_NUM_THREADS raises RuntimeError.
    if "numba" not in sys.modules:
        os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    try:
        import numba

        numba.set_num_threads(1)
    except (ImportError, ValueError):
        pass


def _init_pool_worker():
    _init_worker()
    # Ctrl-C reaches the pool's processes too: the run saves itself and ends the pool
    # (its closer), so a worker's KeyboardInterrupt would only print a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def chunks_for(workers):
    """The pieces to cut a generation's evaluation into for ``workers`` workers (1: one piece)."""
    return 1 if workers == 1 else workers * CHUNKS_PER_WORKER


def make_map(workers=1):
    """Return ``(map function, number of workers, closer)`` for evaluation.

    ``closer()`` shuts a pool down (a no-op otherwise).
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if scoop_running():
        _interrupt_once()
        _DEFER.append(True)
        return scoop_map, scoop_workers(), _DEFER.clear
    if workers == 1:
        return map, 1, lambda: None
    context = multiprocessing.get_context("spawn")
    pool = context.Pool(workers, initializer=_init_pool_worker)

    def close():
        pool.terminate()
        pool.join()

    return pool.map, workers, close


def worker_init():
    """Make a SCOOP worker use one engine thread (called at the start of each task).

    On Ctrl-C a worker (not the root) ends at once, quietly: the root saves the run.
    """
    import scoop

    if getattr(scoop, "IS_ORIGIN", False):
        # The root's own share (scoop_map): its engine threads are already running,
        # and numba refuses a NUMBA_NUM_THREADS changed after that; scoop_map sets
        # one thread for the share itself.
        return
    _init_worker()
    if scoop_running():
        # Ctrl-C: the root saves the run; a worker just ends, without a traceback each
        # (ignoring it instead could leave an orphan when SCOOP's cleanup races itself).
        signal.signal(signal.SIGINT, _quit)


def _quit(signum, frame):
    os._exit(128 + signum)


_INTERRUPTED = []  # the signal that interrupted the run, once one came
_DEFER = []  # not empty while generations run under SCOOP: raise at scoop_map's safe points


def _interrupt_once():
    """In SCOOP's root, make the first Ctrl-C (or SIGTERM) a ``KeyboardInterrupt``, and no more.

    A Ctrl-C reaches every SCOOP process, and SCOOP's ``scoop.launch`` then
    sends the root a SIGTERM: without this, that SIGTERM would kill the root
    while it saves the run. While generations run (between :func:`make_map`
    and its closer) the ``KeyboardInterrupt`` is raised at the next safe point
    of :func:`scoop_map` (the start of its polls, within 0.2 s while it
    waits): raised inside numpy (a lexicase selection's ``np.unique``), it can
    come out as a ``TypeError``. The run's ``except KeyboardInterrupt`` then
    saves it, as without SCOOP.
    """

    def handler(signum, frame):
        if not _INTERRUPTED:
            _INTERRUPTED.append(signum)
            if not _DEFER:
                raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def _interrupt_point():
    if _INTERRUPTED and _DEFER:
        _DEFER.clear()
        raise KeyboardInterrupt


@contextlib.contextmanager
def _one_engine_thread():
    try:
        import numba

        threads = numba.get_num_threads()
        numba.set_num_threads(1)
    except (ImportError, ValueError):
        yield
        return
    try:
        yield
    finally:
        numba.set_num_threads(threads)


def _stall_seconds():
    text = os.environ.get("SOLDIER_DEAP_SCOOP_STALL")
    if text is None:
        return STALL_SECONDS
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"SOLDIER_DEAP_SCOOP_STALL must be seconds, got {text!r}") from None
    if not value > 0:
        raise ValueError(f"SOLDIER_DEAP_SCOOP_STALL must be seconds > 0, got {text!r}")
    return value


def _note_local_workers():
    # once: the workers _a_local_worker_ended compares with (a scan of /proc)
    if not _LOCAL_WORKERS:
        _LOCAL_WORKERS.append(set(_scoop_siblings(os.getppid(), living=True)))


def _a_local_worker_ended():
    """Whether a SCOOP worker on this host noted at the first call has ended since.

    SCOOP's workers on this host are the root's siblings (children of its
    ``scoop.launch`` process); a worker that died (killed, or SCOOP's own
    ``AttributeError: 'set' object has no attribute 'sendResultBack'``, DEAP/deap#144)
    is gone or a zombie. Workers on other hosts are not seen: for them the stall
    time stays the only guard. Linux only (``/proc``); elsewhere always False.
    """
    _note_local_workers()
    return bool(_LOCAL_WORKERS[0] - set(_scoop_siblings(os.getppid(), living=True)))


def _forget_abandoned():
    for future in [f for f in _ABANDONED if f._ended()]:
        future._delete()  # else SCOOP keeps it, and its result, for the whole run
        _ABANDONED.remove(future)


def scoop_map(func, items):
    """SCOOP's ``futures.map``, with this process doing its share and a stall guard.

    The tasks are shared out as they finish, not in fixed shares: the workers
    take tasks from the end of ``items`` (each keeps :data:`IN_FLIGHT` queued, so
    it never waits on a message), this process plays tasks from the front
    between polls, and when the two meet it also plays the tasks still queued
    at the workers, the last sent first, and waits only for the task each
    worker is likely playing (whichever result comes first is kept: they are
    the same). A fixed half each left a core idle for up to half a generation
    when the halves differed. When no result has come for
    :func:`_stall_seconds` (or 20 times as long as this process took for a
    task, if longer) while this process has nothing left to play, or at once
    when a worker on this host has ended, the results are lost (a worker died,
    or SCOOP's broker dropped a message: soravux/scoop#14): this process plays
    the missing tasks itself, says so on stderr, and plays every later
    generation itself too; so does a send to a broker that has ended, which
    times out after :data:`SEND_TIMEOUT_MS`. Every task's result is fixed by
    its battles' seeds, so the run goes on exactly as it would have, whoever
    plays what. A Ctrl-C is handled by the run (see :func:`_interrupt_once`).
    Returns the results in the order of ``items``.
    """
    import zmq
    from scoop import _control as control
    from scoop import futures

    _interrupt_point()
    _forget_abandoned()
    _note_local_workers()
    if not isinstance(items, Sequence):
        items = list(items)  # a sequence is read an item at a time: it may make them lazily
    if _ON_OUR_OWN:
        return [func(item) for item in items]
    _bounded_sends(control.execQueue)
    try:
        return _shared_out(func, items, control.execQueue, futures)
    except zmq.error.ZMQError as error:
        # SCOOP's broker is gone (seen: it ended with a worker that had raised
        # "'set' object has no attribute 'sendResultBack'"): nothing sent can come back
        print(
            f"SCOOP: the broker took no task for {SEND_TIMEOUT_MS / 1000:.0f} s ({error}):"
            " this process plays this generation's tasks, and every later generation,"
            " itself (the same results)",
            file=sys.stderr,
            flush=True,
        )
        _ON_OUR_OWN.append(True)
        return [func(item) for item in items]


def _bounded_sends(queue):
    # A send to a broker that has ended blocks for ever (ZMQ DEALER without a peer), and
    # the stall guard never runs: bound it, once, on SCOOP's task socket.
    if _SENDS_BOUNDED:
        return
    import zmq

    queue.socket.socket.setsockopt(zmq.SNDTIMEO, SEND_TIMEOUT_MS)
    _SENDS_BOUNDED.append(True)


def _shared_out(func, items, queue, futures):
    """:func:`scoop_map`'s sharing of ``items`` between this process and the workers."""
    results = [None] * len(items)
    front, back = 0, len(items)  # this process plays [front, back); workers took the rest
    depth = IN_FLIGHT * max(0, scoop_workers() - 1)
    playing = max(1, scoop_workers() - 1)  # tasks the workers are likely playing at the end
    pending = {}  # future -> index
    stall = _stall_seconds()
    longest, last, ended = 0.0, time.monotonic(), False
    with _one_engine_thread():  # a worker's core is busy with its own tasks
        while front < back or pending:
            _interrupt_point()
            while len(pending) < depth and front < back:
                back -= 1
                pending[futures.submit(func, items[back])] = back
                queue.flush()  # to the broker now, not when this process would next wait
            if front < back or len(pending) > playing:
                if front < back:
                    index = front
                    front += 1
                else:
                    # Nothing left here: play the task sent last, which its worker has
                    # likely not begun, rather than wait for it (the result is the same
                    # whoever plays it, and that worker's core would be idle after it).
                    future, index = min(pending.items(), key=lambda entry: entry[1])
                    del pending[future]
                    _ABANDONED.append(future)
                started = time.monotonic()
                results[index] = func(items[index])
                longest = max(longest, time.monotonic() - started)
                queue.updateQueue()
            else:
                queue.socket._poll(200)  # milliseconds: blocks, unlike futures.wait's busy loop
                queue.updateQueue()
            done = [f for f in pending if f._ended()]
            for future in done:
                results[pending.pop(future)] = future.result()
                future._delete()  # else SCOOP keeps every finished future of the run
            if done or front < back or len(pending) > playing:
                last = time.monotonic()
            elif time.monotonic() - last > max(stall, 20 * longest):
                break
            elif time.monotonic() - last > DEAD_CHECK_SECONDS and _a_local_worker_ended():
                ended = True  # no need to wait out the stall time for a result that cannot come
                break
    if pending:
        why = (
            "a SCOOP worker on this host ended"
            if ended
            else f"no result for {max(stall, 20 * longest):.0f} s (a worker lost?)"
        )
        print(
            f"SCOOP: {len(pending)} evaluation tasks lost, {why}: this process plays them,"
            " and every later generation, itself (the same results; stop and resume the run"
            " to use SCOOP's workers again)",
            file=sys.stderr,
            flush=True,
        )
        _ON_OUR_OWN.append(True)
        for index in pending.values():
            results[index] = func(items[index])
    return results


def _scoop_siblings(parent, living=False):
    """The process ids of the other SCOOP workers started by our ``scoop.launch`` parent.

    ``living``: only those not ended (a zombie has ended).
    """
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
            if not (living and fields[0] in ("Z", "X")):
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
    exits 0 after the one-line message. After a Ctrl-C (130) SCOOP's launcher
    has already ended the workers and exits 0: this process just ends.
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
    if _INTERRUPTED or status == 130:
        # A Ctrl-C reached SCOOP's launcher too: it has ended the workers and exits 0
        # whatever we do; killing its launch process now would cut that cleanup short.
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
