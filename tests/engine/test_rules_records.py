"""The reference engine against RULES.md section 8, Scores: the battle record and its scores.

Each test is named for the rule it checks; situations are pictures (see
:mod:`tests.engine.situations`).
"""

from soldier_deap import codes
from soldier_deap.engine.reference import Battle
from soldier_deap.records import Outcomes
from soldier_deap.rules import Rules
from soldier_deap.scores import Tally, points_fitness, staged_fitness

from .situations import (
    ALWAYS_HIT,
    QUIET,
    ROW,
    E,
    W,
    compiled,
    paper,
    scene,
)

# == Section 8: the battle record and its scores ==============================


def test_the_record_counts_the_cells_stood_on_including_the_first():
    # g (2,2) walks east to x = 6, then goes back and forth between x = 5 and 6
    main = "IFXGT(5, UNDO_MOVE, MOVE_FORWARD)"
    b = scene(QUIET, good=E, main=main, rules=Rules(steps=12))
    record = b.play()
    assert record.cells == 5 and record.steps == 12 and record.draw


def test_the_record_of_a_perfect_win():
    b = scene(ROW, good=E, bad=E, main="SHOOT", rules=ALWAYS_HIT)
    b.bad.health = codes.INJURED
    record = b.play()
    assert record.found and record.win and not record.loss and record.perfect
    assert (record.hits_given, record.hits_taken, record.steps, record.cells) == (2, 0, 1, 1)
    tally = Tally.from_outcomes(Outcomes.from_records([record]))
    assert points_fitness(tally) == 10 + 50 + 50 + 50 + 0.5 * 99


def test_a_battle_in_which_both_die_scores_a_win_and_a_loss():
    b = scene(ROW, good=E, bad=W, main="SHOOT", rules=ALWAYS_HIT)
    b.good.health = b.bad.health = codes.INJURED
    record = b.play()
    tally = Tally.from_outcomes(Outcomes.from_records([record]))
    assert tally.wins == tally.losses == 1 and tally.perfect == 0
    assert points_fitness(tally) == 10 + 50 + 50 + 0.5 * 99 - 15 - 80


def test_staged_fitness_of_played_battles():
    won = scene(ROW, good=E, bad=E, main="SHOOT", rules=ALWAYS_HIT)
    won.bad.health = codes.INJURED
    idle = Battle([compiled("0.0")], paper(), seed=0, index=1)
    records = [won.play(), idle.play()]
    assert not records[1].found
    tally = Tally.from_outcomes(Outcomes.from_records(records))
    assert staged_fitness(tally) == (1, 0.5)
    tally = Tally.from_outcomes(Outcomes.from_records([records[0]] * 3))
    f2 = 5 * 3 + 3 + 2 * 3 + 1.0
    assert staged_fitness(tally) == (3, 300 * 3 + 100 * 3 + 10 * 3 + f2)
