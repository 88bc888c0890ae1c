"""Contextual GP runs: the toolbox, specialization and refinement steps (the paper's CGP).

:func:`make_cgp_toolbox` returns a ``deap.base.Toolbox`` with the same names as
the GP toolbox (:mod:`.toolbox`), so the same generational loop
(:func:`.algorithms.eaSoldier`) runs it: individuals are lists of genes,
``mate`` is contextual crossover and ``mutate`` single- or multi-gene
mutation (:mod:`.cgp_operators`); selection is unchanged (tournament of two).

Between generations, :func:`cgp_extra_step` adds what the paper adds:

- automatic contexts (``nearest`` points): every ``specialize_every``
  generations the best individual tries to grow a new gene
  (:func:`.specialize.specialize`); a success joins the next population;
- manual contexts (rooms, stages; fixed): every ``refine_every`` generations
  each gene of the best individuals is refined by a small GP with the other
  genes held fixed, and the refined individuals are put back into the
  population (the paper's alternation).
"""

import copy
from dataclasses import dataclass, field

from deap import base, tools

from soldier_deap import scores
from soldier_deap.evolution import cgp_operators, selection
from soldier_deap.evolution.algorithms import vary
from soldier_deap.evolution.evaluate import EvalSpec, Evaluator, tallies_of
from soldier_deap.evolution.specialize import Candidate, breeding_toolbox, forget, specialize
from soldier_deap.evolution.toolbox import GPConfig, individual_class, make_toolbox
from soldier_deap.genes import ContextSpec, Gene
from soldier_deap.rules import DEFAULT_RULES


@dataclass(frozen=True)
class CGPConfig:
    """The settings of a contextual GP run (GP settings in ``gp``).

    ``context`` is ``rooms``, ``stages``, ``nearest xy`` or ``nearest generic``;
    ``genes`` the initial number of genes of ``nearest`` individuals (rooms and
    stages have one gene per room or stage); ``evolve_contexts`` lets points
    move (automatic contexts).
    """

    gp: GPConfig = field(default_factory=GPConfig)
    context: str = "rooms"
    genes: int = 2
    evolve_contexts: bool = False
    nearest_share: float = 0.6
    several: float = 0.5
    context_chance: float = 0.1
    step: float = 0.1
    max_genes: int = 8
    # "random": every gene of a new individual grows its own tree; "same": one
    # random tree copied into every gene, which then specialize (a plain GP
    # program's start, so kills come as early as in GP).
    gene_start: str = "random"
    # The warm start: this share of the run's budget (minutes, or generations)
    # is spent with every individual's genes tied to one tree, which is plain GP
    # on the same set; then the genes untie and specialize. Contextual variation
    # from random genes changes one context's behaviour at a time, which 120
    # noisy battles rarely see, so without it 30 minutes on 2 cores teach the
    # room and xy runs to find the enemy but hardly ever to win (docs/cgp.md).
    warm_share: float = 0.5
    specialize_every: int = 25
    # The paper: contexts held fixed for about 100 generations of the competition,
    # which gives up after 200 generations without progress.
    specialize_options: tuple = (
        ("fixed_generations", 100),
        ("patience", 200),
        ("max_generations", 400),
    )
    refine_every: int = 25
    refine_best: int = 2
    refine_generations: int = 5
    refine_size: int = 12

    def __post_init__(self):
        """Validate the settings; errors name the field and the value."""
        if self.gp.curriculum:
            raise ValueError(
                f"a curriculum of rules (curriculum {self.gp.curriculum}) is for single programs;"
                " contextual GP's specialization compares genes on the run's own rules"
            )
        spec = ContextSpec.from_text(self.context)
        if spec.has_points and self.genes < 1:
            raise ValueError(f"CGPConfig.genes must be >= 1, got {self.genes}")
        for name in ("nearest_share", "several", "context_chance", "warm_share"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"CGPConfig.{name} must be in [0, 1], got {getattr(self, name)}")
        if self.gene_start not in ("random", "same"):
            raise ValueError(
                f"CGPConfig.gene_start must be random or same, got {self.gene_start!r}"
            )
        for name in ("specialize_every", "refine_every", "refine_best", "refine_generations"):
            if getattr(self, name) < 0:
                raise ValueError(f"CGPConfig.{name} must be >= 0, got {getattr(self, name)}")

    @property
    def spec(self):
        """The :class:`ContextSpec` of the run."""
        return ContextSpec.from_text(self.context)

    @property
    def cxpb(self):
        """Crossover probability (of the GP settings)."""
        return self.gp.cxpb

    @property
    def mutpb(self):
        """Mutation probability (of the GP settings)."""
        return self.gp.mutpb

    @property
    def islands(self):
        """Demes (of the GP settings)."""
        return self.gp.islands

    @property
    def migrate_every(self):
        """Generations between migrations (of the GP settings)."""
        return self.gp.migrate_every

    @property
    def retest(self):
        """Extra battles for the best of each generation (of the GP settings)."""
        return self.gp.retest

    @property
    def retest_top(self):
        """How many of the best are retested (of the GP settings)."""
        return self.gp.retest_top

    @property
    def polish(self):
        """Polishing is for single programs: never in contextual GP."""
        return 0

    @property
    def curriculum(self):
        """A curriculum of rules is for single programs: never in contextual GP."""
        return 0

    @property
    def set_name(self):
        """The primitive set's name."""
        return self.gp.set_name

    @property
    def fitness(self):
        """The fitness name."""
        return self.gp.fitness


