"""Toolbox factories: the DEAP pieces of a soldier GP run, built on demand.

``make_toolbox`` returns an ordinary ``deap.base.Toolbox`` with DEAP's own
generators, ``selTournament`` (size 2, as the paper), subtree crossover and
mutation for typed trees (:mod:`.operators`), ADF repair after every variation
and ``gp.staticLimit`` on size and height. Nothing is registered with
``creator`` at import time: :func:`individual_class` creates the classes the
first time a run asks for them, so tests and SCOOP workers stay clean.

Rates (the paper names reproduction, mutation and crossover but not their
rates): crossover 0.8, mutation 0.15 (a subtree two-thirds of the time, a
parameter or constant one-third), reproduction 0.05; see ``docs/evolution.md``.
"""

from dataclasses import dataclass

from deap import base, creator, gp, tools

from soldier_deap import scores
from soldier_deap.evolution import operators, selection
from soldier_deap.evolution.curriculum import DEFAULT_START_SLOPE
from soldier_deap.evolution.evaluate import EvalSpec, Evaluator
from soldier_deap.programs import sets
from soldier_deap.rules import DEFAULT_RULES


@dataclass(frozen=True)
class GPConfig:
    """The settings of a GP run that shape its toolbox (all have the paper's defaults)."""

    set_name: str = "stack"
    fitness: str = scores.DEFAULT_FITNESS
    battles: int = 120
    init_min: int = 2
    init_max: int = 6
    mutation_min: int = 0
    mutation_max: int = 3
    tournament: int = 2
    selection: str = "tournament"  # a name of selection.SELECTIONS
    cases: str = "staged"  # lexicase's case levels, a name of scores.CASE_LEVELS
    lexicase_ties: str = "random"  # lexicase's pick among full ties, selection.TIES
    islands: int = 1  # demes bred apart, with ring migration (algorithms.vary)
    migrate_every: int = 10  # generations between migrations when islands > 1
    retest: int = 0  # extra battles for the best of each generation (algorithms.retest)
    retest_top: int = 10  # how many of the best are retested
    mutation: str = "subtree"  # a name of operators.MUTATIONS
    polish: int = 0  # generations between polishes of the best program (polish.py); 0: never
    polish_battles: int = 200  # battles of a polish race's first stage (polish.race_stages)
    polish_sizes: tuple = (2, 1, 4)  # guard slot sizes of a polish (neighbours.GUARD_SIZES)
    curriculum: int = 0  # generations of a curriculum of rules (curriculum.py); 0: none
    curriculum_slope: float = DEFAULT_START_SLOPE  # the hit_slope a curriculum starts from
    curriculum_floor: float | None = None  # the hit_floor it starts from (None: the rules')
    cxpb: float = 0.8
    mutpb: float = 0.15
    parameter_mutation: float = 1.0 / 3.0

    def __post_init__(self):
        """Validate the settings; errors name the field and the value."""
        if self.set_name not in sets.PRIMITIVE_SETS:
            known = ", ".join(sorted(sets.PRIMITIVE_SETS))
            raise ValueError(f"unknown primitive set {self.set_name!r}; known sets: {known}")
        scores.get_fitness(self.fitness)
        if self.selection not in selection.SELECTIONS:
            known = ", ".join(selection.SELECTIONS)
            raise ValueError(f"unknown selection {self.selection!r}; known: {known}")
        if self.cases not in scores.CASE_LEVELS:
            known = ", ".join(scores.CASE_LEVELS)
            raise ValueError(f"unknown case levels {self.cases!r}; known: {known}")
        if self.lexicase_ties not in selection.TIES:
            known = ", ".join(selection.TIES)
            raise ValueError(f"unknown lexicase ties {self.lexicase_ties!r}; known: {known}")
        if self.mutation not in operators.MUTATIONS:
            known = ", ".join(operators.MUTATIONS)
            raise ValueError(f"unknown mutation {self.mutation!r}; known: {known}")
        if self.retest < 0 or self.retest_top < 1:
            raise ValueError(
                f"GPConfig.retest must be >= 0 and retest_top >= 1, got {self.retest},"
                f" {self.retest_top}"
            )
        if self.polish < 0 or self.polish_battles < 1:
            raise ValueError(
                f"GPConfig.polish must be >= 0 and polish_battles >= 1, got {self.polish},"
                f" {self.polish_battles}"
            )
        if self.curriculum < 0 or not self.curriculum_slope >= 0.0:
            raise ValueError(
                f"GPConfig.curriculum must be >= 0 and curriculum_slope >= 0, got"
                f" {self.curriculum}, {self.curriculum_slope}"
            )
        if self.curriculum_floor is not None and not 0.0 <= self.curriculum_floor <= 1.0:
            raise ValueError(
                f"GPConfig.curriculum_floor must be None or in [0, 1], got {self.curriculum_floor}"
            )
        for name in ("battles", "init_min", "tournament", "islands", "migrate_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"GPConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.init_max < self.init_min or self.mutation_max < self.mutation_min < 0:
            raise ValueError("GPConfig tree heights need min <= max (and mutation_min >= 0)")
        for name in ("cxpb", "mutpb", "parameter_mutation"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"GPConfig.{name} must be in [0, 1], got {getattr(self, name)}")
        if self.cxpb + self.mutpb > 1.0:
            raise ValueError(f"GPConfig.cxpb + mutpb must be <= 1, got {self.cxpb + self.mutpb}")


def individual_class(fitness, container=gp.PrimitiveTree, prefix="Soldier", **attributes):
    """Return the ``creator`` individual class for a fitness name.

    GP individuals are ``PrimitiveTree`` s (``creator.Soldier_staged``, ...);
    contextual GP passes ``list`` and its own prefix. The classes are created
    on first use and reused after; every individual also has a ``tally``.
    """
    weights = scores.get_fitness(fitness).weights
    key = fitness.replace("-", "_")
    fitness_name, individual_name = f"Fitness_{key}", f"{prefix}_{key}"
    if not hasattr(creator, fitness_name):
        creator.create(fitness_name, base.Fitness, weights=weights)
    if not hasattr(creator, individual_name):
        creator.create(
            individual_name,
            container,
            fitness=getattr(creator, fitness_name),
            tally=None,
            **attributes,
        )
    return getattr(creator, individual_name)


def make_toolbox(config, arena, rules=DEFAULT_RULES, seed=0):
    """Return a ``deap.base.Toolbox`` for a GP run.

    Registered: ``pset``, ``spec`` (an :class:`EvalSpec`), ``expr``,
    ``individual``, ``population``, ``evaluate`` (an :class:`Evaluator`),
    ``select``, ``mate``, ``mutate``, ``expr_mut``, ``map`` (the built-in
    ``map``; see :mod:`.parallel` for SCOOP) and ``individual_from`` (wrap a
    tree as an individual).
    """
    pset = sets.get_pset(config.set_name, rules)
    individual = individual_class(config.fitness)
    toolbox = base.Toolbox()
    toolbox.pset = pset
    toolbox.config = config
    toolbox.spec = EvalSpec.make(
        config.set_name, config.fitness, arena, rules, seed, config.battles,
        cases=selection.needs_cases(config.selection) and config.cases,
    )  # fmt: skip
    if config.init_max > rules.max_height:
        raise ValueError(
            f"GPConfig.init_max {config.init_max} is above the height limit {rules.max_height}"
        )
    toolbox.register("expr", _gen_repaired, pset=pset, min_=config.init_min, max_=config.init_max)
    toolbox.register("individual", tools.initIterate, individual, toolbox.expr)
    toolbox.register("population", tools.initRepeat, list, toolbox.individual)
    toolbox.register("individual_from", individual)
    toolbox.register("evaluate", Evaluator(toolbox.spec))
    selection.register_selection(toolbox, config.selection, config.tournament, config.lexicase_ties)
    toolbox.register("expr_mut", gp.genGrow, min_=config.mutation_min, max_=config.mutation_max)
    toolbox.register("mate", operators.cxSubtree, pset=pset)
    toolbox.register(
        "mutate",
        operators.MUTATIONS[config.mutation],
        expr=toolbox.expr_mut,
        pset=pset,
        parameter_mutation=config.parameter_mutation,
    )
    toolbox.decorate("mate", *operators.limit(rules))
    toolbox.decorate("mutate", *operators.limit(rules))
    toolbox.register("map", map)
    toolbox.register("clone", operators.clone)
    return toolbox


def _gen_repaired(pset, min_, max_):
    # DEAP's ramped half-and-half on the global random, then the ADF repair;
    # a tree over the size limits is grown again (wide nodes make full trees big).
    rules = pset.rules
    while True:
        tree = sets.repair(gp.PrimitiveTree(gp.genHalfAndHalf(pset, min_, max_)), pset)
        if sets.within_limits(tree, rules):
            return tree
