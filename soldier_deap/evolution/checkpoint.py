"""Checkpoints: the whole state of a run as one JSON file, written atomically.

A checkpoint is not a pickle: programs are their behaviour lines (read back
by the parser, never by ``eval``), fitnesses and tallies are numbers, the
random state is the list of ``random.getstate()``. A digest over the content
detects a damaged file, and a ``format`` field a foreign one; either is
refused with a :class:`CheckpointError` that names the file.
"""

import hashlib
import json
import os

from deap import tools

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


def _entry(ind):
    if isinstance(ind, list) and ind and isinstance(ind[0], Gene):
        content = {"genes": [{"point": g.point, "program": str(g.tree)} for g in ind]}
    else:
        content = {"program": str(ind)}
    return {
        **content,
        "fitness": list(ind.fitness.values) if ind.fitness.valid else None,
        "tally": ind.tally.to_dict() if getattr(ind, "tally", None) is not None else None,
    }


def state_to_json(state, meta):
    """Return the JSON-ready dict of ``state``; ``meta`` (JSON-ready) describes the run."""
    version, internal, gauss = state.random_state
    body = {
        "format": FORMAT,
        "version": VERSION,
        "meta": meta,
        "generation": state.generation,
        "elapsed": state.elapsed,
        "population": [_entry(ind) for ind in state.population],
        "hall_of_fame": {
            "maxsize": state.hall_of_fame.maxsize,
            "items": [_entry(ind) for ind in state.hall_of_fame],
        },
        "logbook": logbook_entries(state.logbook),
        "random_state": [version, list(internal), gauss],
        "extra": state.extra,
    }
    body = to_strict_json(body)  # an overflowed fitness is "Infinity", not Infinity
    return {**body, "digest": _digest(body)}


def save_checkpoint(path, state, meta):
    """Write ``state`` to ``path`` atomically (temporary file, fsync, rename)."""
    write_text(path, dumps(state_to_json(state, meta)), fsync=True)


def read_checkpoint(path):
    """Read and verify a checkpoint file; return its JSON dict.

    Raises :class:`CheckpointError` for a missing, damaged or foreign file.
    """
    path = os.fspath(path)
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


def load_checkpoint(path, toolbox):
    """Return ``(RunState, meta)`` of a checkpoint, its programs parsed for ``toolbox.pset``.

    Raises :class:`CheckpointError` naming the file when it cannot be used.
    """
    data = read_checkpoint(path)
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
    differ = {
        k: (old_meta[k], v)
        for k, v in meta.items()
        if k in old_meta and k not in ignore and old_meta[k] != v
    }
    if differ:
        raise CheckpointError(f"{path}: checkpoint is of another run: {differ}")
