"""Checkpoints: the whole state of a run as one JSON file, written atomically.

A checkpoint is not a pickle: programs are their behaviour lines (read back
by the parser, never by ``eval``), fitnesses and tallies are numbers, the
random state is the list of ``random.getstate()``. A digest over the content
detects a damaged file, and a ``format`` field a foreign one; either is
refused with a :class:`CheckpointError` that names the file.
"""

import contextlib
import copy
import hashlib
import json
import math
import os
import signal
import threading
import time

from deap import gp, tools

from soldier_deap import scores
from soldier_deap.atomic import (
    InputFileError,
    dumps,
    from_strict_json,
    read_input,
    to_strict_json,
    write_text,
)
from soldier_deap.evolution.algorithms import RunState, logbook_entries, new_logbook
from soldier_deap.genes import Gene
from soldier_deap.programs.parse import ProgramSyntaxError, parse_program

FORMAT = "soldier-deap-checkpoint"
VERSION = 1


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message names the file and the reason."""


def _digest(body):
    text = json.dumps(body, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _individual(entry, individual, pset):
    if "genes" in entry:  # a contextual individual: a list of genes
        ind = individual(
            Gene(g["point"], parse_program(g["program"], pset)) for g in entry["genes"]
        )
    else:
        ind = individual(parse_program(entry["program"], pset))
    if entry.get("fitness") is not None:
        ind.fitness.values = tuple(entry["fitness"])
    ind.tally = scores.Tally(**entry["tally"]) if entry.get("tally") else None
    return ind


def _snapshot_of(ind):
    # Copies of what the next generation may change: the node lists (a C-level list
    # copy; the nodes themselves are never changed in place), fitness values, tally.
    if isinstance(ind, list) and ind and isinstance(ind[0], Gene):
        content = [
            (None if g.point is None else list(g.point), gp.PrimitiveTree(g.tree)) for g in ind
        ]
    else:
        content = gp.PrimitiveTree(ind)
    fitness = ind.fitness.values if ind.fitness.valid else None
    return content, fitness, getattr(ind, "tally", None)


def _entry(snapshot):
    content, fitness, tally = snapshot
    if isinstance(content, list) and not isinstance(content, gp.PrimitiveTree):
        entry = {"genes": [{"point": point, "program": str(tree)} for point, tree in content]}
    else:
        entry = {"program": str(content)}
    return {
        **entry,
        "fitness": list(fitness) if fitness is not None else None,
        "tally": tally.to_dict() if tally is not None else None,
    }


def snapshot(state, meta):
    """Return a copy of what a checkpoint of ``state`` holds, quick to take.

    The slow part (each program's text, the JSON) is left to :func:`snapshot_to_json`,
    so it can run in a background thread while the next generation changes ``state``.
    """
    version, internal, gauss = state.random_state
    return {
        "meta": copy.deepcopy(meta),
        "generation": state.generation,
        "elapsed": state.elapsed,
        "population": [_snapshot_of(ind) for ind in state.population],
        "maxsize": state.hall_of_fame.maxsize,
        "hall_of_fame": [_snapshot_of(ind) for ind in state.hall_of_fame],
        "logbook": copy.deepcopy(logbook_entries(state.logbook)),
        "random_state": [version, list(internal), gauss],
        "extra": copy.deepcopy(state.extra),
    }


def snapshot_to_json(snap):
    """Return the JSON-ready dict (with its digest) of a :func:`snapshot`."""
    body = {
        "format": FORMAT,
        "version": VERSION,
        "meta": snap["meta"],
        "generation": snap["generation"],
        "elapsed": snap["elapsed"],
        "population": [_entry(e) for e in snap["population"]],
        "hall_of_fame": {
            "maxsize": snap["maxsize"],
            "items": [_entry(e) for e in snap["hall_of_fame"]],
        },
        "logbook": snap["logbook"],
        "random_state": snap["random_state"],
        "extra": snap["extra"],
    }
    body = to_strict_json(body)  # an overflowed fitness is "Infinity", not Infinity
    return {**body, "digest": _digest(body)}


def state_to_json(state, meta):
    """Return the JSON-ready dict of ``state``; ``meta`` (JSON-ready) describes the run."""
    return snapshot_to_json(snapshot(state, meta))


@contextlib.contextmanager
def _signals_held():
    """Run the block whole: a Ctrl-C or SIGTERM in it is acted on at its end.

    Blocking the signals in the OS is not enough: one that came just before
    has already been noted, and Python would run its handler inside the block.
    So Python's handlers are swapped for one that only notes the signal, then
    put back and called. Outside the main thread signals never interrupt.
    """
    held = []
    previous = {}
    try:
        for signum in (signal.SIGINT, signal.SIGTERM):
            handler = signal.getsignal(signum)
            if callable(handler):
                previous[signum] = signal.signal(signum, lambda n, frame: held.append(n))
    except ValueError:  # not the main thread
        pass
    except BaseException:  # a signal while swapping: put back what was swapped
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        raise
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(held):
            previous[signum](signum, None)


class _Writer:
    """One background thread writing checkpoints, one at a time, in the order asked."""

    def __init__(self):
        # Completion is counted under a condition, not learnt from Thread.join:
        # in CPython 3.11 a Ctrl-C inside join() can mark a running thread as
        # stopped, and the next join() would return while the write goes on.
        self.done = threading.Condition()
        self.pending = 0
        self.error = None
        self.seconds = 0.0  # the wall time of the last write, in its thread

    def join(self):
        with self.done:
            while self.pending:
                self.done.wait()  # a Ctrl-C here leaves the count as it is

    def wait(self):
        self.join()
        with self.done:
            error, self.error = self.error, None
        if error is not None:
            raise error

    def start(self, path, snap):
        self.wait()  # the previous write first: writes of one path never overlap

        def write():
            started = time.monotonic()
            try:
                write_text(path, dumps(snapshot_to_json(snap)), fsync=True)
                self.seconds = time.monotonic() - started
            except BaseException as error:  # raised in the main thread by the next wait()
                self.error = error
            finally:
                with self.done:
                    self.pending -= 1
                    self.done.notify_all()

        # not a daemon: the interpreter waits for a write in progress before it exits
        thread = threading.Thread(target=write, name="checkpoint-writer")
        with _signals_held():  # a Ctrl-C between the count and the start would break it
            with self.done:
                self.pending += 1
            try:
                thread.start()
            except BaseException:
                with self.done:
                    self.pending -= 1
                raise


_WRITER = _Writer()


def save_checkpoint(path, state, meta, wait=True):
    """Write ``state`` to ``path`` atomically (temporary file, fsync, rename).

    ``wait=False`` takes a :func:`snapshot` and writes it in a background
    thread, so a run goes on with its next generation meanwhile; the write is
    as atomic, and an error in it is raised by the next call (or by
    :func:`wait_for_checkpoints`). Every call first waits for the previous
    write, so the last checkpoint asked for is the one on disk.
    """
    _WRITER.start(os.fspath(path), snapshot(state, meta))
    if wait:
        _WRITER.wait()


def last_write_seconds():
    """The wall time, in seconds, of the last finished checkpoint write (0.0 before any)."""
    return _WRITER.seconds


class Pacer:
    """When to checkpoint so that checkpoints cost at most ``share`` of a run's wall time.

    After a checkpoint that cost ``c`` seconds (taking the snapshot, and the
    previous background write), the next is due ``c / share`` seconds later:
    cheap checkpoints (small runs) are written every generation, costly ones
    (a long logbook, a large population) less often. ``share >= 1`` makes
    every checkpoint due. A Ctrl-C still saves the run's last state.
    """

    def __init__(self, share=0.05):
        if not share > 0:
            raise ValueError(f"the share of checkpoints must be > 0, got {share!r}")
        self.share = share
        self.next = -math.inf

    def due(self, now):
        """Whether a checkpoint is due at ``now`` (``time.monotonic()`` seconds)."""
        return self.share >= 1 or now >= self.next

    def spent(self, now, cost):
        """Note a checkpoint taken at ``now`` that cost ``cost`` seconds."""
        self.next = now + cost / self.share


def wait_for_checkpoints():
    """Wait for a background checkpoint write; raise its error, if it failed."""
    _WRITER.wait()


def read_checkpoint(path):
    """Read and verify a checkpoint file; return its JSON dict.

    Raises :class:`CheckpointError` for a missing, damaged or foreign file.
    """
    path = os.fspath(path)
    _WRITER.join()  # a write of this process in progress: read what it writes
    try:
        data = json.loads(read_input(path, "checkpoint", limit=2**31).decode("utf-8"))
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no such checkpoint file") from None
    except InputFileError as error:
        raise CheckpointError(str(error)) from None
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as error:
        raise CheckpointError(f"{path}: not a checkpoint (damaged JSON: {error})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a soldier-deap checkpoint (no format {FORMAT!r})")
    if data.get("version") != VERSION:
        raise CheckpointError(
            f"{path}: checkpoint version {data.get('version')!r}, this program reads {VERSION}"
        )
    body = {k: v for k, v in data.items() if k != "digest"}
    if data.get("digest") != _digest(body):
        raise CheckpointError(f"{path}: checkpoint is damaged (its digest does not match)")
    return from_strict_json(data)


_ENTRY_KEYS = ("gen", "nevals", "seconds", "best", "fitness", "size")


def _check_entry(entry, number):
    # A malformed entry must fail here, before a resumed run rewrites log.jsonl, not in
    # the plot at the end of the run.
    if not isinstance(entry, dict):
        raise ValueError(f"logbook entry {number} is not an object")
    missing = [key for key in _ENTRY_KEYS if key not in entry]
    if missing:
        raise ValueError(f"logbook entry {number} lacks {', '.join(missing)}")
    if entry["gen"] != number or not isinstance(entry["best"], dict):
        raise ValueError(f"logbook entry {number} is not generation {number}'s")


def load_checkpoint(path, toolbox, data=None):
    """Return ``(RunState, meta)`` of a checkpoint, its programs parsed for ``toolbox.pset``.

    ``data``: the file's :func:`read_checkpoint` dict, if read already (else
    the file is read). Raises :class:`CheckpointError` naming the file when it
    cannot be used.
    """
    data = read_checkpoint(path) if data is None else data
    individual = toolbox.individual_from
    pset = toolbox.pset
    try:
        population = [_individual(e, individual, pset) for e in data["population"]]
        hof = tools.HallOfFame(data["hall_of_fame"]["maxsize"])
        items = [_individual(e, individual, pset) for e in data["hall_of_fame"]["items"]]
        # Insert worst first: HallOfFame places an equal-fitness newcomer ahead,
        # so this rebuilds the original order of ties.
        for ind in reversed(items):
            hof.insert(ind)
        logbook = new_logbook()
        for number, entry in enumerate(data["logbook"]):
            _check_entry(entry, number)
            logbook.record(**entry)
        version, internal, gauss = data["random_state"]
        state = RunState(
            data["generation"],
            population,
            hof,
            logbook,
            (version, tuple(internal), gauss),
            data["elapsed"],
            data.get("extra", {}),
        )
    except ProgramSyntaxError as error:
        raise CheckpointError(f"{path}: a program does not fit this run: {error}") from None
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as error:
        raise CheckpointError(f"{path}: checkpoint content is malformed ({error!r})") from None
    return state, data["meta"]


def check_same_run(path, old_meta, meta, ignore=("minutes",)):
    """Refuse (:class:`CheckpointError` naming ``path``) a resume with other settings.

    ``old_meta`` is the checkpoint's, ``meta`` this session's. A map whose
    content changed (``map_digest``) is named as such; a setting the
    checkpoint predates (absent from it) was then at its default. Keys in
    ``ignore`` (the time budget) may change between sessions.
    """
    if not isinstance(old_meta, dict):
        raise CheckpointError(f"{path}: checkpoint content is malformed (meta is not an object)")
    old_map, new_map = old_meta.get("map_digest"), meta.get("map_digest")
    if old_map is not None and new_map is not None and old_map != new_map:
        raise CheckpointError(
            f"{path}: the map {meta.get('map')!r} is not the one the run started on"
            f" (its content changed: digest {new_map[:12]}, the checkpoint's {old_map[:12]})"
        )
    # a setting absent from an old checkpoint was at its default, but "context" is absent
    # from every plain run's: a contextual resume of a plain run is another kind of run
    kinds = ["contextual GP" if "context" in m else "plain GP" for m in (old_meta, meta)]
    if kinds[0] != kinds[1]:
        raise CheckpointError(
            f"{path}: checkpoint is of another run: a {kinds[0]} run, and this is {kinds[1]}"
        )
    differ = {
        k: (old_meta[k], v)
        for k, v in meta.items()
        if k in old_meta and k not in ignore and old_meta[k] != v
    }
    if differ:
        raise CheckpointError(f"{path}: checkpoint is of another run: {differ}")
