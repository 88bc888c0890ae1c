"""Engagements: the openings of battles, checked against the fast engine's outcomes."""

import numpy as np
import pytest

from soldier_deap import rng
from soldier_deap.arena import get_arena
from soldier_deap.cli import main
from soldier_deap.engine.play import play
from soldier_deap.programs.files import load_behaviour
from soldier_deap.review.battle_log import battle_log
from soldier_deap.review.engagements import OPENINGS, engagement_table, engagements, opening


@pytest.mark.parametrize("name", ["champion_stack", "typed_stalker", "turn_and_shoot", "idle"])
def test_the_openings_share_out_the_battles_the_fast_engine_plays(name):
    behaviour, arena = load_behaviour(name), get_arena()
    summary = engagements(behaviour, arena, seed=3, battles=150)
    assert set(summary) == set(OPENINGS)
    assert sum(row["battles"] for row in summary.values()) == 150
    trees, selector = behaviour.for_arena(arena)
    fast = play(
        trees, arena, seed=3, battles=150, pset=behaviour.pset(), selector=selector,
        first_battle=rng.TEST_FIRST_BATTLE,
    )  # fmt: skip
    perfect = fast.win & (fast.hits_taken == 0)
    assert sum(row["win"] for row in summary.values()) == int(np.sum(fast.win))
    assert sum(row["loss"] for row in summary.values()) == int(np.sum(fast.loss))
    assert sum(row["perfect"] for row in summary.values()) == int(np.sum(perfect))
    for key, row in summary.items():
        # a distance for every battle with a shot, none without; soldiers never share a cell
        assert len(row["distances"]) == (0 if key == "no shot" else row["battles"])
        assert all(1.0 <= d <= 19 * 2**0.5 for d in row["distances"])
    # without an aimed shot nobody is hit: every "no shot" battle is a draw
    quiet = summary["no shot"]
    assert quiet["win"] == quiet["loss"] == 0
    if name == "idle":  # it never shoots: a fight, if any, is opened by the enemy
        assert summary["good first"]["battles"] == summary["both at once"]["battles"] == 0


@pytest.mark.parametrize("name", ["champion_stack", "typed_stalker", "champion_typed"])
def test_the_engines_free_first_shot_is_the_opening_the_battle_log_shows(name):
    # Outcomes.unseen_shot (both engines) against opening() of the reference battle log
    behaviour, arena = load_behaviour(name), get_arena()
    trees, selector = behaviour.for_arena(arena)
    fast = play(
        trees, arena, seed=5, battles=120, pset=behaviour.pset(), selector=selector,
        first_battle=rng.TEST_FIRST_BATTLE,
    )  # fmt: skip
    free = 0
    for i in range(120):
        kind, distance = opening(battle_log(behaviour, arena, 5, rng.TEST_FIRST_BATTLE + i))
        if kind == "good first":
            assert fast.unseen_shot[i] == pytest.approx(distance**2), i
            free += 1
        else:
            assert fast.unseen_shot[i] == -1, (i, kind)
    assert free > 20  # these soldiers shoot unseen in a good share of their battles


def test_opening_reads_the_first_aimed_shot_and_the_cells_before_it():
    behaviour, arena = load_behaviour("champion_stack"), get_arena()
    events = battle_log(behaviour, arena, 0, rng.TEST_FIRST_BATTLE)
    name, distance = opening(events)
    step = next(i for i, e in enumerate(events) if e.get("good_aimed") or e.get("bad_shot"))
    before = events[step - 1]
    (gx, gy), (bx, by) = before["good"][:2], before["bad"][:2]
    assert distance == pytest.approx(((gx - bx) ** 2 + (gy - by) ** 2) ** 0.5)
    assert name == {
        (True, False): "good first", (True, True): "both at once", (False, True): "bad first"
    }[(bool(events[step].get("good_aimed")), bool(events[step].get("bad_shot")))]  # fmt: skip


def test_show_engagements_prints_the_table_and_refuses_a_bad_count(capsys):
    assert main(["show", "turn_and_shoot", "--engagements", "60"]) == 0
    out = capsys.readouterr().out
    assert "how 60 test battles on paper began (seed 0):" in out
    rows = [line for line in out.splitlines() if line.startswith("| ") and "opening" not in line]
    assert sum(int(line.split("|")[2]) for line in rows) == 60
    assert engagement_table(engagements(load_behaviour("idle"), get_arena(), battles=5))
    with pytest.raises(ValueError, match="battles >= 1, got 0"):
        engagements(load_behaviour("idle"), get_arena(), battles=0)
    assert main(["show", "idle", "--engagements", "-1"]) == 2
    assert "argument --engagements: must be an integer in 0..10000000, got -1" in (
        capsys.readouterr().err
    )
