import json

import numpy as np
import pytest
from deap import base, creator

from soldier_deap.records import BattleRecord, Outcomes
from soldier_deap.rules import DEFAULT_RULES, Rules
from soldier_deap.scores import (
    FITNESSES,
    Tally,
    battle_points,
    format_rates,
    get_fitness,
    points_fitness,
    rates,
    staged_fitness,
    staged_paper_fitness,
    summary,
    wilson,
)


def rec(battle=0, found=False, given=0, taken=0, win=False, loss=False, steps=100, cells=1):
    return BattleRecord(battle, found, given, taken, win, loss, steps, cells)


# (record, points computed by hand)
HAND_BATTLES = [
    # a draw standing still, never finding the enemy
    (rec(), 0.0),
    # a draw walking over 21 cells: 20 new cells * 1/20
    (rec(cells=21), 1.0),
    # found, hit it once, hit once, draw, 41 cells: 2 + 10 + 50 - 15
    (rec(found=True, given=1, taken=1, cells=41), 47.0),
    # perfect win at step 30, 11 cells: 0.5 + 10 + 50 + 50 + 50 + 70 * 0.5
    (rec(found=True, given=2, win=True, steps=30, cells=11), 195.5),
    # win at step 60 after being hit once, 5 cells: 0.2 + 10 + 50 + 50 + 20 - 15
    (rec(found=True, given=2, taken=1, win=True, steps=60, cells=5), 115.2),
    # loss at step 12 without finding or hitting, 3 cells: 0.1 - 15 - 80
    (rec(taken=2, loss=True, steps=12, cells=3), -94.9),
    # loss after hitting once: 10 + 50 - 15 - 80
    (rec(found=True, given=1, taken=2, loss=True, steps=40), -35.0),
    # both die at step 50, 2 cells: win and loss points, not perfect
    # 0.05 + 10 + 50 + 50 + 25 - 15 - 80
    (rec(found=True, given=2, taken=2, win=True, loss=True, steps=50, cells=2), 40.05),
    # win at the last step: no step left, 1 cell: 10 + 50 + 50 + 50
    (rec(found=True, given=2, win=True, steps=100), 160.0),
]


def outcomes_of(records):
    return Outcomes.from_records([r for r in records])


def test_battle_points_by_hand():
    out = outcomes_of([r for r, _ in HAND_BATTLES])
    points = battle_points(out, DEFAULT_RULES)
    assert points.dtype == np.float64 and points.shape == (len(HAND_BATTLES),)
    for (r, expected), got in zip(HAND_BATTLES, points, strict=True):
        assert got == pytest.approx(expected, abs=1e-12), r


def test_battle_points_use_rules_steps():
    out = outcomes_of([rec(found=True, given=2, win=True, steps=30, cells=1)])
    assert battle_points(out, Rules(steps=50))[0] == 10 + 50 + 50 + 50 + 10.0
    assert battle_points(out, Rules(steps=30))[0] == 160.0


def test_points_fitness_is_mean():
    out = outcomes_of([r for r, _ in HAND_BATTLES])
    t = Tally.from_outcomes(out, DEFAULT_RULES)
    expected = sum(p for _, p in HAND_BATTLES) / len(HAND_BATTLES)
    assert points_fitness(t) == pytest.approx(expected, abs=1e-12)
    assert t.points_sum == pytest.approx(sum(p for _, p in HAND_BATTLES), abs=1e-9)


def test_tally_counts():
    out = outcomes_of([r for r, _ in HAND_BATTLES])
    t = Tally.from_outcomes(out)
    assert t.n == 9
    assert t.found == 6
    assert t.wins == 4
    assert t.perfect == 2
    assert t.losses == 3
    assert t.draws == 3
    assert t.hits_given_any == 6
    assert t.hits_taken_any == 5
    assert t.steps_sum == 100 * 3 + 30 + 60 + 12 + 40 + 50 + 100


def test_tally_empty_and_errors():
    t = Tally.empty()
    assert t.n == 0 and t.points_sum == 0.0
    assert Tally.from_outcomes(Outcomes.empty()) == t
    for f in (points_fitness, staged_fitness, staged_paper_fitness, rates):
        with pytest.raises(ValueError, match="no battles"):
            f(t)


def random_outcomes(n, seed):
    rng = np.random.default_rng(seed)
    win = rng.random(n) < 0.4
    loss = rng.random(n) < 0.3
    taken = np.where(loss, 2, rng.integers(0, 2, n))
    given = np.where(win, 2, rng.integers(0, 2, n))
    steps = np.where(win | loss, rng.integers(1, 101, n), 100)
    return Outcomes(
        found=rng.random(n) < 0.7,
        hits_given=given,
        hits_taken=taken,
        win=win,
        loss=loss,
        steps=steps,
        cells=rng.integers(1, 200, n),
    )


