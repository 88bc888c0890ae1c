"""Issue 13's search options: lexicase, double tournaments, islands, retest, presets."""

import argparse
import random

import numpy as np
import pytest
from deap import base, creator

from soldier_deap.arena import get_arena
from soldier_deap.evolution import presets
from soldier_deap.evolution.algorithms import (
    RETEST_FIRST_BATTLE,
    demes,
    eaSoldier,
    new_state,
    retest,
    vary,
    vary_islands,
)
from soldier_deap.evolution.checkpoint import load_checkpoint, save_checkpoint
from soldier_deap.evolution.evaluate import evaluate_population, tallies_of
from soldier_deap.evolution.options import add_run_arguments, resolve_preset
from soldier_deap.evolution.selection import (
    SELECTIONS,
    TIES,
    lexicase_picker,
    register_selection,
    selLexicase,
)
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox


class Case:
    """An individual with case scores only, for selection tests."""

    def __init__(self, name, cases):
        self.name = name
        self.cases = np.asarray(cases, dtype=np.int8)


def naive_lexicase(individuals, k, rng, ties="random"):
    # The textbook algorithm, on Python lists, with the same draws as selLexicase.
    picks = []
    order = list(range(len(individuals[0].cases)))
    for _ in range(k):
        rng.shuffle(order)
        pool = list(individuals)
        for case in order:
            best = max(int(ind.cases[case]) for ind in pool)
            pool = [ind for ind in pool if int(ind.cases[case]) == best]
            if len(pool) == 1:
                break
        if ties == "smallest":
            pool = [ind for ind in pool if len(ind) == min(map(len, pool))]
        picks.append(pool[rng.randrange(len(pool))])
    return picks


def test_lexicase_agrees_with_the_textbook_algorithm():
    rng = np.random.default_rng(3)
    people = [Case(i, rng.integers(0, 5, size=30)) for i in range(40)]
    random.seed(11)
    ours = selLexicase(people, 200)
    textbook = random.Random(11)
    expected = naive_lexicase(people, 200, textbook)
    assert [p.name for p in ours] == [p.name for p in expected]
    # the draws are made in a kernel: the global random is left where the textbook's is
    assert random.getstate() == textbook.getstate()
    # groups of one individual (randrange(1) still draws) and a single battle
    few = [Case(i, [i % 3]) for i in range(3)]
    random.seed(3)
    textbook = random.Random(3)
    assert selLexicase(few, 40) == naive_lexicase(few, 40, textbook)
    assert random.getstate() == textbook.getstate()
    assert len({p.name for p in ours}) > 5  # it keeps many specialists


def test_lexicase_on_copies_agrees_with_the_textbook_algorithm():
    # populations hold many copies of one program: they survive every battle together
    rng = np.random.default_rng(5)
    rows = rng.integers(0, 3, size=(6, 12))
    people = [Case(i, rows[i % 6]) for i in range(30)]
    people += [Case(30 + i, np.zeros(12)) for i in range(5)]
    random.seed(4)
    ours = selLexicase(people, 300)
    expected = naive_lexicase(people, 300, random.Random(4))
    assert [p.name for p in ours] == [p.name for p in expected]


def test_lexicase_one_parent_at_a_time_agrees_and_sees_a_new_evaluation():
    # A breeding loop asks for one parent at a time (the grouping is kept between calls)
    rng = np.random.default_rng(5)
    people = [Case(i, rng.integers(0, 5, size=20)) for i in range(30)]
    random.seed(2)
    ours = [selLexicase(people, 1)[0] for _ in range(50)]
    textbook = random.Random(2)
    expected = [naive_lexicase(people, 1, textbook)[0] for _ in range(50)]
    assert [p.name for p in ours] == [p.name for p in expected]
    # re-evaluated: new case arrays, and one individual now best on every battle
    for p in people:
        p.cases = np.zeros(20, dtype=np.int8)
    people[7].cases = np.full(20, 4, dtype=np.int8)
    assert {p.name for p in selLexicase(people, 10)} == {7}
    others = [Case(i, rng.integers(0, 5, size=20)) for i in range(100, 110)]
    assert {p.name for p in selLexicase(others, 20)} <= set(range(100, 110))


