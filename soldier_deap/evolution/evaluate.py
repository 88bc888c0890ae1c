"""Evaluating programs: battles -> tallies -> DEAP fitness values.

Every individual of a generation meets the same battles (common random
numbers): generation ``g`` of a run seeded ``seed`` plays battle indices
``g * battles .. (g + 1) * battles - 1`` of that seed's streams, so selection
compares like with like and a new generation meets new battles.

Work travels as :class:`EvalTask` objects, never pickled trees or ``creator``
classes, so SCOOP workers and process pools need nothing but this package. A
task of programs without contexts (fast engine) holds their packed bytecode,
lowered in the root in one batch, each behaviour once (programs that play
alike, :func:`soldier_deap.engine.pack.distinct`, are played once for all of
them, as in this process), so a worker only plays the battles; other tasks
hold tree *strings*, which a worker parses (without ``eval``). Either way a
worker returns plain tuples.

An individual is a program tree (GP) or a list of :class:`~soldier_deap.genes.Gene`
(contextual GP, with ``EvalSpec.context`` naming the kind of context); as a
task it travels as a line, or as a tuple of ``(point or None, line)`` pairs.
"""

from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from soldier_deap import scores
from soldier_deap.arena import get_arena, parse_map
from soldier_deap.evolution import parallel
from soldier_deap.genes import ContextSpec, Gene
from soldier_deap.programs import sets
from soldier_deap.programs.parse import parse_program
from soldier_deap.rules import Rules


@dataclass(frozen=True)
class EvalSpec:
    """What an evaluation needs besides the programs: JSON-ready and picklable."""

    set_name: str
    fitness: str
    map_name: str
    map_text: str
    rules: tuple  # sorted (name, value) pairs of Rules.to_dict()
    seed: int
    battles: int
    engine: str = "fast"
    context: str | None = None  # ContextSpec.to_text() of contextual individuals
    # also keep each battle's score, for lexicase selection: False, or a name of
    # scores.CASE_LEVELS (True: "staged")
    cases: bool | str = False
    more_maps: tuple = ()  # (name, text) of further training maps: battles spread over all

    @classmethod
    def make(
        cls, set_name, fitness, arena, rules, seed, battles, engine="fast", context=None,
        cases=False,
    ):  # fmt: skip
        """Build a spec from live objects (an ``Arena`` and a ``Rules``).

        ``arena`` may be a list of arenas: the battles of an evaluation are
        then spread evenly over their maps (:func:`map_shares`).
        """
        arenas = list(arena) if isinstance(arena, (list, tuple)) else [arena]
        if not arenas:
            raise ValueError("an evaluation needs at least one map")
        arena, more = arenas[0], tuple((a.map.name, a.map.text) for a in arenas[1:])
        if battles < len(arenas):
            raise ValueError(
                f"battles per evaluation ({battles}) must be at least the number of maps"
                f" ({len(arenas)})"
            )
        scores.get_fitness(fitness)  # fail early on an unknown name
        if engine not in ("fast", "reference"):
            raise ValueError(f"engine must be 'fast' or 'reference', got {engine!r}")
        if battles < 1:
            raise ValueError(f"battles per evaluation must be >= 1, got {battles}")
        return cls(
            set_name,
            fitness,
            arena.map.name,
            arena.map.text,
            tuple(sorted(rules.to_dict().items())),
            int(seed),
            int(battles),
            engine,
            None if context is None else context.to_text(),
            _case_levels(cases),
            more,
        )

    def first_battle(self, generation):
        """Index of the first battle of ``generation``."""
        return generation * self.battles


def _case_levels(cases):
    # False (none), or the name of the case levels; True is "staged"
    if cases is False or cases is None:
        return False
    levels = "staged" if cases is True else str(cases)
    if levels not in scores.CASE_LEVELS:
        known = ", ".join(scores.CASE_LEVELS)
        raise ValueError(f"unknown case levels {cases!r}; known: {known}")
    return levels


@dataclass(frozen=True)
class EvalTask:
    """A chunk of programs to evaluate on one generation's battles."""

    spec: EvalSpec
    generation: int
    programs: tuple  # behaviour lines (str), or tuples of (point, line) genes
    packed: object = None  # or, for programs without contexts, their engine.pack.Pack
    first_battle: int | None = None  # the battles' first index, if not the generation's