def test_tally_addition_equals_tally_of_concatenation():
    parts = [random_outcomes(n, seed) for seed, n in enumerate([0, 1, 17, 500, 1234])]
    whole = Tally.from_outcomes(Outcomes.concatenate(parts))
    tallies = [Tally.from_outcomes(p) for p in parts]
    total = Tally.empty()
    for t in tallies:
        total = total + t
    assert total == whole
    assert sum(tallies) == whole
    assert sum(reversed(tallies), Tally.empty()) == whole
    assert points_fitness(total) == points_fitness(whole)
    assert staged_fitness(total) == staged_fitness(whole)


def test_tally_add_other_type():
    with pytest.raises(TypeError):
        Tally.empty() + 1


def tally(n, found=0, wins=0, perfect=0, losses=0):
    return Tally(n=n, found=found, wins=wins, perfect=perfect, losses=losses)


def test_staged_stage_boundaries():
    # f1 = 0.5 exactly is stage 1
    assert staged_fitness(tally(10, found=5)) == (1, 0.5)
    assert staged_fitness(tally(1000, found=500)) == (1, 0.5)
    # just above 0.5 is stage 2
    assert staged_fitness(tally(1000, found=501))[0] == 2
    assert staged_fitness(tally(10, found=6))[0] == 2
    # f1 = 0.9 exactly is stage 2
    assert staged_fitness(tally(10, found=9))[0] == 2
    assert staged_fitness(tally(1000, found=900))[0] == 2
    assert staged_fitness(tally(30, found=27))[0] == 2
    # just above 0.9 is stage 3
    assert staged_fitness(tally(1000, found=901))[0] == 3
    assert staged_fitness(tally(10, found=10))[0] == 3
    # low stage 1
    assert staged_fitness(tally(10, found=0)) == (1, 0.0)


def test_staged_values_as_written():
    # stage 2: N=10, F1=7, F2=3, S1=4, P1=2
    t = tally(10, found=7, wins=4, perfect=2, losses=3)
    f2 = 5 * (7 - 3) + 4 + 2 * 2 + 0.7
    assert staged_fitness(t) == (2, f2)
    assert staged_paper_fitness(t) == f2
    # stage 3: N=10, F1=10, F2=0, S1=8, P1=5, D1=3, S2=2
    t = tally(10, found=10, wins=8, perfect=5, losses=3)
    f2 = 5 * (10 - 0) + 8 + 2 * 5 + 1.0
    f3 = 300 * (5 - (3 + 2)) + 100 * (8 - (3 + 2)) + 10 * 5 - 10 * 0 + f2
    assert staged_fitness(t) == (3, f3)
    assert staged_paper_fitness(t) == f3
    # the paper's single number is not monotone across stages
    weak3 = tally(10, found=10, wins=0, perfect=0, losses=10)
    strong2 = tally(10, found=9, wins=9, perfect=9, losses=0)
    assert staged_paper_fitness(weak3) < staged_paper_fitness(strong2)


def make_fitness_class(name, weights):
    full = f"FitnessScoresTest_{name}"
    if not hasattr(creator, full):
        creator.create(full, base.Fitness, weights=weights)
    return getattr(creator, full)


def test_staged_ordering_as_deap_compares():
    values, weights = FITNESSES["staged"]
    assert weights == (1.0, 1.0)
    fitness = make_fitness_class("staged", weights)

    def fit(t):
        f = fitness()
        f.values = values(t)
        return f

    # the worst stage-3 tally beats the best stage-2 tally, which beats any stage 1
    worst3 = fit(tally(100, found=91, wins=0, perfect=0, losses=100))
    best2 = fit(tally(100, found=90, wins=100, perfect=100, losses=0))
    best1 = fit(tally(100, found=50, wins=100, perfect=100, losses=0))
    worst2 = fit(tally(100, found=51, wins=0, perfect=0, losses=100))
    assert worst3 > best2 > worst2 > best1
    assert staged_paper_fitness(tally(100, found=91, losses=100)) < 0  # f3 alone is far below
    # within a stage, the paper's formula decides
    a = fit(tally(100, found=95, wins=60, perfect=40, losses=20))
    b = fit(tally(100, found=95, wins=61, perfect=40, losses=20))
    assert b > a