def test_a_lexicase_picker_makes_the_draws_of_selLexicase_call_by_call():  # noqa: N802
    # vary() makes one picker per breeding: the same parents, the same random state after
    class Sized(Case):
        def __len__(self):
            return 1 + self.name % 3

    rng = np.random.default_rng(8)
    rows = rng.integers(0, 4, size=(10, 25))
    people = [Sized(i, rows[i % 10]) for i in range(40)]  # copies: ties for "smallest"
    for ties in TIES:
        random.seed(6)
        calls = [selLexicase(people, k, ties) for k in (2, 1, 2, 2, 1, 1, 2)]
        after = random.getstate()
        random.seed(6)
        pick = lexicase_picker(people, ties)
        assert [pick(k) for k in (2, 1, 2, 2, 1, 1, 2)] == calls
        assert random.getstate() == after
    with pytest.raises(ValueError, match="needs individuals"):
        lexicase_picker([])


def test_vary_breeds_the_same_with_a_picker_as_with_plain_calls():
    # the toolbox's lexicase is replaced by one picker inside vary(); any other select
    # wrapped round it is called as it is: both breed the same offspring
    rng = np.random.default_rng(9)
    people = [Case(i, rng.integers(0, 4, size=25)) for i in range(30)]
    toolbox = base.Toolbox()
    toolbox.register("clone", lambda ind: Case(ind.name, ind.cases))
    toolbox.register("mate", lambda a, b: (a, b))
    toolbox.register("mutate", lambda a: (a,))
    runs = []
    for wrapped in (False, True):
        toolbox.register("select", selLexicase, ties="random")
        if wrapped:
            toolbox.register("select", lambda pop, k, inner=toolbox.select: inner(pop, k))
        random.seed(12)
        kids = vary(people, toolbox, 40, 0.6, 0.3, invalidate=lambda ind: None)
        runs.append(([kid.name for kid in kids], random.getstate()))
    assert runs[0] == runs[1]


def test_lexicase_always_picks_an_individual_best_on_every_battle():
    people = [Case(0, [1, 2, 0, 3]), Case(1, [4, 4, 1, 3]), Case(2, [0, 4, 1, 1])]
    random.seed(0)
    assert {p.name for p in selLexicase(people, 50)} == {1}
    # a specialist best on one battle only is picked when that battle comes first
    people.append(Case(3, [0, 0, 2, 0]))
    assert {p.name for p in selLexicase(people, 200)} == {1, 3}


def test_lexicase_needs_individuals_and_unknown_selection_is_refused():
    with pytest.raises(ValueError, match="needs individuals"):
        selLexicase([], 1)
    with pytest.raises(ValueError, match="unknown selection 'best'; known: tournament"):
        register_selection(base.Toolbox(), "best", 2)
    with pytest.raises(ValueError, match="unknown selection"):
        GPConfig(selection="best")


class Sized(Case):
    """A case-only individual with a size (its ``len``), for the ``smallest`` ties."""

    def __init__(self, name, cases, size):
        super().__init__(name, cases)
        self.size = size

    def __len__(self):
        return self.size


def test_lexicase_smallest_ties_pick_only_the_smallest_of_a_full_tie():
    # two behaviours, each held by programs of several sizes
    rng = np.random.default_rng(8)
    rows = rng.integers(0, 5, size=(2, 15))
    people = [Sized(i, rows[i % 2], size) for i, size in enumerate([9, 30, 5, 7, 5, 40, 7])]
    random.seed(1)
    picks = selLexicase(people, 300, ties="smallest")
    # behaviour 0 (even names): sizes 9, 5, 5, 7 -> names 2 and 4; behaviour 1: 30, 7, 40 -> 3
    assert {p.name for p in picks} == {2, 4, 3}
    textbook = naive_lexicase(people, 300, random.Random(1), ties="smallest")
    assert [p.name for p in picks] == [p.name for p in textbook]
    with pytest.raises(ValueError, match="unknown lexicase ties 'largest'; known: random"):
        selLexicase(people, 1, ties="largest")
    with pytest.raises(ValueError, match="unknown lexicase ties"):
        GPConfig(lexicase_ties="largest")