def contextual_class(fitness):
    """Return the ``creator`` class of contextual individuals (a ``list`` of genes)."""
    return individual_class(fitness, list, "Contextual", last_variation=None)


def make_cgp_toolbox(config, arena, rules=DEFAULT_RULES, seed=0):
    """Return a ``deap.base.Toolbox`` for a contextual GP run (see the module docstring).

    ``arena`` may be a list of arenas (training on several maps); labelled
    contexts (rooms) then need the same labels on every map.
    """
    arenas = list(arena) if isinstance(arena, (list, tuple)) else [arena]
    arena = arenas[0]
    gp_toolbox = make_toolbox(config.gp, arenas, rules, seed)
    pset, spec = gp_toolbox.pset, config.spec
    if not spec.has_points:
        for other in arenas[1:]:
            if spec.labels(other) != spec.labels(arena):
                raise ValueError(
                    f"context {config.context!r} has genes {spec.labels(arena)} on map"
                    f" {arena.map.name!r} but {spec.labels(other)} on {other.map.name!r}:"
                    " train such a behaviour on one map"
                )
    individual = contextual_class(config.fitness)
    count = config.genes if spec.has_points else len(spec.labels(arena))
    toolbox = base.Toolbox()
    toolbox.pset, toolbox.config, toolbox.arena, toolbox.rules = pset, config, arena, rules
    toolbox.context = spec
    toolbox.spec = EvalSpec.make(
        config.set_name,
        config.fitness,
        arenas,
        rules,
        seed,
        config.gp.battles,
        context=spec,
        cases=selection.needs_cases(config.gp.selection) and config.gp.cases,
    )
    toolbox.register(
        "genes", _new_genes, count, pset, spec, config.gp.init_min, config.gp.init_max,
        arena, rules, config.gene_start == "same" or config.warm_share > 0,
    )  # fmt: skip
    toolbox.register("individual", tools.initIterate, individual, toolbox.genes)
    toolbox.register("population", tools.initRepeat, list, toolbox.individual)
    toolbox.register("individual_from", individual)
    toolbox.register("evaluate", Evaluator(toolbox.spec))
    selection.register_selection(
        toolbox, config.gp.selection, config.gp.tournament, config.gp.lexicase_ties
    )
    toolbox.register("mutate_tree", gp_toolbox.mutate)
    toolbox.register("mate_tree", gp_toolbox.mate)
    toolbox.register(
        "mate", cgp_operators.cxContextual, pset=pset, spec=spec,
        evolve_contexts=config.evolve_contexts, nearest_share=config.nearest_share, rules=rules,
    )  # fmt: skip
    toolbox.register(
        "mutate", cgp_operators.mutGenes, mutate_tree=gp_toolbox.mutate, spec=spec,
        evolve_contexts=config.evolve_contexts, several=config.several,
        context_chance=config.context_chance, step=config.step, rules=rules,
    )  # fmt: skip
    toolbox.register("map", map)
    return toolbox


def tied_toolbox(toolbox):
    """Return a copy of a contextual ``toolbox`` for the warm start (genes tied to one tree).

    Its ``mate`` and ``mutate`` are :func:`.cgp_operators.cxTied` and
    :func:`.cgp_operators.mutTied` on the GP toolbox's tree operators; all else
    (evaluation, selection, the ``map``) is shared with ``toolbox``.
    """
    tied = copy.copy(toolbox)
    tied.register("mate", cgp_operators.cxTied, mate_tree=toolbox.mate_tree)
    tied.register("mutate", cgp_operators.mutTied, mutate_tree=toolbox.mutate_tree)
    return tied


