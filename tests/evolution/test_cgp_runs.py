import dataclasses
import json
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
    # the step between generations says when it starts and how it ended
    step = "specialization" if "auto" in script else "refinement"
    assert f"{step} after generation" in done.stdout and f"\n{step}: " in done.stdout
    last = json.loads((tmp_path / "out" / "log.jsonl").read_text().splitlines()[-1])["best"]
    assert last["genes"] == last["program"].count(" | ") + 1  # one " | " between genes
    assert last["size"] > last["genes"]  # the nodes of all the genes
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
    different = toolbox_for("rooms", warm_share=0.0).population(n=4)
    assert any(len({str(g.tree) for g in ind}) > 1 for ind in different)


@pytest.mark.parametrize("context", ["rooms", "nearest xy"])
def test_tied_variation_keeps_every_gene_on_one_tree_and_points_still(context):
    from soldier_deap.evolution.cgp import tied_toolbox

    toolbox = tied_toolbox(toolbox_for(context, evolve_contexts=True))
    random.seed(4)
    population = toolbox.population(n=6)
    points = [[g.point for g in ind] for ind in population]
    before = [str(ind[0].tree) for ind in population]
    for _ in range(10):
        toolbox.mate(population[0], population[1])
        toolbox.mutate(population[2])
        toolbox.mate(population[3], population[4])
    for ind, old in zip(population, points, strict=True):
        assert len({str(g.tree) for g in ind}) == 1
        assert len({id(g.tree) for g in ind}) == len(ind)
        assert [g.point for g in ind] == old
    assert [str(ind[0].tree) for ind in population[:5]] != before[:5]


class _StopAfter:
    """A progress stream that presses Ctrl-C (once) at its n-th line."""

    def __init__(self, lines):
        self.lines = lines

    def write(self, text):
        if text.startswith("gen "):
            self.lines -= 1
            if self.lines == 0:
                raise KeyboardInterrupt

    def flush(self):
        pass


def warm_run(tmp_path, out, generations=6, resume=None, share="0.5", stop_after=None):
    import argparse

    from soldier_deap.evolution.options import add_cgp_arguments, add_run_arguments
    from soldier_deap.evolution.run import run

    argv = ["--population", "16", "--battles", "8", "--seed", "6", "--out", str(tmp_path / out)]
    argv += ["--generations", str(generations), "--test-battles", "0"]
    argv += ["--validation-battles", "0", "--warm-share", share, "--refine-every", "2"]
    argv += ["--resume", str(tmp_path / resume)] if resume else []
    parser = add_cgp_arguments(add_run_arguments(argparse.ArgumentParser()), "rooms")
    run(parser.parse_args(argv), out=_StopAfter(stop_after or 10**9))
    return read_checkpoint(tmp_path / out / "checkpoint.json")


def test_the_warm_start_ties_genes_then_unties_them_and_resumes_exactly(tmp_path):
    straight = warm_run(tmp_path, "a")
    assert straight["extra"]["warm"] == {"generations": 3}
    assert straight["extra"]["untied_at"] == 3
    tied_best = [e["best"]["program"] for e in straight["logbook"][:3]]
    for text in tied_best:  # "POINT TREE | POINT TREE ...": one tree in every room
        assert len({part.split(" ", 1)[1] for part in text.split(" | ")}) == 1
    rooms_apart = [len({g["program"] for g in ind["genes"]}) for ind in straight["population"]]
    assert max(rooms_apart) > 1
    for stop in (2, 4):  # Ctrl-C while tied, and after the untie: the same run
        stopped = warm_run(tmp_path, f"s{stop}", stop_after=stop)
        assert stopped["generation"] == stop
        resumed = warm_run(tmp_path, f"s{stop}", resume=f"s{stop}/checkpoint.json")
        assert resumed["hall_of_fame"] == straight["hall_of_fame"]
        assert resumed["extra"] == straight["extra"]
    cold = warm_run(tmp_path, "c", 2, share="0")  # no warm start: contextual from the first
    assert cold["extra"] == {"untied_at": 0}