@lru_cache(maxsize=8)
def _context(spec):
    rules = Rules.from_dict(dict(spec.rules))
    pset = sets.get_pset(spec.set_name, rules)
    arena = get_arena(parse_map(spec.map_text, name=spec.map_name, source=spec.map_name))
    return rules, pset, arena


@lru_cache(maxsize=8)
def _more_arenas(more_maps):
    return [get_arena(parse_map(text, name=name, source=name)) for name, text in more_maps]


def map_shares(battles, maps):
    """``[(offset, count), ...]``: how ``battles`` battles spread over ``maps`` maps.

    Map ``k`` plays the ``count`` battles from ``offset`` on (contiguous blocks
    of near-equal size, the first maps one more when they do not divide).
    """
    size, extra = divmod(battles, maps)
    out, start = [], 0
    for k in range(maps):
        count = size + (1 if k < extra else 0)
        out.append((start, count))
        start += count
    return out


def _behaviours(individuals, spec, arena, rules):
    """Trees and selectors of individuals (trees, or lists of genes)."""
    if spec.context is None:
        return list(individuals), None
    context = ContextSpec.from_text(spec.context)
    trees = [[gene.tree for gene in ind] for ind in individuals]
    return trees, [context.selector(ind, arena, rules) for ind in individuals]


def tallies_of(individuals, spec, generation, first_battle=None):
    """Play ``spec.battles`` battles of each individual of generation ``generation``.

    ``individuals`` are program trees, or lists of genes when ``spec.context``
    is set; ``first_battle`` overrides the generation's first battle index.
    Returns a list of :class:`soldier_deap.scores.Tally`, one each, in order.
    """
    return [t for t, _ in evaluations_of(individuals, spec, generation, first_battle)]


def evaluations_of(individuals, spec, generation, first_battle=None):
    """Like :func:`tallies_of`, but return ``(tally, cases)`` pairs.

    ``cases`` is ``None`` unless ``spec.cases``; then it is each battle's
    :func:`soldier_deap.scores.case_scores` under the levels ``spec.cases``
    names, ``int8[spec.battles]``.
    """
    if spec.engine == "fast":
        first = spec.first_battle(generation) if first_battle is None else first_battle
        return _fast_evaluations(spec, first, individuals=individuals)
    return [
        (
            scores.Tally.from_outcomes(o, rules),
            scores.case_scores(o, spec.cases) if spec.cases else None,
        )
        for o, rules in _outcomes_of(individuals, spec, generation, first_battle)
    ]


def pack_of(individuals, spec):
    """The individuals lowered and packed for the fast engine (:func:`engine.play.prepare`).

    Only for programs without contexts (``spec.context is None``), whose pack
    does not depend on the map: what a task carries to a worker instead of text.
    """
    from soldier_deap.engine.play import prepare

    if spec.context is not None:
        raise ValueError("contextual individuals are packed per map; send their lines")
    rules, pset, arena = _context(spec)
    return replace(prepare(list(individuals), arena, rules, pset=pset), genes=())


def _fast_evaluations(spec, first, individuals=None, packed=None):
    """``(tally, cases)`` of each individual (or of a :func:`pack_of` pack), fast engine.

    The battles of ``spec`` spread over its maps (:func:`map_shares`); tallies
    add exactly and cases are elementwise, so each map is scored on its own.
    """
    from soldier_deap.engine.play import evaluate_pack, prepare

    rules, pset, _ = _context(spec)
    tallies, cases = None, []
    for a, start, count in _map_blocks(spec, first):
        if packed is None or spec.context is not None:  # contexts' selectors depend on the map
            trees, selectors = _behaviours(individuals, spec, a, rules)
            packed = prepare(trees, a, rules, pset=pset, selectors=selectors)
        part, case = evaluate_pack(packed, a, rules, spec.seed, start, count, cases=spec.cases)
        tallies = part if tallies is None else [x + y for x, y in zip(tallies, part, strict=True)]
        cases.append(case)
    if not spec.cases:
        return [(t, None) for t in tallies]
    case = cases[0] if len(cases) == 1 else np.concatenate(cases, axis=1)
    return [(t, case[i]) for i, t in enumerate(tallies)]