def _new_genes(count, pset, spec, init_min, init_max, arena, rules, same):
    genes = cgp_operators.genesFromRandom(count, pset, spec, init_min, init_max, arena, rules)
    if same:
        for gene in genes[1:]:
            gene.tree = copy.deepcopy(genes[0].tree)
    return genes


def _fitness_of(gene_lists, toolbox, generation):
    values = scores.get_fitness(toolbox.config.fitness).values
    return [values(t) for t in tallies_of(gene_lists, toolbox.spec, generation)]


def refine_gene(individual, index, toolbox, generation):
    """Refine gene ``index`` of ``individual`` by a small GP, the other genes held fixed.

    A population of ``refine_size`` variants of the gene's tree (the original
    and mutants) evolves for ``refine_generations`` generations, each variant
    judged as the individual with that tree in place, on generation
    ``generation``'s battles. Each generation keeps the best variant found so far
    and breeds the others as the GP loop breeds (:func:`.algorithms.vary` with
    tournaments of two, crossover with ``cxpb``, else mutation), as
    specialization does. Returns the best individual found (a new one), or
    ``individual`` if none beat it.
    """
    config = toolbox.config
    point = individual[index].point

    def with_tree(tree):
        genes = [Gene(g.point, g.tree) for g in individual]
        genes[index] = Gene(point, tree)
        return genes

    def judged(candidates):
        fits = _fitness_of([with_tree(c.gene.tree) for c in candidates], toolbox, generation)
        for candidate, fit in zip(candidates, fits, strict=True):
            candidate.fitness = fit
        return candidates

    base_tree = individual[index].tree
    trees = [toolbox.clone(base_tree)]
    trees += [
        toolbox.mutate_tree(toolbox.clone(base_tree))[0] for _ in range(config.refine_size - 1)
    ]
    variants = judged([Candidate(Gene(point, tree)) for tree in trees])
    baseline = best = variants[0]
    breeder = breeding_toolbox(toolbox.pset, None, toolbox.mutate_tree, False, (), toolbox.rules)
    for _ in range(config.refine_generations):
        children = vary(
            variants, breeder, config.refine_size - 1, config.cxpb, 1.0 - config.cxpb,
            invalidate=forget,
        )  # fmt: skip
        judged(children)
        variants = [best, *children]
        top = max(children, key=_candidate_fitness)  # max keeps the first of equals
        if top.fitness > best.fitness:
            best = top
    if best is baseline:
        return individual
    return toolbox.individual_from(with_tree(best.gene.tree))


def _candidate_fitness(candidate):
    return candidate.fitness


def cgp_extra_step(population, toolbox, generation, out=None):
    """The step between generations of a contextual run; returns individuals to insert.

    ``out`` (a text stream, or ``None`` for silence) gets a line when a
    specialization or refinement step starts and one when it ends: a step can
    take as long as many generations.
    """
    config, spec = toolbox.config, toolbox.context

    def say(text):
        if out is not None:
            print(text, file=out, flush=True)

    ranked = sorted(population, key=lambda ind: ind.fitness, reverse=True)
    if spec.has_points and config.evolve_contexts:
        if not config.specialize_every or (generation + 1) % config.specialize_every:
            return []
        best = ranked[0]
        if len(best) >= config.max_genes:
            return []
        say(f"specialization after generation {generation}: the best of {len(best)} genes"
            " tries a new gene")  # fmt: skip
        grown, report = specialize(
            best,
            lambda gene_lists: _fitness_of(gene_lists, toolbox, generation),
            toolbox.pset,
            spec,
            toolbox_mutate=toolbox.mutate_tree,
            rules=toolbox.rules,
            **dict(config.specialize_options),
        )
        outcome = (
            f"a gene at {report['point']} joins ({len(grown)} genes)"
            if report["succeeded"]
            else f"no candidate beat it (stopped: {report['stopped']})"
        )
        say(f"specialization: {report['generations']} generations,"
            f" {report['candidates']} candidates; {outcome}")  # fmt: skip
        return [] if grown is best else [toolbox.individual_from(grown)]
    if not config.refine_every or (generation + 1) % config.refine_every:
        return []
    chosen = ranked[: config.refine_best]
    say(f"refinement after generation {generation}: every gene of the best {len(chosen)}")
    refined = []
    for ind in chosen:
        current = ind
        for index in range(len(ind)):
            current = refine_gene(current, index, toolbox, generation)
        if current is not ind:
            refined.append(current)
    say(f"refinement: {len(refined)} of {len(chosen)} improved")
    return refined