def test_lexicase_smallest_ties_count_the_nodes_of_every_gene():
    from soldier_deap.genes import Gene

    class Genes(list):
        """A contextual individual: genes, and case scores."""

    def individual(name, sizes):
        ind = Genes(Gene(None, [0] * size) for size in sizes)
        ind.name, ind.cases = name, np.zeros(6, dtype=np.int8)
        return ind

    # one gene of 9 nodes against three genes of 2: the three genes are smaller in all
    people = [individual(0, [9]), individual(1, [2, 2, 2]), individual(2, [3, 3, 3])]
    random.seed(5)
    assert {p.name for p in selLexicase(people, 30, ties="smallest")} == {1}


def test_demes_cut_the_population_into_contiguous_near_equal_parts():
    parts = demes(10, 3)
    assert [list(p) for p in parts] == [[0, 1, 2, 3], [4, 5, 6], [7, 8, 9]]
    assert [list(p) for p in demes(3, 5)] == [[0], [1], [2]]


def _tagged_toolbox():
    if not hasattr(creator, "FitnessSelTest"):
        creator.create("FitnessSelTest", base.Fitness, weights=(1.0,))
        creator.create("TaggedSelTest", list, fitness=creator.FitnessSelTest, tally=None)
    toolbox = base.Toolbox()
    register_selection(toolbox, "tournament", 2)
    toolbox.register("clone", lambda ind: creator.TaggedSelTest(ind))

    def mate(a, b):
        return a, b  # children keep their parents' tags

    toolbox.register("mate", mate)
    toolbox.register("mutate", lambda a: (a,))
    return toolbox