def test_fitness_registry():
    assert set(FITNESSES) == {"points", "staged", "staged-paper", "staged-wins"}
    t = Tally.from_outcomes(outcomes_of([r for r, _ in HAND_BATTLES]))
    values, weights = get_fitness("points")
    assert values(t) == (points_fitness(t),) and weights == (1.0,)
    values, weights = get_fitness("staged")
    stage, value = staged_fitness(t)
    assert values(t) == (float(stage), value)
    assert all(isinstance(v, float) for v in values(t))
    values, weights = get_fitness("staged-paper")
    assert values(t) == (staged_paper_fitness(t),) and weights == (1.0,)
    for name, spec in FITNESSES.items():
        assert len(spec.values(t)) == len(spec.weights), name
    with pytest.raises(ValueError) as info:
        get_fitness("nope")
    for name in FITNESSES:
        assert name in str(info.value)


def test_staged_wins_pays_wins_not_draws():
    values, weights = FITNESSES["staged-wins"]
    fitness = make_fitness_class("staged-wins", weights)

    def fit(t):
        f = fitness()
        f.values = values(t)
        return f

    # stage 1 is the paper's: finding in at most half the battles
    assert values(tally(100, found=50, wins=10, perfect=5, losses=10)) == (1.0, 0.5)
    # the hider (finds, never fights) loses to a fighter that wins one fight in ten lost
    hider = fit(tally(100, found=95, wins=0, perfect=0, losses=0))
    fighter = fit(tally(100, found=95, wins=6, perfect=0, losses=50))
    assert fighter > hider
    # the paper's staged fitness prefers the hider: the trap this fitness removes
    staged_values = FITNESSES["staged"].values
    assert staged_values(tally(100, found=95, wins=6, perfect=0, losses=50)) < staged_values(
        tally(100, found=95, wins=0, perfect=0, losses=0)
    )
    # a perfect win is worth more than a win, a loss costs
    assert fit(tally(100, found=95, wins=60, perfect=31, losses=20)) > fit(
        tally(100, found=95, wins=60, perfect=30, losses=20)
    )
    assert fit(tally(100, found=95, wins=60, perfect=30, losses=19)) > fit(
        tally(100, found=95, wins=60, perfect=30, losses=20)
    )
    stage, value = values(tally(100, found=95, wins=60, perfect=30, losses=20))
    assert stage == 2.0 and value == pytest.approx((60 + 15 - 2 + 9.5) / 100)


def test_battle_cases_rank_the_stages_of_a_battle():
    from soldier_deap.scores import battle_cases

    o = outcomes_of([r for r, _ in HAND_BATTLES])
    cases = battle_cases(o)
    assert cases.dtype == np.int8 and cases.shape == (len(o),)
    for i in range(len(o)):
        expected = (
            4 if o.win[i] and o.hits_taken[i] == 0
            else 3 if o.win[i]
            else 2 if o.hits_given[i] > 0
            else 1 if o.found[i]
            else 0
        )  # fmt: skip
        assert cases[i] == expected, i


def test_survive_cases_rank_a_draw_above_a_loss_and_keep_the_stages():
    from soldier_deap.scores import CASE_LEVELS, case_scores

    o = outcomes_of([r for r, _ in HAND_BATTLES])
    cases = case_scores(o, "survive")
    assert cases.dtype == np.int8 and cases.shape == (len(o),)
    for i in range(len(o)):
        expected = (
            0 if not o.found[i]
            else 6 if o.win[i] and o.hits_taken[i] == 0
            else 5 if o.win[i]
            else (3 if not o.loss[i] else 1) + (o.hits_given[i] > 0)
        )  # fmt: skip
        assert cases[i] == expected, i
    assert {int(c) for c in cases} >= {0, 2, 4, 5, 6}  # a loss and a draw (both hit), wins
    assert np.array_equal(case_scores(o), CASE_LEVELS["staged"](o))
    with pytest.raises(
        ValueError, match="unknown case levels 'best'; known: staged, survive, close, approach"
    ):
        case_scores(o, "best")


