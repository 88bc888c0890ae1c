"""Time the evaluation of one generation (population x battles) in this process setup.

Run it plain, or under ``python -m scoop -n K``; it prints one JSON object:
the seconds of each timed generation (after one untimed warm-up generation
that loads numba's cache) and the workers used. ``benchmarks/scaling.py``
runs it several ways and compares.
"""

import argparse
import hashlib
import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from soldier_deap.arena import get_arena  # noqa: E402
from soldier_deap.evolution import parallel  # noqa: E402
from soldier_deap.evolution.algorithms import new_state  # noqa: E402
from soldier_deap.evolution.evaluate import evaluate_population  # noqa: E402
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--population", type=int, default=2000)
    parser.add_argument("--battles", type=int, default=120)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--set", default="stack")
    parser.add_argument("--threads", type=int, default=0, help="numba threads (0: default)")
    args = parser.parse_args()
    if args.threads:
        import numba

        numba.set_num_threads(args.threads)
    toolbox = make_toolbox(GPConfig(set_name=args.set, battles=args.battles), get_arena(), seed=1)
    state = new_state(toolbox, args.population, 1)
    map_, workers, close = parallel.make_map(1)
    chunks = 1 if workers == 1 else 4 * workers
    evaluate_population(state.population, toolbox.spec, 0, map_, chunks)  # warm-up
    seconds = []
    fitness = []
    for generation in range(1, 1 + args.repeats):
        started = time.perf_counter()
        evaluate_population(state.population, toolbox.spec, generation, map_, chunks)
        seconds.append(time.perf_counter() - started)
        fitness.append([list(ind.fitness.values) for ind in state.population[:50]])
    close()
    print(
        json.dumps(
            {
                "workers": workers,
                "scoop": parallel.scoop_running(),
                "threads": args.threads,
                "population": args.population,
                "battles": args.battles,
                "seconds": seconds,
                "fitness_digest": hashlib.sha256(json.dumps(fitness).encode()).hexdigest()[:16],
            }
        )
    )


if __name__ == "__main__":
    main()
