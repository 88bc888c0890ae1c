"""The options of a GP run: ``argparse`` in, the run's configuration out.

:func:`add_run_arguments` and :func:`add_cgp_arguments` define the command
line of ``soldier-deap evolve`` and ``experiments/*.py``, each option's
default, type and choices those of a :class:`~.settings.RunSettings` field;
:func:`resolve_preset` fills what the command line left open from ``--preset``;
:func:`run_config` turns the settings into a :class:`~.toolbox.GPConfig` or
:class:`~.cgp.CGPConfig`, and :func:`run_meta` into the description a
checkpoint keeps (a resume must match it). Settings written as options and
read back: :mod:`.argv`.
"""

import argparse

from soldier_deap.evolution import presets
from soldier_deap.evolution.cgp import CGPConfig
from soldier_deap.evolution.settings import (  # noqa: F401 - RunSettings: its home
    DEFAULT_GENERATIONS,
    DEFAULTS,
    RunSettings,
    Unset,
    option,
)
from soldier_deap.evolution.techniques import get_technique, script_settings
from soldier_deap.evolution.toolbox import GPConfig
from soldier_deap.rules import DEFAULT_RULES


def _preset_names():
    # the presets as help words name them: the default first, then the others by name
    return [presets.DEFAULT_PRESET, *sorted(set(presets.PRESETS) - {presets.DEFAULT_PRESET})]


def _preset_default(dest):
    """The help words of a setting that ``--preset`` fills: its value under each preset.

    ``"default from --preset: strong V; paper W"`` (the default preset first, and
    a primitive set's own value, :data:`.presets.SET_PRESETS`, after its preset's),
    or ``"default V under every --preset"`` when they all agree.
    """
    names = _preset_names()
    words = []
    for name in names:
        text = f"{name} {presets.PRESETS[name][dest]}"
        for (preset, set_name), values in presets.SET_PRESETS.items():
            if preset == name and dest in values:
                text += f" or, for the {set_name} set, {values[dest]}"
        words.append(text)
    values = {presets.PRESETS[name][dest] for name in names}
    if len(values) == 1 and all(dest not in v for v in presets.SET_PRESETS.values()):
        return f"default {values.pop()} under every --preset"
    return f"default from --preset: {'; '.join(words)}"


def _set_default(set_name, context=None):
    # "default S", or, where a preset runs another set in its place, each preset's
    others = {p: presets.set_of(p, set_name, context) for p in presets.PRESETS}
    if set(others.values()) == {set_name}:
        return f"default {set_name}"
    words = "; ".join(f"{p} {others[p]}" for p in _preset_names())
    return f"default from --preset: {words}"


