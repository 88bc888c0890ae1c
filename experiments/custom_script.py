"""Your own DEAP script with soldier-deap's pieces: a worked example.

Everything here is ordinary DEAP: ``creator`` classes, a ``base.Toolbox``,
``tools.Statistics``, a ``HallOfFame`` and DEAP's own ``algorithms.eaSimple``.
soldier-deap provides the primitive set, the operators that respect the
RETURN root and the ADF rule, and an evaluator that plays battles with the
fast engine. Run it as ``python experiments/custom_script.py``; it prints
DEAP's logbook, then the test rates of the best soldier.
"""

import argparse
import operator
import random

import numpy as np
from deap import algorithms, base, creator, gp, tools

from soldier_deap import scores
from soldier_deap.arena import get_arena
from soldier_deap.engine.play import tally
from soldier_deap.evolution import operators
from soldier_deap.evolution.evaluate import EvalSpec, Evaluator
from soldier_deap.programs import sets
from soldier_deap.rng import TEST_FIRST_BATTLE
from soldier_deap.rules import DEFAULT_RULES


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--population", type=int, default=300, help="individuals (default 300)")
    parser.add_argument("--generations", type=int, default=10, help="generations (default 10)")
    parser.add_argument(
        "--seed", type=int, default=1, help="fixes the run and its test battles (default 1)"
    )
    parser.add_argument(
        "--map", default="paper", help="shipped map name or map file (default paper)"
    )
    args = parser.parse_args(argv)
    random.seed(args.seed)

    # 1. The primitive set: a DEAP PrimitiveSetTyped built by a factory.
    pset = sets.make_stack_set()
    arena = get_arena(args.map)

    # 2. DEAP's creator: a one-value fitness (the paper's point system), maximised.
    if not hasattr(creator, "FitnessPoints"):
        creator.create("FitnessPoints", base.Fitness, weights=(1.0,))
        creator.create("Soldier", gp.PrimitiveTree, fitness=creator.FitnessPoints, tally=None)

    # 3. The toolbox, the DEAP way.
    toolbox = base.Toolbox()
    toolbox.register("expr", sets.gen_program, pset, 2, 6)
    toolbox.register("individual", tools.initIterate, creator.Soldier, toolbox.expr)
    toolbox.register("population", tools.initRepeat, list, toolbox.individual)
    spec = EvalSpec.make("stack", "points", arena, DEFAULT_RULES, args.seed, battles=60)
    evaluator = Evaluator(spec)
    toolbox.register("evaluate", evaluator)  # returns (mean points,)
    # eaSimple evaluates through toolbox.map once a generation: this map gives each
    # generation new battles (the same for all its individuals), so the run learns
    # the game, not one fixed set of battles.
    toolbox.register("map", evaluator.map)
    toolbox.register("select", tools.selTournament, tournsize=2)
    toolbox.register("mate", operators.cxSubtree, pset=pset)
    toolbox.register("expr_mut", gp.genGrow, min_=0, max_=3)
    toolbox.register("mutate", operators.mutSubtree, expr=toolbox.expr_mut, pset=pset)
    for name in ("mate", "mutate"):
        toolbox.decorate(name, gp.staticLimit(key=len, max_value=DEFAULT_RULES.max_nodes))
        height = operator.attrgetter("height")
        toolbox.decorate(name, gp.staticLimit(key=height, max_value=DEFAULT_RULES.max_height))

    # 4. Statistics and a hall of fame, as in DEAP's examples.
    stats = tools.Statistics(lambda ind: ind.fitness.values[0])
    stats.register("avg", np.mean)
    stats.register("max", np.max)
    hof = tools.HallOfFame(5)

    population = toolbox.population(n=args.population)
    population, logbook = algorithms.eaSimple(
        population, toolbox, cxpb=0.8, mutpb=0.15, ngen=args.generations,
        stats=stats, halloffame=hof, verbose=True,
    )  # fmt: skip

    # 5. Test the best on battles it never trained on.
    best = hof[0]
    result = tally(best, arena, DEFAULT_RULES, args.seed, 20_000, pset=pset,
                   first_battle=TEST_FIRST_BATTLE)  # fmt: skip
    print(best)
    print(scores.format_rates(result))
    return logbook, hof


if __name__ == "__main__":
    main()
