"""The champion's choice (soldier_deap.evolution.champion): pool, screening, criteria, runs."""

import dataclasses
import json

import pytest

from soldier_deap.arena import get_arena
from soldier_deap.evolution import champion
from soldier_deap.evolution.checkpoint import read_checkpoint
from soldier_deap.evolution.evaluate import tallies_of
from soldier_deap.evolution.run import run
from soldier_deap.evolution.settings import RunSettings
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.programs.files import load_behaviour
from soldier_deap.scores import Tally, get_fitness

EXAMPLES = ("idle", "scout", "turn_and_shoot", "wall_walker")


@pytest.fixture(scope="module")
def stack():
    toolbox = make_toolbox(GPConfig(battles=10), get_arena(), seed=2)
    programs = {n: toolbox.individual_from(load_behaviour(n).tree) for n in EXAMPLES}
    return toolbox, programs


def test_the_pool_holds_each_program_once_the_hall_of_fame_first(stack):
    toolbox, p = stack
    copy = toolbox.individual_from(load_behaviour("scout").tree)
    pool = champion.champion_pool([p["scout"], p["idle"]], [copy, p["wall_walker"], p["idle"]])
    assert [str(i) for i in pool] == [str(p[n]) for n in ("scout", "idle", "wall_walker")]
    assert pool[0] is p["scout"]  # the first appearance is kept, not the population's copy
    with_extra = champion.champion_pool([p["idle"]], [p["scout"]], extra=[p["wall_walker"]])
    assert [str(i) for i in with_extra] == [str(p[n]) for n in ("idle", "wall_walker", "scout")]
    assert champion.champion_pool([p["idle"]]) == [p["idle"]]


def test_success_ranks_by_wins_and_fitness_by_the_runs_fitness():
    # more wins, no perfect win; fewer wins, many perfect: staged-wins prefers the second
    winner = Tally(n=100, found=90, wins=60, perfect=0, losses=30, draws=10)
    perfect = Tally(n=100, found=90, wins=55, perfect=40, losses=35, draws=10)
    by_success = champion.ranking("success", "staged-wins")
    by_fitness = champion.ranking("fitness", "staged-wins")
    assert by_success(winner) > by_success(perfect)
    assert by_fitness(perfect) > by_fitness(winner)
    assert by_fitness(winner) == get_fitness("staged-wins").values(winner)
    with pytest.raises(ValueError, match="unknown champion criterion 'luck'"):
        champion.ranking("luck", "staged")


def test_screening_keeps_the_best_on_battles_of_its_own(stack):
    toolbox, p = stack
    candidates = [p[n] for n in EXAMPLES]
    wins = [t.wins for t in tallies_of(candidates, dataclasses.replace(toolbox.spec, battles=300),
                                       0, first_battle=champion.SCREEN_FIRST_BATTLE)]  # fmt: skip
    kept = champion.screen_candidates(candidates, toolbox.spec, 300, 2, by="success")
    assert len(kept) == 2 and wins[kept[0]] >= wins[kept[1]]
    assert all(wins[k] >= w for k in kept for i, w in enumerate(wins) if i not in kept)
    assert EXAMPLES.index("idle") not in kept  # it never wins
    # as many candidates as kept: all of them, in order, no battle played
    assert champion.screen_candidates(candidates[:2], toolbox.spec, 300, 2) == [0, 1]
    with pytest.raises(ValueError, match="keep >= 1"):
        champion.screen_candidates(candidates, toolbox.spec, 300, 0)


def test_the_champion_is_the_finalist_best_by_the_criterion(stack):
    toolbox, p = stack
    candidates = [p[n] for n in EXAMPLES]
    for by in champion.CRITERIA:
        index, tallies = champion.choose_champion(candidates, toolbox.spec, 400, by=by)
        key = champion.ranking(by, toolbox.spec.fitness)
        assert all(key(tallies[index]) >= key(t) for t in tallies), by
        assert [t.n for t in tallies] == [400] * len(candidates)
    with pytest.raises(ValueError, match="need candidates"):
        champion.choose_champion([], toolbox.spec, 400)


TINY = dict(population=16, generations=3, battles=8, test_battles=0, seed=4, quiet=True)


def test_a_run_chooses_from_its_population_and_a_resume_chooses_the_same(tmp_path):
    settings = RunSettings(**TINY, screen_battles=30, finalists=3, validation_battles=60)
    first = run(dataclasses.replace(settings, out=str(tmp_path / "a")))
    v = first.validation
    assert (v["pool"], v["by"], v["screen_battles"], v["battles"]) == (
        "population",
        "success",
        30,
        60,
    )
    assert 3 < v["candidates"] <= 16 + 10 and len(v["success"]) == 3
    best = (tmp_path / "a" / "best.txt").read_text()
    assert "best of 3 finalists (of " in best and "by success on 60 validation battles" in best
    # the checkpoint's last generation, resumed with no generation left: the same choice
    checkpoint = str(tmp_path / "a" / "checkpoint.json")
    assert read_checkpoint(checkpoint)["generation"] == 3
    choice = dict(screen_battles=30, finalists=3, validation_battles=60)
    again = run(RunSettings(resume=checkpoint, generations=3, out=str(tmp_path / "b"),
                            test_battles=0, quiet=True, **choice))  # fmt: skip
    assert again.generations == 3 and again.validation == {
        **v,
        "seconds": again.validation["seconds"],
    }
    assert (tmp_path / "b" / "best.txt").read_text() == best


def test_the_paper_preset_chooses_by_fitness_among_the_hall_of_fame(tmp_path):
    result = run(RunSettings(**TINY, preset="paper", validation_battles=40, out=str(tmp_path)))
    v = result.validation
    assert (v["pool"], v["by"], v["screen_battles"]) == ("hall-of-fame", "staged fitness", 0)
    assert v["candidates"] == len(v["success"]) <= 10
    text = json.loads((tmp_path / "test.json").read_text())["validation"]
    assert text["pool"] == "hall-of-fame"
    assert "by staged fitness (not success)" in (tmp_path / "best.txt").read_text()


def test_a_timed_run_keeps_the_choices_battles_out_of_its_generations():
    # the choice plays (pool x screen + finalists x validation) battles, at a generation's pace
    settings = RunSettings(population=1000, battles=120, screen_battles=1000, finalists=25,
                           validation_battles=20000, champion="population")  # fmt: skip
    expected = (1010 * 1000 + 25 * 20000) / (1000 * 120)
    assert champion.choice_seconds(settings, 2.0, 10) == pytest.approx(2.0 * expected)
    paper = dataclasses.replace(settings, champion="hall-of-fame", validation_battles=5000)
    assert champion.choice_seconds(paper, 2.0, 10) == pytest.approx(2.0 * 10 * 5000 / 120_000)
    assert champion.choice_seconds(dataclasses.replace(paper, validation_battles=0), 2.0, 10) == 0


def test_ea_soldier_asks_a_deadline_function_after_each_generation():
    from soldier_deap.evolution.algorithms import eaSoldier, new_state

    toolbox = make_toolbox(GPConfig(battles=6), get_arena(), seed=1)
    state = new_state(toolbox, 12, 1)
    asked = []
    eaSoldier(
        state,
        toolbox,
        5,
        deadline=lambda s: (
            asked.append(s.generation) or (-1.0 if s.generation >= 2 else float("inf"))
        ),
    )
    assert state.generation == 2 and asked == [1, 2]