def test_islands_breed_apart_and_migrate_their_best_along_a_ring():
    toolbox = _tagged_toolbox()
    population = []
    for i in range(12):
        ind = creator.TaggedSelTest([i // 4, i])  # [deme, id]; demes of 4
        ind.fitness.values = (float(i % 4),)  # the last of each deme is its best
        population.append(ind)
    random.seed(2)
    kids = vary_islands(population, toolbox, 11, 0.8, 0.15, 3, migrate=False)
    assert len(kids) == 11
    assert [k[0] for k in kids] == [0] * 4 + [1] * 4 + [2] * 3  # each from its own deme
    random.seed(2)
    kids = vary_islands(population, toolbox, 12, 0.8, 0.15, 3, migrate=True)
    for d in range(3):
        own = [k for k in kids[4 * d : 4 * d + 4] if k[0] == d]
        migrants = [k for k in kids[4 * d : 4 * d + 4] if k[0] != d]
        assert len(own) >= 3
        # the migrant is the best of the deme before it in the ring
        assert [tuple(m) for m in migrants] in ([], [((d - 1) % 3, 4 * ((d - 1) % 3) + 3)])
    assert any(k[0] != i // 4 for i, k in enumerate(kids))
    assert all(not k.fitness.valid for k in kids)


def test_retest_scores_the_best_on_more_battles():
    toolbox = make_toolbox(GPConfig(battles=10), get_arena(), seed=4)
    state = new_state(toolbox, 20, 4)
    evaluate_population(state.population, toolbox.spec, 2)
    before = {id(ind): ind.tally for ind in state.population}
    before_fitness = {id(ind): toolbox.clone(ind).fitness for ind in state.population}
    chosen = retest(state.population, toolbox, 2, 3, 30)
    assert len(chosen) == 3
    # the three were the best on the generation's battles
    others = [ind for ind in state.population if all(ind is not c for c in chosen)]
    assert min(before_fitness[id(c)] for c in chosen) >= max(ind.fitness for ind in others)
    from dataclasses import replace

    for ind in chosen:
        (extra,) = tallies_of(
            [ind],
            replace(toolbox.spec, battles=30),
            2,
            first_battle=RETEST_FIRST_BATTLE + 2 * 30,
        )
        assert ind.tally == before[id(ind)] + extra
        assert ind.tally.n == 40
    with pytest.raises(ValueError, match="retest"):
        GPConfig(retest=-1)


@pytest.mark.parametrize(
    "options",
    [
        dict(selection="lexicase"),
        dict(selection="lexicase", lexicase_ties="smallest", cases="survive"),
        dict(selection="lexicase", mutation="mixed"),
        dict(selection="lexicase", cases="close", set_name="typed"),
        dict(selection="lexicase", cases="approach"),
        dict(selection="lexicase", curriculum=3, curriculum_slope=0.2, curriculum_floor=0.0),
        dict(selection="double"),
        dict(islands=3, migrate_every=1),
        dict(retest=20),
        dict(fitness="staged-wins"),
    ],
)
def test_every_search_option_is_seeded_and_resumes_exactly(options, tmp_path):
    def toolbox():
        return make_toolbox(GPConfig(battles=12, **options), get_arena(), seed=9)

    def hof(state):
        return [(str(ind), ind.fitness.values) for ind in state.hall_of_fame]

    straight = eaSoldier(new_state(toolbox(), 24, 9), toolbox(), 4)
    again = eaSoldier(new_state(toolbox(), 24, 9), toolbox(), 4)
    assert hof(straight) == hof(again)
    first = eaSoldier(new_state(toolbox(), 24, 9), toolbox(), 2)
    path = tmp_path / "checkpoint.json"
    save_checkpoint(path, first, {})
    tb = toolbox()
    state, _ = load_checkpoint(path, tb)
    resumed = eaSoldier(state, tb, 4)
    assert hof(resumed) == hof(straight)
    assert [str(i) for i in resumed.population] == [str(i) for i in straight.population]


def test_presets_fill_what_the_command_line_leaves_open():
    parser = add_run_arguments(argparse.ArgumentParser())
    args = resolve_preset(parser.parse_args(["--preset", "paper"]))
    assert (args.fitness, args.selection, args.tournament, args.battles) == (
        "staged",
        "tournament",
        2,
        120,
    )
    args = resolve_preset(parser.parse_args(["--preset", "paper", "--fitness", "points"]))
    assert args.fitness == "points" and args.selection == "tournament"
    args = resolve_preset(parser.parse_args(["--set", "stack"]))
    for name, value in presets.PRESETS[presets.DEFAULT_PRESET].items():
        assert getattr(args, name) == value, name
    # with --set left open, the set the default preset runs in the stack set's place
    args = resolve_preset(parser.parse_args([]))
    own = presets.settings_of(
        presets.DEFAULT_PRESET, presets.set_of(presets.DEFAULT_PRESET, "stack")
    )
    assert {name: getattr(args, name) for name in own} == own
    for preset in presets.PRESETS.values():
        assert preset["selection"] in SELECTIONS
        GPConfig(
            fitness=preset["fitness"],
            selection=preset["selection"],
            cases=preset["cases"],
            lexicase_ties=preset["lexicase_ties"],
            tournament=preset["tournament"],
            islands=preset["islands"],
            retest=preset["retest"],
            mutation=preset["mutation"],
        )
    with pytest.raises(ValueError, match="unknown preset"):
        presets.apply_preset(parser, "nope")
    # the lexicase options reach the run's configuration and what its checkpoint records
    from soldier_deap.evolution.options import run_config, run_meta

    args = resolve_preset(
        parser.parse_args(
            ["--cases", "survive", "--lexicase-ties", "smallest", "--mutation", "mixed"]
        )
    )
    config = run_config(args)
    assert config.mutation == "mixed"
    assert (config.selection, config.cases, config.lexicase_ties) == (
        "lexicase",
        "survive",
        "smallest",
    )
    meta = run_meta(args, config)
    assert (meta["cases"], meta["lexicase_ties"], meta["mutation"]) == (
        "survive",
        "smallest",
        "mixed",
    )
    with pytest.raises(ValueError, match="unknown mutation 'point'; known: subtree, mixed"):
        GPConfig(mutation="point")
    assert make_toolbox(config, get_arena()).spec.cases == "survive"