def add_run_arguments(
    parser, set_name=DEFAULTS.set_name, fitness=DEFAULTS.fitness, context=DEFAULTS.context
):
    """Add the options of a GP run to an ``argparse`` parser.

    Each option's default, type and choices are those of the
    :class:`~.settings.RunSettings` field of the same name (:func:`.settings.option`).
    The search settings (``--fitness``, ``--selection``, ``--cases``,
    ``--lexicase-ties``, ``--mutation``, ``--tournament``,
    ``--battles``, ``--islands``, ``--retest``) default to ``None`` and are
    filled from ``--preset`` by :func:`resolve_preset` (``fitness``, when given,
    is the script's own default and wins over the preset's). ``context`` is the
    script's context kind (``None``: no contexts), for ``--set``'s help words.
    """
    d = DEFAULTS
    parser.add_argument(
        "--set",
        dest="set_name",
        **option("set_name", default=Unset(set_name)),
        help=f"primitive set ({_set_default(set_name, context)})",
    )
    parser.add_argument(
        "--preset",
        **option("preset"),
        help="search settings: 'paper' as the paper writes them, 'strong' the study's best"
        f" (docs/quality.md); options given here win (default {d.preset})",
    )
    # a script's own fitness (plain GP's points phase) wins over the preset's
    fitness_default = (
        f"default {fitness}, whatever the --preset" if fitness else _preset_default("fitness")
    )
    parser.add_argument(
        "--fitness",
        **option("fitness", default=fitness),
        help=f"the fitness that scores an individual's battles ({fitness_default})",
    )
    parser.add_argument(
        "--selection",
        **option("selection"),
        help="parent selection: tournament, double tournament (bloat control) or lexicase"
        f" over the generation's battles ({_preset_default('selection')})",
    )
    parser.add_argument(
        "--cases",
        **option("cases"),
        help="lexicase's case score of a battle: staged (not found, found,"
        " hit, won, won unhurt), survive (a draw above a loss), close (survive, ties broken"
        " by how close a first shot at an enemy that did not see the soldier was) or"
        " approach (survive, and that closeness as a second case of each battle)"
        f" ({_preset_default('cases')})",
    )
    parser.add_argument(
        "--lexicase-ties",
        **option("lexicase_ties"),
        help="lexicase's pick among individuals tied on every battle: random, or the"
        f" smallest (bloat control) ({_preset_default('lexicase_ties')})",
    )
    parser.add_argument(
        "--mutation",
        **option("mutation"),
        help="mutation: a subtree replaced, or mixed (a subtree replaced, a new condition"
        f" wrapped round a subtree, or a node taken away) ({_preset_default('mutation')})",
    )
    parser.add_argument(
        "--tournament",
        **option("tournament"),
        help=f"tournament size ({_preset_default('tournament')})",
    )
    parser.add_argument(
        "--islands",
        **option("islands"),
        help=f"demes with ring migration; 1: one population ({_preset_default('islands')})",
    )
    parser.add_argument(
        "--migrate-every",
        **option("migrate_every"),
        metavar="G",
        help=f"with --islands above 1: a migration every G generations (default {d.migrate_every})",
    )
    parser.add_argument(
        "--retest",
        **option("retest"),
        metavar="B",
        help="play the 10 best of each generation on B more battles (0: none;"
        f" {_preset_default('retest')})",
    )
    parser.add_argument(
        "--polish",
        **option("polish"),
        metavar="G",
        help="every G generations, race every guard edit of the best program and keep the"
        f" winner (a local search; 0: never; {_preset_default('polish')})",
    )
    parser.add_argument(
        "--polish-battles",
        **option("polish_battles"),
        metavar="B",
        help="battles of a polish race's first stage; the next two play 10 B and 100 B"
        f" (default {d.polish_battles})",
    )
    parser.add_argument(
        "--curriculum",
        **option("curriculum"),
        metavar="G",
        help="train the first G generations on rules whose hit probability falls faster with"
        " distance, eased linearly back to the rules' own (0: never;"
        f" {_preset_default('curriculum')})",
    )
    parser.add_argument(
        "--curriculum-slope",
        **option("curriculum_slope"),
        metavar="S",
        help="the hit probability's loss per cell that a curriculum starts from (default"
        f" {d.curriculum_slope}; the rules' own is {DEFAULT_RULES.hit_slope})",
    )
    parser.add_argument(
        "--curriculum-floor",
        **option("curriculum_floor"),
        metavar="P",
        help="the lowest hit probability a curriculum starts from, eased like the slope"
        " (default from --preset: 0, a shot from afar never hits at first, for the typed set"
        f" under strong; else the rules' own {DEFAULT_RULES.hit_floor} throughout)",
    )
    parser.add_argument(
        "--population",
        **option("population"),
        help=f"individuals of a generation ({_preset_default('population')})",
    )
    parser.add_argument(
        "--generations",
        **option("generations"),
        help=f"most generations (default {DEFAULT_GENERATIONS}; with --minutes, no limit)",
    )
    parser.add_argument(
        "--minutes",
        **option("minutes"),
        help="stop after this many minutes in all, the time before a resume included"
        " (default: no time limit)",
    )
    parser.add_argument(
        "--seed",
        **option("seed"),
        help="fixes the whole run (default 0; with --resume, the run's own)",
    )
    parser.add_argument(
        "--map",
        **option("map"),
        help="shipped map name or map file; several, separated by commas, spread the"
        " battles of every evaluation evenly over them (the final test is on the first;"
        f" default {d.map})",
    )
    parser.add_argument(
        "--out",
        **option("out"),
        help="output folder (default: a new runs/SET-FITNESS-SEED[-N])",
    )
    parser.add_argument(
        "--battles",
        **option("battles"),
        help=f"battles per evaluation ({_preset_default('battles')})",
    )
    parser.add_argument(
        "--elites",
        **option("elites"),
        help=f"best of the hall of fame copied into each new population (default {d.elites})",
    )
    parser.add_argument(
        "--checkpoint-every",
        **option("checkpoint_every"),
        metavar="K",
        help=f"a checkpoint after every K generations at most (default {d.checkpoint_every})",
    )
    parser.add_argument(
        "--checkpoint-share",
        **option("checkpoint_share"),
        metavar="F",
        help="checkpoints take at most this share of the run's time; 1: every K generations"
        f" (default {d.checkpoint_share})",
    )
    parser.add_argument(
        "--resume",
        **option("resume"),
        metavar="FILE",
        help="continue a checkpoint (default: none, a new run)",
    )
    parser.add_argument(
        "--workers",
        **option("workers"),
        help=f"evaluation processes without SCOOP (default {d.workers}: in this process)",
    )
    parser.add_argument(
        "--champion",
        **option("champion"),
        help="choose the champion among the hall of fame, or among it and the last population"
        f" ({_preset_default('champion')})",
    )
    parser.add_argument(
        "--champion-by",
        **option("champion_by"),
        help="compare the champion's candidates by the run's fitness or by success"
        f" ({_preset_default('champion_by')})",
    )
    parser.add_argument(
        "--screen-battles",
        **option("screen_battles"),
        help="with --champion population: battles each candidate plays to be a finalist"
        f" (default {d.screen_battles})",
    )
    parser.add_argument(
        "--finalists",
        **option("finalists"),
        help="with --champion population: candidates kept for the validation battles"
        f" (default {d.finalists})",
    )
    parser.add_argument(
        "--validation-battles",
        **option("validation_battles"),
        help="pick the champion among the finalists on this many battles (0: the hall of"
        f" fame's top; {_preset_default('validation_battles')})",
    )
    parser.add_argument(
        "--test-battles",
        **option("test_battles"),
        help=f"battles of the champion's final test (default {d.test_battles}; 0: none)",
    )
    parser.add_argument(
        "--test-seed",
        **option("test_seed"),
        help="seed of the final test (its battles are never training battles; default"
        f" {d.test_seed})",
    )
    parser.add_argument("--quiet", action="store_true", **option("quiet"), help="no progress lines")
    return parser


