"""Checkpoints: strict JSON, malformed content refused before anything is written."""

import json
import math
import os
import threading

import pytest

from soldier_deap.arena import get_arena
from soldier_deap.atomic import from_strict_json, to_strict_json
from soldier_deap.evolution import checkpoint
from soldier_deap.evolution.algorithms import eaSoldier, new_state
from soldier_deap.evolution.checkpoint import (
    CheckpointError,
    _digest,
    check_same_run,
    load_checkpoint,
    read_checkpoint,
    save_checkpoint,
    wait_for_checkpoints,
)
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox


@pytest.fixture(scope="module")
def one_generation():
    toolbox = make_toolbox(GPConfig(battles=6), get_arena(), seed=1)
    state = new_state(toolbox, 8, 1)
    eaSoldier(state, toolbox, 1)
    return state, toolbox


def test_non_finite_numbers_are_strings_in_the_file_and_floats_when_read(one_generation, tmp_path):
    state, toolbox = one_generation
    path = tmp_path / "c.json"
    meta = {"values": [math.inf, -math.inf, math.nan, 1.5]}
    save_checkpoint(path, state, meta)

    def refuse(constant):
        raise ValueError(constant)

    json.loads(path.read_text(), parse_constant=refuse)  # strict JSON
    _, read_meta = load_checkpoint(path, toolbox)
    assert read_meta == {"values": [math.inf, -math.inf, math.nan, 1.5]}  # one math.nan
    assert from_strict_json(to_strict_json(meta)) == read_meta


def _craft(path, good, **changes):
    body = {k: v for k, v in good.items() if k != "digest"}
    body.update(changes)
    path.write_text(json.dumps({**body, "digest": _digest(body)}))


@pytest.mark.parametrize(
    ("logbook", "reason"),
    [
        ([{}], "logbook entry 0 lacks gen, nevals, seconds, best, fitness, size"),
        ([7], "logbook entry 0 is not an object"),
        ("first", "logbook entry 0 is not an object"),
    ],
)
def test_a_crafted_logbook_is_refused_when_loaded(one_generation, tmp_path, logbook, reason):
    state, toolbox = one_generation
    path = tmp_path / "c.json"
    save_checkpoint(path, state, {})
    good = read_checkpoint(path)
    entry = dict(good["logbook"][0], gen=3)
    _craft(path, good, logbook=logbook)
    with pytest.raises(CheckpointError, match=f"malformed.*{reason}"):
        load_checkpoint(path, toolbox)
    _craft(path, good, logbook=[entry])
    with pytest.raises(CheckpointError, match="logbook entry 0 is not generation 0's"):
        load_checkpoint(path, toolbox)


def test_a_resume_names_a_changed_map_and_ignores_the_budget():
    old = {"map": "m.txt", "map_digest": "a" * 64, "seed": 1, "minutes": 4}
    check_same_run("c.json", old, {**old, "minutes": 10})
    with pytest.raises(CheckpointError, match=r"^c.json: the map 'm.txt' is not the one"):
        check_same_run("c.json", old, {**old, "map_digest": "b" * 64})
    with pytest.raises(CheckpointError, match=r"another run: \{'seed': \(1, 2\)\}"):
        check_same_run("c.json", old, {**old, "seed": 2})
    # plain and contextual runs never resume each other ("context" only in the latter's)
    contextual = {**old, "context": "rooms"}
    check_same_run("c.json", contextual, {**contextual, "minutes": 10})
    with pytest.raises(CheckpointError, match=r"a plain GP run, and this is contextual GP$"):
        check_same_run("c.json", old, contextual)
    with pytest.raises(CheckpointError, match=r"a contextual GP run, and this is plain GP$"):
        check_same_run("c.json", contextual, old)


def test_a_background_checkpoint_is_the_state_when_asked_not_after(
    one_generation, tmp_path, monkeypatch
):
    state, toolbox = one_generation
    now, later = tmp_path / "now.json", tmp_path / "later.json"
    save_checkpoint(now, state, {"m": 1})  # what the checkpoint must hold
    population = [toolbox.clone(ind) for ind in state.population]
    saved, state.population = state.population, population
    go = threading.Event()
    serialise = checkpoint.snapshot_to_json

    def after_the_changes(snap):  # the writer thread works only once the state changed
        assert go.wait(30)
        return serialise(snap)

    monkeypatch.setattr(checkpoint, "snapshot_to_json", after_the_changes)
    try:
        save_checkpoint(later, state, {"m": 1}, wait=False)
        for ind in population:  # the next generation evaluates them in place meanwhile
            ind.fitness.values = (1.0, 2.0)
        state.extra["changed"] = True
        go.set()
        wait_for_checkpoints()
    finally:
        state.population = saved
        state.extra.pop("changed", None)
    assert later.read_text() == now.read_text()


def test_a_failed_background_write_is_raised_by_the_next_call(
    one_generation, tmp_path, monkeypatch
):
    state, _ = one_generation
    path = tmp_path / "c.json"
    save_checkpoint(path, state, {"n": 1})
    before = path.read_bytes()
    real = os.replace

    def fail(source, destination):
        raise OSError(28, "No space left on device", source)

    monkeypatch.setattr(os, "replace", fail)
    save_checkpoint(path, state, {"n": 2}, wait=False)  # returns at once
    with pytest.raises(OSError, match="No space left") as raised:
        wait_for_checkpoints()
    assert raised.value.filename == str(path)
    monkeypatch.setattr(os, "replace", real)
    assert path.read_bytes() == before and os.listdir(tmp_path) == ["c.json"]
    wait_for_checkpoints()  # the error was raised once, not again


def test_a_ctrl_c_in_a_held_block_comes_at_its_end():
    import signal
    import time

    finished = []
    with pytest.raises(KeyboardInterrupt):
        with checkpoint._signals_held():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.1)  # the handler has had every chance to run
            finished.append(True)
    assert finished == [True]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_ctrl_c_while_waiting_for_a_write_leaves_it_waited_for(
    one_generation, tmp_path, monkeypatch
):
    import signal

    state, _ = one_generation
    path = tmp_path / "c.json"
    go = threading.Event()
    serialise = checkpoint.snapshot_to_json

    def slow(snap):
        assert go.wait(30)
        return serialise(snap)

    monkeypatch.setattr(checkpoint, "snapshot_to_json", slow)
    save_checkpoint(path, state, {"n": 3}, wait=False)
    threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()
    with pytest.raises(KeyboardInterrupt):
        wait_for_checkpoints()  # Ctrl-C while the write is going on
    threading.Timer(0.3, go.set).start()
    # the next wait still waits for that write (CPython 3.11's Thread.join would not)
    assert read_checkpoint(path)["meta"] == {"n": 3}


def test_the_pacer_spaces_checkpoints_by_their_cost():
    pacer = checkpoint.Pacer(0.05)
    assert pacer.due(0.0)  # the first is due at once
    pacer.spent(10.0, 0.2)  # 0.2 s at a 5% share: the next 4 s later
    assert not pacer.due(13.9) and pacer.due(14.0)
    every = checkpoint.Pacer(1.0)
    every.spent(10.0, 100.0)
    assert every.due(10.0)
    with pytest.raises(ValueError, match="share of checkpoints must be > 0, got 0"):
        checkpoint.Pacer(0)
