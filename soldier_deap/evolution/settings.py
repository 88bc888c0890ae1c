"""The settings of a run, as a dataclass: :class:`RunSettings`.

One field per option of a run's command line (``soldier-deap evolve``,
``experiments/*.py``), under its ``argparse`` name, with its type and default
written here once: :mod:`.options` builds the command line from these fields
(:func:`option`), adding only the help words and each script's own set,
fitness and contexts. A field's metadata holds what its value is checked
against, as the command line checks it: its ``choices`` and its ``type`` (an
:mod:`soldier_deap.argtypes` function of the text).
"""

import argparse
import dataclasses
from dataclasses import dataclass

from soldier_deap import scores
from soldier_deap.arena import DEFAULT_MAP
from soldier_deap.argtypes import (
    MAX_GENERATIONS,
    hit_slope,
    non_negative_int,
    positive_int,
    positive_minutes,
    probability,
    share,
)
from soldier_deap.evolution.cgp import CGPConfig
from soldier_deap.evolution.champion import CRITERIA, POOLS
from soldier_deap.evolution.curriculum import DEFAULT_START_SLOPE
from soldier_deap.evolution.operators import MUTATIONS
from soldier_deap.evolution.presets import DEFAULT_PRESET, PRESETS
from soldier_deap.evolution.selection import SELECTIONS, TIES
from soldier_deap.programs.sets import PRIMITIVE_SETS

DEFAULT_GENERATIONS = 1000
"""The most generations of a run given neither ``generations`` nor ``minutes``."""


def _budget(text):
    try:
        fixed, patience, most = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected three integers FIXED,PATIENCE,MAX, got {text!r}"
        ) from None
    if min(fixed, patience, most) < 0:
        raise argparse.ArgumentTypeError(f"generation counts must be >= 0, got {text!r}")
    return fixed, patience, most


def _share(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1), got {text!r}") from None
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1), got {text!r}")
    return value


class Unset(str):
    """A default that the command line did not give, as text (``--set``, ``--map``).

    It equals and works as its text; being of this class says only that it was
    not given, so a resume may take the checkpoint's value instead
    (:func:`.options.adopt_checkpoint_settings`).
    """

    __slots__ = ()


def _field(default, check=None, choices=None):
    # a field, and what its command-line option checks its text against (argparse's type)
    return dataclasses.field(default=default, metadata={"type": check, "choices": choices})


