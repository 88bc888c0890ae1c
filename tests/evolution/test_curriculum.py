"""The curriculum of rules (``--curriculum``): its schedule, its battles, its options."""

import argparse
from dataclasses import replace

import pytest

from soldier_deap.arena import get_arena
from soldier_deap.evolution import curriculum
from soldier_deap.evolution.algorithms import eaSoldier, logbook_entry, new_state
from soldier_deap.evolution.cgp import CGPConfig
from soldier_deap.evolution.evaluate import tallies_of
from soldier_deap.evolution.options import (
    add_run_arguments,
    resolve_preset,
    run_config,
    run_meta,
    technique_parser,
)
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.programs.files import load_behaviour
from soldier_deap.rules import DEFAULT_RULES, Rules


def test_the_slope_starts_where_told_and_reaches_the_rules_own_at_generation_g():
    rules = Rules(hit_slope=0.05, steps=60)
    assert curriculum.rules_at(rules, 0.25, 4, 0).hit_slope == 0.25
    slopes = [curriculum.rules_at(rules, 0.25, 4, g).hit_slope for g in range(6)]
    assert slopes == pytest.approx([0.25, 0.2, 0.15, 0.1, 0.05, 0.05])
    for g in (4, 5, 100):
        assert curriculum.rules_at(rules, 0.25, 4, g) is rules
    assert curriculum.rules_at(rules, 0.25, 0, 0) is rules  # no curriculum
    # nothing but the slope changes, unless a floor is given: then it is eased alike
    eased = curriculum.rules_at(rules, 0.25, 4, 1)
    assert replace(eased, hit_slope=rules.hit_slope) == rules
    floors = [curriculum.rules_at(rules, 0.25, 4, g, start_floor=0.0).hit_floor for g in range(5)]
    assert floors == pytest.approx([0.0, 0.025, 0.05, 0.075, 0.1])
    assert curriculum.rules_at(rules, 0.25, 4, 4, start_floor=0.0) is rules


def test_a_spec_is_scheduled_only_while_the_curriculum_lasts():
    toolbox = make_toolbox(GPConfig(battles=8), get_arena(), seed=1)
    spec = toolbox.spec
    assert curriculum.spec_at(spec, GPConfig(), 0) is spec
    config = GPConfig(curriculum=10, curriculum_slope=0.09)
    assert dict(curriculum.spec_at(spec, config, 0).rules)["hit_slope"] == 0.09
    assert dict(curriculum.spec_at(spec, config, 5).rules)["hit_slope"] == pytest.approx(0.065)
    assert curriculum.spec_at(spec, config, 10) is spec
    assert curriculum.spec_at(spec, CGPConfig(), 0) is spec


def test_a_run_trains_on_the_scheduled_rules_then_on_its_own():
    champion = load_behaviour("champion_stack").tree

    def run(generations, **options):
        toolbox = make_toolbox(GPConfig(battles=30, **options), get_arena(), seed=2)
        state = new_state(toolbox, 6, 2)
        state.population[:] = [toolbox.individual_from(champion) for _ in range(6)]
        return toolbox, eaSoldier(state, toolbox, generations, elites=0)

    toolbox, state = run(1, curriculum=3, curriculum_slope=0.3)
    hard = replace(toolbox.spec, rules=tuple(sorted(Rules(hit_slope=0.3).to_dict().items())))
    (expected,) = tallies_of([toolbox.individual_from(champion)], hard, 0)
    (default,) = tallies_of([toolbox.individual_from(champion)], toolbox.spec, 0)
    assert expected != default  # the test can tell the two rules apart
    best = logbook_entry(state.logbook, 0)["best"]
    assert best["success"] == expected.wins / expected.n
    # from generation 3 on, the run's own rules (without variation, every individual is
    # still the champion, so the generation's best is the champion on its battles)
    _, eased = run(4, curriculum=3, curriculum_slope=0.3, cxpb=0.0, mutpb=0.0)
    config = GPConfig(curriculum=3, curriculum_slope=0.3)
    second = curriculum.spec_at(toolbox.spec, config, 2)
    assert dict(second.rules)["hit_slope"] == pytest.approx(0.3 - 0.26 * 2 / 3)
    for generation, spec in ((2, second), (3, toolbox.spec)):
        (want,) = tallies_of([toolbox.individual_from(champion)], spec, generation)
        assert logbook_entry(eased.logbook, generation)["best"]["success"] == want.wins / want.n, (
            generation
        )


def test_the_curriculum_options_reach_the_run_and_its_checkpoint():
    parser = add_run_arguments(argparse.ArgumentParser())
    stack = ["--set", "stack"]  # a set without walk-up settings of its own
    args = resolve_preset(
        parser.parse_args([*stack, "--curriculum", "200", "--curriculum-slope", "0.1"])
    )
    config = run_config(args)
    assert (config.curriculum, config.curriculum_slope, config.curriculum_floor) == (200, 0.1, None)
    meta = run_meta(args, config)
    assert (meta["curriculum"], meta["curriculum_slope"]) == (200, 0.1)
    args = resolve_preset(parser.parse_args(["--curriculum", "9", "--curriculum-floor", "0"]))
    assert run_config(args).curriculum_floor == run_meta(args, run_config(args))["curriculum_floor"]
    assert run_config(args).curriculum_floor == 0.0
    for preset in ("paper", "strong"):
        assert resolve_preset(parser.parse_args([*stack, "--preset", preset])).curriculum == 0
    with pytest.raises(SystemExit):
        parser.parse_args(["--curriculum-slope", "2"])


