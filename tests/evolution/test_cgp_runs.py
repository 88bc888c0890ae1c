import dataclasses
import os
import random

import pytest

from soldier_deap.arena import get_arena
from soldier_deap.evolution.algorithms import eaSoldier, new_state
from soldier_deap.evolution.cgp import (
    CGPConfig,
    cgp_extra_step,
    make_cgp_toolbox,
    refine_gene,
)
from soldier_deap.evolution.checkpoint import load_checkpoint, read_checkpoint, save_checkpoint
from soldier_deap.evolution.evaluate import evaluate_population
from soldier_deap.evolution.toolbox import GPConfig
from soldier_deap.programs.files import load_behaviour

from .test_runs import ROOT, TINY, run_script

CONTEXTS = ["rooms", "stages", "nearest xy", "nearest generic"]


def toolbox_for(context, seed=2, battles=10, **changes):
    config = CGPConfig(gp=GPConfig(battles=battles), context=context, genes=3, **changes)
    return make_cgp_toolbox(config, get_arena("paper"), seed=seed)


@pytest.mark.parametrize("context", CONTEXTS)
def test_new_individuals_have_one_gene_per_context(context):
    toolbox = toolbox_for(context)
    random.seed(1)
    population = toolbox.population(n=5)
    expected = {"rooms": 4, "stages": 5}.get(context, 3)
    dims = {"nearest xy": 2, "nearest generic": 20}.get(context)
    for ind in population:
        assert len(ind) == expected
        for gene in ind:
            assert (gene.point is None) == (dims is None)
            if dims:
                assert len(gene.point) == dims


@pytest.mark.parametrize("context", CONTEXTS)
def test_both_engines_give_the_same_fitness_to_contextual_individuals(context):
    toolbox = toolbox_for(context, battles=15)
    random.seed(3)
    fast = toolbox.population(n=6)
    slow = [toolbox.clone(ind) for ind in fast]
    evaluate_population(fast, toolbox.spec, 4)
    evaluate_population(slow, dataclasses.replace(toolbox.spec, engine="reference"), 4)
    assert [i.fitness.values for i in fast] == [i.fitness.values for i in slow]


def hof(state):
    return [(repr(list(ind)), ind.fitness.values) for ind in state.hall_of_fame]


@pytest.mark.parametrize("context", ["rooms", "nearest xy"])
def test_a_contextual_run_resumes_exactly(context, tmp_path):
    changes = dict(specialize_every=2, refine_every=2, refine_generations=1, refine_size=3)
    changes["specialize_options"] = (
        ("fixed_generations", 1),
        ("patience", 1),
        ("max_generations", 2),
    )
    evolve = context != "rooms"

    def run(generations, state=None, toolbox=None):
        toolbox = toolbox or toolbox_for(context, evolve_contexts=evolve, **changes)
        state = state or new_state(toolbox, 12, 5)
        return eaSoldier(state, toolbox, generations, extra_step=cgp_extra_step), toolbox

    straight, _ = run(4)
    first, toolbox = run(2)
    save_checkpoint(tmp_path / "c.json", first, {})
    state, _ = load_checkpoint(tmp_path / "c.json", toolbox)
    resumed, _ = run(4, state, toolbox)
    assert hof(resumed) == hof(straight)
    again, _ = run(4)
    assert hof(again) == hof(straight)


def test_refining_a_gene_never_makes_the_individual_worse():
    toolbox = toolbox_for("stages", refine_generations=2, refine_size=4)
    random.seed(9)
    population = toolbox.population(n=3)
    evaluate_population(population, toolbox.spec, 1)
    for ind in population:
        refined = refine_gene(ind, 4, toolbox, 1)
        if refined is ind:
            continue
        evaluate_population([refined], toolbox.spec, 1)
        assert refined.fitness > ind.fitness
        assert [str(g.tree) for g in refined[:4]] == [str(g.tree) for g in ind[:4]]


@pytest.mark.parametrize(
    "script", ["cgp_spatial.py", "cgp_stages.py", "cgp_auto_xy.py", "cgp_auto_generic.py"]
)
def test_cgp_experiment_scripts_run_on_a_tiny_budget(script, tmp_path):
    args = [script, *TINY, "--out", "out", "--test-battles", "500"]
    args += ["--specialize-every", "1", "--refine-every", "1", "--specialize-budget", "2,2,4"]
    done = run_script(args, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Successful test" in done.stdout
    best = load_behaviour(tmp_path / "out" / "best.txt")
    assert best.context is not None
    assert read_checkpoint(tmp_path / "out" / "checkpoint.json")["meta"]["context"]


def test_a_cgp_run_under_scoop_matches_the_plain_run(tmp_path):
    common = ["cgp_auto_xy.py", *TINY, "--test-battles", "0", "--specialize-every", "1"]
    common += ["--specialize-budget", "1,2,3"]
    plain = run_script([*common, "--out", "a"], tmp_path)
    assert plain.returncode == 0, plain.stderr
    scooped = run_script([*common, "--out", "b"], tmp_path, "-m", "scoop", "-n", "2")
    assert scooped.returncode == 0, scooped.stderr
    a = read_checkpoint(tmp_path / "a" / "checkpoint.json")
    b = read_checkpoint(tmp_path / "b" / "checkpoint.json")
    assert a["hall_of_fame"] == b["hall_of_fame"]
    assert os.path.exists(os.path.join(ROOT, "experiments", "cgp_auto_xy.py"))


def test_gene_start_same_copies_one_tree_into_every_gene():
    toolbox = toolbox_for("rooms", gene_start="same")
    random.seed(5)
    for ind in toolbox.population(n=4):
        assert len({str(g.tree) for g in ind}) == 1
        assert len({id(g.tree) for g in ind}) == len(ind)  # copies, not one shared tree
    different = toolbox_for("rooms").population(n=4)
    assert any(len({str(g.tree) for g in ind}) > 1 for ind in different)
