"""Battle logs: a battle replays exactly, and its log agrees with the engines."""

import json

import pytest

from soldier_deap import rng
from soldier_deap.arena import get_arena
from soldier_deap.engine.play import play
from soldier_deap.engine.reference import play_reference
from soldier_deap.programs.files import load_behaviour, parse_behaviour
from soldier_deap.review.battle_log import (
    PICKS,
    battle_log,
    find_battle,
    log_record,
    read_log,
    rerun,
    write_log,
)

FIRST = rng.TEST_FIRST_BATTLE
STEP_KEYS = {
    "step", "gene", "action", "moved", "good_shot", "bad_shot", "good_hit", "bad_hit",
    "good_aimed", "good_p", "bad_p", "good", "bad", "ihb", "iwg", "ihb_cells", "iwg_cells",
    "good_sees", "bad_sees", "seen", "hurt_it", "registers",
}  # fmt: skip
SCOUT_LINE = load_behaviour("scout").tree
ROOMS = "# set: stack\n# context: rooms\n" + "".join(
    f"gene {room}: {line}\n"
    for room, line in zip(
        "ABCD",
        [
            str(SCOUT_LINE),
            "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(1, TURN_LEFT, MOVE_FORWARD)), "
            "0.0, 0.0, 0.0, 0.0)",
            str(SCOUT_LINE),
            "RETURN(IFGTZ(TURN_RIGHT, SHOOT, MOVE_LEFT), 0.0, 0.0, 0.0, 0.0)",
        ],
        strict=True,
    )
)


@pytest.fixture(scope="module")
def arena():
    return get_arena("paper")


@pytest.fixture(scope="module")
def scout():
    return load_behaviour("scout")


def test_a_logged_battle_replays_to_the_same_log(arena, scout, tmp_path):
    events = battle_log(scout, arena, 0, FIRST + 4)
    path = tmp_path / "battle.jsonl"
    write_log(path, events)
    lines = path.read_text().splitlines()
    assert len(lines) == len(events) and json.loads(lines[0])["header"]["battle"] == FIRST + 4
    assert read_log(path) == events
    assert rerun(read_log(path)) == events
    assert battle_log(scout, arena, 0, FIRST + 4) == events
    assert battle_log(scout, arena, 1, FIRST + 4) != events
    assert not list(tmp_path.glob("*.tmp*"))


def test_every_step_holds_the_documented_keys(arena, scout):
    events = battle_log(scout, arena, 0, FIRST)
    assert [e["step"] for e in events] == list(range(len(events)))
    for event in events[1:]:
        assert STEP_KEYS <= set(event)
        assert len(event["iwg_cells"]) == event["iwg"] and len(event["registers"]) == 8
        assert (event["good_p"] is not None) == event["good_aimed"]
        assert (event["bad_p"] is not None) == event["bad_shot"]
    assert events[0]["iwg_cells"] == [] and not events[0]["good_sees"]


def test_the_last_step_and_outcome_agree_with_the_battle_record(arena, scout):
    trees, _ = scout.for_arena(arena)
    for battle in range(FIRST, FIRST + 6):
        events = battle_log(scout, arena, 0, battle)
        (record,) = play_reference(trees, scout.pset(), arena, seed=0, battles=[battle])
        assert log_record(events) == record
        assert events[-1]["step"] == record.steps == events[-1]["outcome"]["steps"]
        assert events[-1]["good"][3] == record.hits_taken
        assert events[-1]["bad"][3] == record.hits_given
        assert len({tuple(e["good"][:2]) for e in events}) == record.cells


def test_a_multi_gene_behaviour_logs_its_genes_and_reruns(arena):
    behaviour = parse_behaviour(ROOMS, "rooms.txt")
    trees, selector = behaviour.for_arena(arena)
    outcomes = play(trees, arena, seed=5, battles=4, pset=behaviour.pset(), selector=selector,
                    first_battle=FIRST)  # fmt: skip
    genes_run = set()
    for i in range(4):
        events = battle_log(behaviour, arena, 5, FIRST + i)
        assert log_record(events) == outcomes.record(i)
        assert rerun(events) == events
        genes_run |= {e["gene"] for e in events[1:]}
    header = events[0]["header"]
    assert [g["context"] for g in header["genes"]] == ["A", "B", "C", "D"]
    assert header["source"] == "rooms.txt" and "# context: rooms" in header["behaviour"]
    assert genes_run <= {0, 1, 2, 3} and len(genes_run) > 1


def test_a_log_of_trees_reruns(arena, scout):
    events = battle_log(scout.tree, arena, 2, 17, pset=scout.pset())
    assert events[0]["header"]["source"] is None
    assert rerun(events) == events
    with pytest.raises(ValueError, match="needs their pset"):
        battle_log(scout.tree, arena, 2, 17)


def test_first_loss_is_a_loss_the_reference_engine_confirms(arena, scout):
    index, searched = find_battle(scout, arena, 3, "first-loss")
    trees, _ = scout.for_arena(arena)
    records = play_reference(trees, scout.pset(), arena, seed=3, battles=range(FIRST, index + 1))
    assert searched == len(records) == index - FIRST + 1
    assert records[-1].loss and not any(r.loss for r in records[:-1])
    assert battle_log(scout, arena, 3, index)[-1]["outcome"]["loss"]
    for pick in PICKS:
        index, _ = find_battle(scout, arena, 3, pick)
        assert PICKS[pick](log_record(battle_log(scout, arena, 3, index)))


def test_find_battle_refuses_unknown_picks_and_says_when_none_is_found(arena, scout):
    with pytest.raises(ValueError, match="unknown pick 'first-lose'"):
        find_battle(scout, arena, 0, "first-lose")
    idle = load_behaviour("idle")
    with pytest.raises(ValueError, match="no loss in battles"):
        find_battle(idle, arena, 0, "first-loss", limit=300)


def test_read_log_names_the_bad_line(tmp_path):
    path = tmp_path / "bad.jsonl"
    path.write_text('{"step": 0}\n{"step": 1\n')
    with pytest.raises(ValueError, match=r"bad.jsonl:2: not a JSON line"):
        read_log(path)
    path.write_text('{"step": 0}\n{"step": 2}\n')
    with pytest.raises(ValueError, match=r"bad.jsonl:2: expected the event of step 1"):
        read_log(path)


def test_an_overflowed_register_is_logged_as_strict_json_and_reruns_equal(tmp_path):
    overflow = (
        "RETURN(ADD(STORE_IN_REGISTER(3, ADD(1e308, 1e308)), STORE_IN_REGISTER(4,"
        " SUBTRACT(ADD(1e308, 1e308), ADD(1e308, 1e308)))), 0.0, 0.0, 0.0, 0.0)"
    )
    behaviour = parse_behaviour(f"# set: plain\n{overflow}\n", "overflow.txt")
    events = battle_log(behaviour, get_arena(), 0, FIRST)
    registers = events[1]["registers"]
    assert registers[3] == float("inf") and registers[4] != registers[4]  # inf, NaN
    path = tmp_path / "b.jsonl"
    write_log(path, events)

    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")

    for line in path.read_text().splitlines():
        json.loads(line, parse_constant=refuse)
    assert '"Infinity", "NaN"' in path.read_text()
    read = read_log(path)
    assert read == events and rerun(read) == read