def add_cgp_arguments(parser, context="rooms", evolve_contexts=DEFAULTS.evolve_contexts):
    """Add the options of a contextual GP run to an ``argparse`` parser.

    ``context`` and ``evolve_contexts`` are the script's own defaults; the other
    options' defaults are :class:`~.settings.RunSettings`' (:func:`.settings.option`).
    """
    d = DEFAULTS
    parser.add_argument(
        "--context",
        **option("context", default=context),
        help="the genes' contexts: one gene per room of the map or per stage of the battle,"
        " or a point each in a measurement space (xy or generic) where the gene with the"
        " nearest point runs"
        + (f" (default {context})" if context else " (default: none, plain GP)"),
    )
    parser.add_argument(
        "--genes",
        **option("genes"),
        help=f"first genes of a nearest-contexts individual (default {d.genes})",
    )
    parser.add_argument(
        "--max-genes",
        **option("max_genes"),
        help="with --evolve-contexts: the best individual grows genes up to this many"
        f" (default {d.max_genes})",
    )
    parser.add_argument(
        "--gene-start",
        **option("gene_start"),
        help="new individuals: a random tree per gene, or one tree copied into every gene"
        f" (default {d.gene_start})",
    )
    evolve = parser.add_argument(
        "--evolve-contexts",
        action=argparse.BooleanOptionalAction,
        **option("evolve_contexts", default=evolve_contexts),
    )
    # set after the action is made: Python 3.10's BooleanOptionalAction would append
    # its own "(default: False)" to a help given to add_argument
    evolve.help = (
        "nearest contexts: their points move, and every --specialize-every generations the"
        " best individual tries to grow a gene (default "
        + ("--evolve-contexts)" if evolve_contexts else "--no-evolve-contexts)")
    )
    parser.add_argument(
        "--warm-share",
        **option("warm_share"),
        metavar="S",
        help="share of the budget spent with genes tied to one tree (plain GP) before they"
        f" untie (default {d.warm_share}; 0: contextual from the start)",
    )
    parser.add_argument(
        "--specialize-every",
        **option("specialize_every"),
        metavar="G",
        help="with --evolve-contexts: every G generations the best individual tries to grow"
        f" a gene (default {d.specialize_every}; 0: never)",
    )
    parser.add_argument(
        "--refine-every",
        **option("refine_every"),
        metavar="G",
        help="contexts that do not evolve (rooms, stages, or fixed points): every G"
        f" generations each gene of the {CGPConfig.refine_best} best individuals is refined"
        f" by a small GP, the other genes held fixed (default {d.refine_every}; 0: never)",
    )
    parser.add_argument(
        "--specialize-start",
        **option("specialize_start"),
        help="specialization's candidates: random trees (the paper) or mutants of the gene"
        f" that holds their context ({_preset_default('specialize_start')})",
    )
    budget = ",".join(map(str, d.specialize_budget))
    parser.add_argument(
        "--specialize-budget",
        **option("specialize_budget"),
        metavar="FIXED,PATIENCE,MAX",
        help="specialization: generations with fixed contexts, patience, most generations"
        f" (default {budget})",
    )
    return parser


def map_names(text):
    """The maps of ``--map``: one name or file, or several separated by commas.

    Raises:
        ValueError: For an empty name (``"paper,"``) or the same map twice.
    """
    names = [name.strip() for name in str(text).split(",")]
    if any(not name for name in names):
        raise ValueError(f"--map {text!r}: an empty map name")
    if len(set(names)) != len(names):
        raise ValueError(f"--map {text!r}: a map named twice")
    return names