def test_close_cases_keep_the_outcome_first_and_rank_a_closer_free_shot_higher():
    from soldier_deap.scores import case_scores

    o = outcomes_of([r for r, _ in HAND_BATTLES])
    survive = case_scores(o, "survive").astype(int)
    shots = np.array([-1, 200, 64, 40, 25, 9, 4, 1][: len(o)] * (len(o) // 8 + 1))[: len(o)]
    o.unseen_shot = shots.astype(np.int16)
    close = case_scores(o, "close")
    assert close.dtype == np.int8
    band = {-1: 0, 200: 1, 64: 2, 40: 2, 25: 3, 9: 3, 4: 4, 1: 4}  # > 8, 5-8, 2-5, <= 2 cells
    for i in range(len(o)):
        assert close[i] == 5 * survive[i] + band[int(shots[i])], i
    # the outcome decides first: any battle of a better outcome ranks above, whatever its shot
    order = np.argsort(close, kind="stable")
    assert np.all(np.diff(survive[order]) >= 0)
    # outcomes made without the field have no free shots: close is survive times 5
    plain = outcomes_of([r for r, _ in HAND_BATTLES])
    assert np.array_equal(case_scores(plain, "close"), 5 * case_scores(plain, "survive"))


def test_approach_cases_give_each_battle_its_outcome_and_a_closeness_case():
    from soldier_deap.scores import APPROACH_CELLS, case_scores

    o = outcomes_of([r for r, _ in HAND_BATTLES])
    survive = case_scores(o, "survive")
    shots = np.array([-1, 400, 225, 196, 9, 8, 2, 1] * (len(o) // 8 + 1))[: len(o)]
    o.unseen_shot = shots.astype(np.int16)
    cases = case_scores(o, "approach")
    assert cases.dtype == np.int8 and cases.shape == (2 * len(o),)
    assert np.array_equal(cases[0::2], survive)
    # whole cells, rounded up: 20 and 15 cells are the floor, 15 from the next cell
    level = {-1: 0, 400: 1, 225: 1, 196: 2, 9: 13, 8: 13, 2: 14, 1: 15}
    assert level[1] == 1 + APPROACH_CELLS - 1
    for i in range(len(o)):
        assert cases[2 * i + 1] == level[int(shots[i])], i
    # a battle's cases sit side by side, so a pack's flat cases reshape to one row each
    double = outcomes_of([r for r, _ in HAND_BATTLES] * 2)
    double.unseen_shot = np.concatenate([shots, shots]).astype(np.int16)
    rows = case_scores(double, "approach").reshape(2, -1)
    assert np.array_equal(rows[0], cases) and np.array_equal(rows[1], cases)


def test_fitness_registry_pickles():
    import pickle

    for spec in FITNESSES.values():
        assert pickle.loads(pickle.dumps(spec)) == spec


@pytest.mark.parametrize(
    "k, n, low, high",
    [
        (0, 10, 0.0, 0.2775),
        (5, 10, 0.2366, 0.7634),
        (10, 10, 0.7225, 1.0),
        (1, 10, 0.0179, 0.4042),
        (30, 100, 0.2189, 0.3958),
        (0, 1, 0.0, 0.7935),
    ],
)
def test_wilson_known_values(k, n, low, high):
    lo, hi = wilson(k, n)
    assert lo == pytest.approx(low, abs=5e-5)
    assert hi == pytest.approx(high, abs=5e-5)
    assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_wilson_edges_exact_and_errors():
    assert wilson(0, 10)[0] == 0.0
    assert wilson(10, 10)[1] == 1.0
    lo, hi = wilson(5, 10)
    assert lo + hi == pytest.approx(1.0)
    for k, n in [(0, 0), (-1, 10), (11, 10)]:
        with pytest.raises(ValueError):
            wilson(k, n)
    # a wider z gives a wider interval
    assert wilson(5, 10, z=3.0)[0] < lo


def test_rates_and_summary():
    t = tally(1000, found=800, wins=450, perfect=301, losses=300)
    t = Tally(**{**t.to_dict(), "draws": 250, "steps_sum": 57300, "points_twentieths": 1000})
    r = rates(t)
    assert r["n"] == 1000
    assert r["perfect"]["rate"] == 0.301
    assert r["success"]["rate"] == 0.45
    assert r["found"]["rate"] == 0.8
    assert r["killed"]["rate"] == 0.3
    assert r["draws"]["rate"] == 0.25
    assert r["mean_steps"] == 57.3
    for key in ("perfect", "success", "found", "killed", "draws"):
        assert (r[key]["low"], r[key]["high"]) == wilson(r[key]["count"], 1000)
    s = summary(t, DEFAULT_RULES)
    json.dumps(s)
    assert s["points"] == 0.05
    assert s["staged"] == {"stage": 2, "value": staged_fitness(t)[1]}
    assert s["staged_paper"] == staged_paper_fitness(t)
    assert s["rules"] == DEFAULT_RULES.to_dict()
    assert s["perfect"] == r["perfect"]


def test_format_rates():
    t = Tally(n=1000, found=800, wins=450, perfect=301, losses=300, draws=250, steps_sum=57300)
    text = format_rates(t)
    lines = text.splitlines()
    assert lines[0].startswith("Perfect test:")
    assert "30.1% [27.3, 33.0]" in lines[0]
    assert "45.0%" in lines[1] and lines[1].startswith("Successful test:")
    assert "80.0%" in lines[2] and "30.0%" in lines[3] and "25.0%" in lines[4]
    assert "1000" in lines[5] and "57.3" in lines[5]
    # aligned: the numbers start in the same column
    columns = {line.index("%") for line in lines[:5]}
    assert len(columns) == 1