def test_bad_curriculum_settings_are_refused_with_their_values(capsys):
    with pytest.raises(ValueError, match="curriculum must be >= 0.*-1"):
        GPConfig(curriculum=-1)
    with pytest.raises(ValueError, match="curriculum_slope >= 0.*-0.5"):
        GPConfig(curriculum=5, curriculum_slope=-0.5)
    with pytest.raises(ValueError, match="curriculum_floor must be None or in \\[0, 1\\], got 1.5"):
        GPConfig(curriculum=5, curriculum_floor=1.5)
    with pytest.raises(ValueError, match="for single programs"):
        CGPConfig(gp=GPConfig(curriculum=5))
    parser = add_run_arguments(argparse.ArgumentParser())
    with pytest.raises(SystemExit):
        parser.parse_args(["--curriculum-slope", "steep"])
    assert "--curriculum-slope: expected a number in 0..1, got 'steep'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parser.parse_args(["--curriculum-floor", "-0.1"])
    assert "--curriculum-floor: must be a probability in 0..1, got -0.1" in capsys.readouterr().err
    assert DEFAULT_RULES.hit_slope < curriculum.DEFAULT_START_SLOPE == GPConfig().curriculum_slope


def test_the_strong_preset_gives_the_typed_set_the_approach_cases_and_the_range_curriculum():
    from soldier_deap.evolution import presets
    from soldier_deap.reproduce.study import CONFIGS

    parser = add_run_arguments(argparse.ArgumentParser())

    def resolved(argv):
        args = resolve_preset(parser.parse_args(argv))
        return args.cases, args.curriculum, args.curriculum_floor

    assert resolved(["--set", "typed"]) == ("approach", 300, 0.0)
    assert resolved(["--set", "stack"]) == resolved(["--set", "plain"]) == ("staged", 0, None)
    # the default set, under strong the stack-stealth set in the stack set's place, walks up
    assert resolved([]) == ("approach", 300, 0.0)
    assert resolved(["--set", "typed", "--preset", "paper"]) == ("staged", 0, None)
    # what the command line says still wins over the preset
    assert resolved(["--set", "typed", "--cases", "survive", "--curriculum", "0"])[:2] == (
        "survive",
        0,
    )
    assert presets.settings_of("strong", "typed")["cases"] == "approach"
    assert presets.settings_of("strong", "stack") == presets.PRESETS["strong"]
    with pytest.raises(ValueError, match="unknown preset 'fast'"):
        presets.settings_of("fast", "typed")
    # the study's typed configurations of earlier sessions keep the settings they ran with
    _, options = CONFIGS["strong-typed"]
    assert resolved(options) == ("staged", 0, 0.1)
    _, options = CONFIGS["strong-typed-close"]
    assert resolved(options)[:2] == ("close", 0)
    _, options = CONFIGS["strong-typed-approach-range"]
    assert resolved(options) == resolved(["--set", "typed"])
    # the stack set's approach-range configuration has the typed set's default settings (the
    # study runs a configuration that names no set with the stack set: experiments/quality.py)
    _, options = CONFIGS["strong-approach-range"]
    assert resolved(["--set", "stack", *options]) == ("approach", 300, 0.0)
    assert "--set" not in options


def test_under_strong_stack_gp_runs_the_stack_stealth_set_unless_told_otherwise():
    from soldier_deap.evolution import presets

    def resolved(name, *argv):
        args = resolve_preset(technique_parser(name).parse_args(list(argv)))
        return args.set_name, args.cases, args.curriculum

    assert resolved("stack") == ("stack-stealth", "approach", 300)
    assert resolved("stack", "--preset", "paper") == ("stack", "staged", 0)
    assert resolved("stack", "--set", "stack") == ("stack", "staged", 0)
    assert resolved("stack", "--set", "typed") == ("typed", "approach", 300)
    # contextual GP keeps the stack set under every preset
    assert resolved("cgp-rooms")[0] == resolved("cgp-rooms", "--preset", "paper")[0] == "stack"
    assert presets.set_of("strong", "stack", context="rooms") == "stack"
    assert presets.set_of("strong", "typed-sneak") == "typed-sneak"
    # the script's help says so
    helps = {a.dest: a.help for a in technique_parser("stack")._actions}
    assert "strong stack-stealth; paper stack" in helps["set_name"]
    helps = {a.dest: a.help for a in technique_parser("cgp-rooms")._actions}
    assert helps["set_name"] == "primitive set (default stack)"