def _map_blocks(spec, first):
    """``[(arena, first battle, count), ...]``: the maps of ``spec`` and their battles."""
    _, _, arena = _context(spec)
    arenas = [arena, *_more_arenas(spec.more_maps)] if spec.more_maps else [arena]
    shares = map_shares(spec.battles, len(arenas))
    return [(a, first + offset, count) for a, (offset, count) in zip(arenas, shares, strict=True)]


def _outcomes_of(individuals, spec, generation, first_battle=None):
    """``(outcomes, rules)`` of each individual on the reference engine, over every map."""
    from soldier_deap.engine.reference import outcomes_reference
    from soldier_deap.records import Outcomes

    rules, pset, _ = _context(spec)
    first = spec.first_battle(generation) if first_battle is None else first_battle
    parts = []
    for arena, start, count in _map_blocks(spec, first):
        trees, selectors = _behaviours(individuals, spec, arena, rules)
        battles = range(start, start + count)
        parts.append([
            outcomes_reference(t, pset, arena, rules, spec.seed, battles, selector)
            for t, selector in zip(trees, selectors or [None] * len(trees), strict=True)
        ])  # fmt: skip
    return [
        (part[0] if len(parts) == 1 else Outcomes.concatenate(part), rules)
        for part in zip(*parts, strict=True)
    ]


def to_task_item(individual):
    """An individual as it travels in a task: a line, or a tuple of (point, line)."""
    if isinstance(individual, list) and individual and isinstance(individual[0], Gene):
        return tuple((None if g.point is None else tuple(g.point), str(g.tree)) for g in individual)
    return str(individual)


def from_task_item(item, pset):
    """The inverse of :func:`to_task_item`: a tree, or a list of genes."""
    if isinstance(item, str):
        return parse_program(item, pset)
    return [Gene(point, parse_program(line, pset)) for point, line in item]


def run_task(task):
    """Evaluate an :class:`EvalTask`; returns a list of ``(fitness values, tally dict, cases)``.

    ``cases`` is ``None``, or each battle's case score as ``bytes`` (one
    ``int8`` a battle) when ``task.spec.cases``. This is the function
    ``toolbox.map`` sends to workers.
    """
    if parallel.scoop_running():
        parallel.worker_init()  # one engine thread per SCOOP process, or they oversubscribe
    values = scores.get_fitness(task.spec.fitness).values
    first = task.first_battle
    if task.packed is not None:  # lowered in the root: nothing to parse
        if first is None:
            first = task.spec.first_battle(task.generation)
        evaluated = _fast_evaluations(task.spec, first, packed=task.packed)
    else:
        rules, pset, _ = _context(task.spec)
        individuals = [from_task_item(item, pset) for item in task.programs]
        evaluated = evaluations_of(individuals, task.spec, task.generation, first)
    return [
        (values(t), t.to_dict(), None if cases is None else cases.tobytes())
        for t, cases in evaluated
    ]


def chunked(items, chunks):
    """Split a list into at most ``chunks`` contiguous pieces of near-equal size."""
    shares = map_shares(len(items), max(1, min(chunks, len(items))))
    return [items[offset : offset + count] for offset, count in shares]


class _PackedTasks(Sequence):
    """The :class:`EvalTask` of each piece of a pack's programs, packed when first asked for.

    ``full`` is the pack of a whole population (with its genes), ``pieces``
    lists of indices into it; a task's pack holds those programs only.
    """

    def __init__(self, full, pieces, spec, generation):
        from soldier_deap import contexts
        from soldier_deap.engine.pack import pack

        self._full, self._pieces, self._pack = full, pieces, pack
        self._spec, self._generation = spec, generation
        self._first = contexts.encode_first(_context(spec)[2])
        self._tasks = [None] * len(pieces)

    def __len__(self):
        return len(self._pieces)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        task = self._tasks[index]
        if task is None:
            genes = [[self._full.genes[int(i)]] for i in self._pieces[index]]
            packed = self._pack(genes, [self._first] * len(genes))
            task = EvalTask(self._spec, self._generation, (), replace(packed, genes=()))
            self._tasks[index] = task
        return task


