"""Seconds per generation of evaluation at population 2,000 x 120 battles, by process setup.

Runs ``benchmarks/generation.py --child`` (no warm-up generations: the
evaluation of random programs) in fresh processes, side by side in one run:
without SCOOP on one numba thread and on all threads, and under
``python -m scoop -n 1`` and ``-n 2`` (each SCOOP process one thread). Prints
the best of the repeats and the speed-up of 2 SCOOP workers over 1, checks
that every setup computed the same fitnesses, and writes
``benchmarks/results/scaling.json`` atomically.

Usage: ``python benchmarks/scaling.py [--population 2000] [--repeats 3]``.
"""

import argparse
import json
import os
import platform
import subprocess
import sys

from soldier_deap.atomic import write_json

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "benchmarks", "generation.py")


def measure(prefix, extra, args):
    cmd = [sys.executable, *prefix, SCRIPT, "--child", "--warm", "0"]
    cmd += ["--population", str(args.population), "--repeats", str(args.repeats), *extra]
    env = dict(os.environ, PYTHONPATH=ROOT)
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    line = [x for x in done.stdout.splitlines() if x.startswith("{")][-1]
    result = json.loads(line)
    result["seconds"] = [g["evaluation"] for g in result["generations"]]
    result["fitness_digest"] = result["population_digest"]
    return result


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument(
        "--population", type=int, default=2000, help="of the generation (default 2000)"
    )
    parser.add_argument(
        "--repeats", type=int, default=3, help="timed generations per setup (default 3)"
    )
    default_out = os.path.join(ROOT, "benchmarks", "results", "scaling.json")
    parser.add_argument(
        "--out",
        default=default_out,
        help="the JSON file to write (default benchmarks/results/scaling.json)",
    )
    args = parser.parse_args()
    setups = {
        "no_scoop_1_thread": ([], ["--threads", "1"]),
        "no_scoop_all_threads": ([], []),
        "scoop_1_worker": (["-m", "scoop", "-n", "1"], []),
        "scoop_2_workers": (["-m", "scoop", "-n", "2"], []),
    }
    results = {}
    for name, (prefix, extra) in setups.items():
        results[name] = measure(prefix, extra, args)
        print(f"{name:22s} best {min(results[name]['seconds']):6.2f} s per generation", flush=True)
    digests = {r["fitness_digest"] for r in results.values()}
    one = min(results["scoop_1_worker"]["seconds"])
    two = min(results["scoop_2_workers"]["seconds"])
    summary = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "population": args.population,
        "battles": 120,
        "setups": results,
        "scoop_speedup_2_over_1": one / two,
        "threads_speedup_all_over_1": min(results["no_scoop_1_thread"]["seconds"])
        / min(results["no_scoop_all_threads"]["seconds"]),
        "same_fitnesses_everywhere": len(digests) == 1,
    }
    print(f"SCOOP 2 workers / 1 worker: {summary['scoop_speedup_2_over_1']:.2f}x")
    print(f"numba all threads / 1 thread: {summary['threads_speedup_all_over_1']:.2f}x")
    print(f"same fitnesses in every setup: {summary['same_fitnesses_everywhere']}")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    write_json(args.out, summary)  # atomic: a temporary file, then a rename


if __name__ == "__main__":
    main()