@dataclass
class RunSettings:
    """The settings of a run, as a dataclass: what the command line of a run sets.

    Its fields are the options of :func:`.options.add_run_arguments` and
    :func:`.options.add_cgp_arguments` (``context=None``: plain GP), under their
    ``argparse`` names (``set_name`` for ``--set``), with the same defaults, so
    ``run(RunSettings(population=100, generations=20, out="runs/x"))`` is
    ``experiments/stack_gp.py --population 100 --generations 20 --out runs/x``.
    Fields left ``None`` come from ``preset``. Each value is checked as the
    command line would check it (``ValueError`` naming the field).
    """

    # -- the search: what ``preset`` fills when left None (:func:`.options.resolve_preset`)
    set_name: str = _field(Unset("stack"), choices=tuple(PRIMITIVE_SETS))
    """Primitive set (``--set``)."""
    preset: str = _field(DEFAULT_PRESET, choices=sorted(PRESETS))
    """Named search settings (:mod:`.presets`) that fill the fields left ``None``."""
    fitness: str | None = _field(None, choices=sorted(scores.FITNESSES))
    """The fitness that scores an individual's battles."""
    selection: str | None = _field(None, choices=SELECTIONS)
    """Parent selection: tournament, double tournament or lexicase."""
    cases: str | None = _field(None, choices=tuple(scores.CASE_LEVELS))
    """Lexicase's case score of a battle."""
    lexicase_ties: str | None = _field(None, choices=TIES)
    """Lexicase's pick among individuals tied on every battle."""
    mutation: str | None = _field(None, choices=tuple(MUTATIONS))
    """Mutation operator (:data:`.operators.MUTATIONS`)."""
    tournament: int | None = _field(None, check=positive_int)
    """Tournament size."""
    islands: int | None = _field(None, check=positive_int)
    """Demes with ring migration (1: one population)."""
    migrate_every: int = _field(10, check=positive_int)
    """With ``islands`` above 1: generations between migrations."""
    retest: int | None = _field(None, check=non_negative_int)
    """More battles for the 10 best of each generation (0: none)."""
    polish: int | None = _field(None, check=non_negative_int)
    """Generations between polishes of the best program (0: never)."""
    polish_battles: int = _field(200, check=positive_int)
    """Battles of a polish race's first stage."""
    curriculum: int | None = _field(None, check=non_negative_int)
    """Generations trained on harder-hitting rules, eased back (0: never)."""
    curriculum_slope: float = _field(DEFAULT_START_SLOPE, check=hit_slope)
    """The hit probability's loss per cell that a curriculum starts from."""
    curriculum_floor: float | None = _field(None, check=probability)
    """The lowest hit probability a curriculum starts from (None: the rules' own)."""
    # -- the budget and the battles
    population: int | None = _field(None, check=positive_int)
    """Individuals of a generation."""
    generations: int | None = _field(None, check=positive_int)
    """Most generations (None: :data:`DEFAULT_GENERATIONS`, or no limit with ``minutes``)."""
    minutes: float | None = _field(None, check=positive_minutes)
    """The whole run's time budget, resumes included (None: no limit)."""
    seed: int | None = _field(None, check=non_negative_int)
    """Fixes the whole run (None: a resumed run's own, else 0)."""
    map: str = _field(Unset(DEFAULT_MAP))
    """Map name or file; several separated by commas (the final test on the first)."""
    out: str | None = _field(None)
    """Output folder (None: a new ``runs/SET-FITNESS-SEED[-N]``)."""
    battles: int | None = _field(None, check=positive_int)
    """Battles per evaluation."""
    elites: int = _field(1, check=non_negative_int)
    """Best of the hall of fame copied into each new population."""
    # -- checkpoints, workers, the champion's choice and test
    checkpoint_every: int = _field(1, check=positive_int)
    """A checkpoint after every K generations at most."""
    checkpoint_share: float = _field(0.05, check=share)
    """Checkpoints take at most this share of the run's time (1: every K generations)."""
    resume: str | None = _field(None)
    """A checkpoint to continue (None: a new run)."""
    workers: int = _field(1, check=positive_int)
    """Evaluation processes without SCOOP (1: in this process)."""
    champion: str | None = _field(None, choices=POOLS)
    """Where the champion is chosen: the hall of fame, or it and the last population."""
    champion_by: str | None = _field(None, choices=CRITERIA)
    """What the champion is chosen by: the run's fitness, or success."""
    screen_battles: int = _field(1000, check=positive_int)
    """With ``champion`` "population": battles a candidate plays to be a finalist."""
    finalists: int = _field(25, check=positive_int)
    """With ``champion`` "population": the candidates kept for the validation battles."""
    validation_battles: int | None = _field(None, check=non_negative_int)
    """Battles that pick the champion among the finalists (0: the hall of fame's top)."""
    test_battles: int = _field(400_000, check=non_negative_int)
    """Battles of the champion's final test (0: none)."""
    test_seed: int = _field(0, check=non_negative_int)
    """Seed of the final test."""
    quiet: bool = _field(False)
    """No progress lines."""
    # -- contextual GP (``context`` None: plain GP)
    context: str | None = _field(None, choices=("rooms", "stages", "nearest xy", "nearest generic"))
    """The genes' contexts (None: plain GP, one tree)."""
    genes: int = _field(2, check=positive_int)
    """First genes of a nearest-contexts individual."""
    max_genes: int = _field(8, check=positive_int)
    """With ``evolve_contexts``: the most genes the best individual grows to."""
    gene_start: str = _field(CGPConfig.gene_start, choices=("random", "same"))
    """New individuals: a random tree per gene, or one tree copied into every gene."""
    evolve_contexts: bool = _field(False)
    """Nearest contexts: their points move and the best individual grows genes."""
    warm_share: float = _field(CGPConfig.warm_share, check=_share)
    """Share of the budget spent with the genes tied to one tree (0: none)."""
    specialize_every: int = _field(25, check=non_negative_int)
    """With ``evolve_contexts``: generations between tries to grow a gene (0: never)."""
    refine_every: int = _field(25, check=non_negative_int)
    """Contexts that do not evolve: generations between refinements of genes (0: never)."""
    specialize_start: str | None = _field(None, choices=("random", "mutants"))
    """Specialization's candidates: random trees or mutants of the gene."""
    specialize_budget: tuple[int, int, int] = _field((100, 200, 400), check=_budget)
    """Specialization's generations: fixed contexts, patience, most."""
    # -- the run folder
    overwrite: bool = _field(False)
    """Replace the files of another run in ``out`` (else such a folder is refused)."""

    def __post_init__(self):
        # what argparse checks on the command line: each option's choices and type
        for item in dataclasses.fields(self):
            value = getattr(self, item.name)
            if value is None or value == item.default:
                continue
            choices, check = item.metadata["choices"], item.metadata["type"]
            if choices is not None and value not in choices:
                known = ", ".join(map(str, choices))
                raise ValueError(f"RunSettings.{item.name}: {value!r} is not one of {known}")
            if check is not None and not isinstance(value, tuple):
                try:
                    check(str(value))
                except argparse.ArgumentTypeError as error:
                    raise ValueError(f"RunSettings.{item.name}: {error}") from None

    def settle_budget(self):
        """Give ``seed`` and ``generations`` left ``None`` their values; return whether capped.

        Call it after a resume has taken the checkpoint's seed. ``False``: the
        run has ``minutes`` alone, and no generation limit.
        """
        if self.seed is None:
            self.seed = 0
        capped = self.generations is not None or self.minutes is None
        if self.generations is None:
            self.generations = DEFAULT_GENERATIONS if capped else MAX_GENERATIONS
        return capped

    @classmethod
    def from_namespace(cls, args):
        """The settings of parsed ``args``: its attributes that are fields (the others left)."""
        names = (item.name for item in dataclasses.fields(cls))
        return cls(**{name: getattr(args, name) for name in names if hasattr(args, name)})


DEFAULTS = RunSettings()
"""Every field at its default."""


def option(name, **overrides):
    """The ``add_argument`` keywords of field ``name``: its default, type and choices.

    ``overrides`` (a script's own default, say) win over the field's.
    """
    item = next(f for f in dataclasses.fields(RunSettings) if f.name == name)
    keywords = {"default": item.default}
    for key in ("type", "choices"):
        if item.metadata[key] is not None:
            keywords[key] = item.metadata[key]
    return {**keywords, **overrides}