def evaluate_population(population, spec, generation, map_=map, chunks=1):
    """Evaluate every individual of ``population`` on generation ``generation``'s battles.

    ``map_`` is ``toolbox.map`` (SCOOP's ``futures.map``, a pool's map, or the
    built-in); the population is sent in ``chunks`` pieces. Sets each
    individual's ``fitness.values`` and its ``tally`` attribute (a ``Tally``);
    returns the number of individuals evaluated. Results do not depend on
    ``map_`` or ``chunks``. With ``spec.cases`` each individual also gets a
    ``cases`` attribute (``int8[spec.battles]``, :func:`scores.case_scores`).
    """
    if getattr(map_, "func", map_) is map:  # toolbox.register wraps it in a partial
        # In this process the trees need no trip through their strings.
        values = scores.get_fitness(spec.fitness).values
        evaluated = evaluations_of(population, spec, generation)
        for ind, (tally, cases) in zip(population, evaluated, strict=True):
            ind.fitness.values = values(tally)
            if cases is not None:
                cases.flags.writeable = False  # replaced by the next evaluation, never changed
            ind.tally, ind.cases = tally, cases
        return len(population)
    if spec.engine == "fast" and spec.context is None:
        # Lowered here (cheaply, in one batch) rather than printed here and parsed there;
        # only the programs that play alike once (as in this process: pieces cut from
        # the population would each keep their own copies of the same behaviours), and
        # each piece packed only when it is sent.
        from soldier_deap.engine.pack import distinct
        from soldier_deap.engine.play import prepare

        rules, pset, arena = _context(spec)
        full = prepare(list(population), arena, rules, pset=pset)
        who, inverse = distinct(full)
        pieces = chunked(who.tolist(), chunks)
        tasks = _PackedTasks(full, pieces, spec, generation)
    else:
        inverse = None
        pieces = chunked(list(range(len(population))), chunks)
        lines = [to_task_item(ind) for ind in population]
        tasks = [EvalTask(spec, generation, tuple(lines[i] for i in piece)) for piece in pieces]
    found = {}  # individual (a representative, with inverse) -> its result
    for piece, results in zip(pieces, map_(run_task, tasks), strict=True):
        found.update(zip(piece, results, strict=True))
    for i, ind in enumerate(population):
        values, tally, cases = found[i if inverse is None else int(who[inverse[i]])]
        ind.fitness.values = values
        ind.tally = scores.Tally(**tally)
        ind.cases = None if cases is None else np.frombuffer(cases, np.int8)
    return len(population)


class Evaluator:
    """A DEAP ``toolbox.evaluate``: ``evaluator(individual) -> fitness values``.

    It plays the battles of :attr:`generation`. In your own loop, set it
    before each generation; with DEAP's ``algorithms.eaSimple`` (and the
    other algorithms that evaluate through ``toolbox.map`` once a
    generation), register :meth:`map` as the toolbox's ``map`` and every
    generation meets new battles by itself::

        evaluator = Evaluator(spec)
        toolbox.register("evaluate", evaluator)
        toolbox.register("map", evaluator.map)

    Without either, every generation would play the same battles, and the
    run would learn those battles rather than the game.
    """

    def __init__(self, spec):
        self.spec = spec
        self.generation = 0

    def map(self, func, iterable):
        """A ``toolbox.map`` whose every call is a generation with battles of its own.

        The call plays :attr:`generation`'s battles, then advances it by one.
        When ``func`` is this evaluator, the individuals are played together
        (faster, same values); any other ``func`` is mapped plainly. Returns a
        list. DEAP's algorithms evaluate only individuals without a valid
        fitness, so an unchanged copy keeps the fitness of the battles it
        played before.
        """
        items = list(iterable)
        if func is not self:
            self.generation += 1
            return list(map(func, items))
        values = scores.get_fitness(self.spec.fitness).values
        tallies = tallies_of(items, self.spec, self.generation) if items else []
        self.generation += 1
        out = []
        for ind, t in zip(items, tallies, strict=True):
            ind.tally = t
            out.append(values(t))
        return out

    def __call__(self, individual):
        """Return the fitness values of one individual."""
        (tally,) = tallies_of([individual], self.spec, self.generation)
        individual.tally = tally
        return scores.get_fitness(self.spec.fitness).values(tally)
