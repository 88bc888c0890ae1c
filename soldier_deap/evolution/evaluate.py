"""Evaluating programs: battles -> tallies -> DEAP fitness values.

Every individual of a generation meets the same battles (common random
numbers): generation ``g`` of a run seeded ``seed`` plays battle indices
``g * battles .. (g + 1) * battles - 1`` of that seed's streams, so selection
compares like with like and a new generation meets new battles.

Work travels as :class:`EvalTask` objects holding tree *strings*, never
pickled trees or ``creator`` classes, so SCOOP workers and process pools need
nothing but this package; a worker parses the strings (without ``eval``),
plays the battles with the fast engine and returns plain tuples.
"""

from dataclasses import dataclass
from functools import lru_cache

from soldier_deap import scores
from soldier_deap.arena import get_arena, parse_map
from soldier_deap.evolution import parallel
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

    @classmethod
    def make(cls, set_name, fitness, arena, rules, seed, battles, engine="fast"):
        """Build a spec from live objects (an ``Arena`` and a ``Rules``)."""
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
        )

    def first_battle(self, generation):
        """Index of the first battle of ``generation``."""
        return generation * self.battles


@dataclass(frozen=True)
class EvalTask:
    """A chunk of programs to evaluate on one generation's battles."""

    spec: EvalSpec
    generation: int
    programs: tuple  # behaviour lines (str)


@lru_cache(maxsize=8)
def _context(spec):
    rules = Rules.from_dict(dict(spec.rules))
    pset = sets.get_pset(spec.set_name, rules)
    arena = get_arena(parse_map(spec.map_text, name=spec.map_name, source=spec.map_name))
    return rules, pset, arena


def tallies_of(trees, spec, generation):
    """Play ``spec.battles`` battles of each tree of generation ``generation``.

    Returns a list of :class:`soldier_deap.scores.Tally`, one per tree, in order.
    """
    rules, pset, arena = _context(spec)
    first = spec.first_battle(generation)
    if spec.engine == "reference":
        from soldier_deap.engine.reference import play_reference
        from soldier_deap.records import Outcomes

        battles = range(first, first + spec.battles)
        return [
            scores.Tally.from_outcomes(
                Outcomes.from_records(play_reference(t, pset, arena, rules, spec.seed, battles)),
                rules,
            )
            for t in trees
        ]
    from soldier_deap.engine.play import play_many

    outcomes = play_many(
        list(trees),
        arena,
        rules,
        spec.seed,
        spec.battles,
        pset=pset,
        first_battle=first,
    )
    return [scores.Tally.from_outcomes(o, rules) for o in outcomes]


def run_task(task):
    """Evaluate an :class:`EvalTask`; returns a list of ``(fitness values, tally dict)``.

    This is the function ``toolbox.map`` sends to workers.
    """
    if parallel.scoop_running():
        parallel.worker_init()  # one engine thread per SCOOP process, or they oversubscribe
    rules, pset, _ = _context(task.spec)
    trees = [parse_program(line, pset) for line in task.programs]
    values = scores.get_fitness(task.spec.fitness).values
    return [(values(t), t.to_dict()) for t in tallies_of(trees, task.spec, task.generation)]


def chunked(items, chunks):
    """Split a list into at most ``chunks`` contiguous pieces of near-equal size."""
    chunks = max(1, min(chunks, len(items)))
    size, extra = divmod(len(items), chunks)
    out, start = [], 0
    for i in range(chunks):
        stop = start + size + (1 if i < extra else 0)
        out.append(items[start:stop])
        start = stop
    return out


def evaluate_population(population, spec, generation, map_=map, chunks=1):
    """Evaluate every individual of ``population`` on generation ``generation``'s battles.

    ``map_`` is ``toolbox.map`` (SCOOP's ``futures.map``, a pool's map, or the
    built-in); the population is sent in ``chunks`` pieces. Sets each
    individual's ``fitness.values`` and its ``tally`` attribute (a ``Tally``);
    returns the number of individuals evaluated. Results do not depend on
    ``map_`` or ``chunks``.
    """
    if getattr(map_, "func", map_) is map:  # toolbox.register wraps it in a partial
        # In this process the trees need no trip through their strings.
        values = scores.get_fitness(spec.fitness).values
        for ind, tally in zip(population, tallies_of(population, spec, generation), strict=True):
            ind.fitness.values = values(tally)
            ind.tally = tally
        return len(population)
    lines = [str(ind) for ind in population]
    pieces = chunked(list(range(len(lines))), chunks)
    tasks = [EvalTask(spec, generation, tuple(lines[i] for i in piece)) for piece in pieces]
    done = 0
    for piece, results in zip(pieces, map_(run_task, tasks), strict=True):
        for i, (values, tally) in zip(piece, results, strict=True):
            population[i].fitness.values = values
            population[i].tally = scores.Tally(**tally)
            done += 1
    return done


class Evaluator:
    """A DEAP ``toolbox.evaluate``: ``evaluator(individual) -> fitness values``.

    It plays the battles of :attr:`generation` (set it before each
    generation); for whole populations :func:`evaluate_population` is faster.
    """

    def __init__(self, spec):
        self.spec = spec
        self.generation = 0

    def __call__(self, individual):
        """Return the fitness values of one individual."""
        (tally,) = tallies_of([individual], self.spec, self.generation)
        individual.tally = tally
        return scores.get_fitness(self.spec.fitness).values(tally)