def resolve_preset(args):
    """Fill the search settings of ``args`` left at ``None`` from ``args.preset``.

    The preset's settings are those for ``args.set_name``
    (:func:`.presets.settings_of`); a set left at its default (an
    :class:`~.settings.Unset`) becomes the one the preset runs in its place
    (:func:`.presets.set_of`: ``stack-stealth`` for the stack set under ``strong``).
    """
    name = getattr(args, "preset", None) or presets.DEFAULT_PRESET
    set_name = getattr(args, "set_name", None) or "stack"
    if isinstance(set_name, Unset):  # --set not given: the preset may run another set
        set_name = Unset(presets.set_of(name, set_name, getattr(args, "context", None)))
        args.set_name = set_name
    preset = presets.settings_of(name, set_name)
    for name, value in preset.items():
        if getattr(args, name, None) is None:
            setattr(args, name, value)
    return args


_SEARCH = (
    "fitness", "battles", "selection", "cases", "lexicase_ties", "tournament", "islands",
    "migrate_every", "retest", "mutation", "polish", "polish_battles", "curriculum",
    "curriculum_slope", "curriculum_floor",
)  # fmt: skip
"""The run options that are :class:`GPConfig` fields of the same name (and checkpoint settings)."""


_RESUMED = {**{name: name for name in ("seed", "population", *_SEARCH)}, "set_name": "set",
            "map": "map"}  # fmt: skip
"""The settings a resume takes from its checkpoint when they are not given again (left
``None``, or, for ``--set`` and ``--map``, at an :class:`~.settings.Unset` default):
field -> key of the checkpoint's settings."""


def adopt_checkpoint_settings(args, meta):
    """Fill the settings of ``args`` not given from a checkpoint's ``meta``; return them.

    A resume then needs only the checkpoint: the run's seed, population,
    search settings, primitive set and map are its own (the set and the map
    when they are at the script's default, an :class:`~.settings.Unset`).
    Settings given again are left as given (a resume refuses them where they
    differ: :func:`.checkpoint.check_same_run`).
    Call it before :func:`resolve_preset`, which fills what is still ``None``.
    Returns ``{checkpoint key: value}`` of what it filled (``set``, not ``set_name``).
    """
    if not isinstance(meta, dict):
        return {}  # check_same_run names the damage
    filled = {}
    for name, key in _RESUMED.items():
        now, value = getattr(args, name, None), meta.get(key)
        if value is not None and (now is None or isinstance(now, Unset) and isinstance(value, str)):
            setattr(args, name, value)
            filled[key] = value
    return filled


def run_config(args):
    """The :class:`GPConfig` (or :class:`CGPConfig`, with ``--context``) of parsed ``args``."""
    resolve_preset(args)
    gp_config = GPConfig(set_name=args.set_name, **{name: getattr(args, name) for name in _SEARCH})
    if getattr(args, "context", None) is None:
        return gp_config
    return CGPConfig(
        gp=gp_config,
        context=args.context,
        genes=args.genes,
        max_genes=args.max_genes,
        gene_start=args.gene_start,
        warm_share=args.warm_share,
        evolve_contexts=args.evolve_contexts,
        specialize_every=args.specialize_every,
        specialize_options=(
            *zip(
                ("fixed_generations", "patience", "max_generations"),
                args.specialize_budget,
                strict=True,
            ),
            ("start", args.specialize_start),
        ),
        refine_every=args.refine_every,
    )


def run_meta(args, config):
    """What a checkpoint records of a run's settings (JSON-ready); a resume must match it."""
    extra = {}
    if isinstance(config, CGPConfig):
        extra = {
            "context": config.context,
            "evolve_contexts": config.evolve_contexts,
            "gene_start": config.gene_start,
            "warm_share": config.warm_share,
            "specialize_start": dict(config.specialize_options).get("start"),
        }
    return {
        **extra,
        "set": config.set_name,
        **{name: getattr(args, name) for name in _SEARCH},
        "map": args.map,
        "seed": args.seed,
        "population": args.population,
        "elites": args.elites,
        "rules": DEFAULT_RULES.to_dict(),
    }


def technique_parser(name, description=None, prog=None):
    """The ``argparse`` parser of technique ``name``'s experiment script (:data:`TECHNIQUES`).

    Its set and fitness defaults, and for contextual GP its context options,
    come from the technique's entry.
    """
    technique = get_technique(name)
    own = script_settings(technique)
    parser = argparse.ArgumentParser(
        prog=prog, description=description or f"Evolve a soldier: {technique.label}."
    )
    add_run_arguments(parser, own["set_name"], own["fitness"], technique.context)
    if technique.context is not None:
        add_cgp_arguments(parser, own["context"], own["evolve_contexts"])
    return parser
