"""Throughput of the two battle engines, written to ``benchmarks/results/throughput.json``.

On a fixed suite (the shipped example behaviours, the example of RULES section
10, two hand-written stack-set searchers, and random stack-set trees grown by
ramped half-and-half, depths 2 to 8, fixed seed) it measures, per suite member
and in total:

- battles per second of the reference engine and of the fast engine on one
  core (numba threads = 1), on the same battles (the fast engine plays more of
  them, from the same first index, and must agree on the common ones), and of
  the fast engine on all cores; the ratio fast / reference;
- a full ``tally`` of the strongest non-random member (400,000 battles, in a
  fresh process): wall time and peak memory (``ru_maxrss`` and tracemalloc);
- one generation-sized evaluation: ``play_many`` of 2,000 programs (the suite,
  then more random stack trees) x 120 battles, translation included;
- the time a second process takes to start playing (numba's on-disk cache).

Usage: ``python benchmarks/throughput.py [--quick] [--out PATH]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import resource
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

RULES_EXAMPLE = (
    "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT, MOVE_FORWARD))),"
    " 0.0, 0.0, 0.0, 0.0)"
)
SEARCHERS = {
    # walks to cells ahead of it on IWannaGo, turning to look, and shoots on sight
    "searcher_iwg": "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT, "
    "IF_IWG_CLOSE(DO_TWO(0, POP_IWG, DO_TWO(0, PUSH_TARGET_POSITION(0, 6), MOVE_TO_IWG)), "
    "IFGTZ(DISTANCE_TO_IWG, MOVE_TO_IWG, DO_TWO(0, PUSH_TARGET_POSITION(2, 8), MOVE_TO_IWG)))))),"
    " 0.0, 0.0, 0.0, 0.0)",
    # looks all round, retreats to a safe cell when hurt, else walks far along its right
    "searcher_safe": "RETURN(IFGTZ(ADD(ADD(TURN_LEFT, TURN_LEFT), ADD(TURN_LEFT, TURN_LEFT)), "
    "IF_I_AM_HURT(IF_WE_SEE_EACH_OTHER(SHOOT, DO_TWO(0, PUSH_SAFE_POSITION, MOVE_TO_IWG)), "
    "SHOOT), IFGTZ(ADD(ADD(TURN_LEFT, TURN_LEFT), ADD(TURN_LEFT, TURN_LEFT)), SHOOT, "
    "IFGTZ(SUBTRACT(DISTANCE_TO_IWG, 1.5), MOVE_TO_IWG, DO_THREE(0, POP_IWG, "
    "PUSH_TARGET_POSITION(2, 19), MOVE_TO_IWG)))), 0.0, 0.0, 0.0, 0.0)",
}

CHILD_TALLY = """
import json, resource, sys, time, tracemalloc
sys.path.insert(0, {root!r})
from soldier_deap.arena import get_arena
from soldier_deap.engine.play import tally
from soldier_deap.programs.parse import parse_program
from soldier_deap.programs.sets import get_pset
arena = get_arena({map!r})
tree = parse_program({line!r}, get_pset({set_name!r}))
tally(tree, arena, battles=1000)  # load the kernel from the cache before timing
rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
t = tally(tree, arena, seed=1, battles={battles})
wall = time.perf_counter() - start
rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
tally(tree, arena, seed=1, battles={battles})
peak = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
print(json.dumps({{"wall_s": wall, "maxrss_before_mib": rss_before / 1024,
    "maxrss_after_mib": rss_after / 1024, "tracemalloc_peak_mib": peak / 2**20,
    "tally": t.to_dict()}}))
"""

CHILD_START = """
import time
start = time.perf_counter()
import json, sys
sys.path.insert(0, {root!r})
from soldier_deap.arena import get_arena
from soldier_deap.engine.play import play
from soldier_deap.programs.parse import parse_program
from soldier_deap.programs.sets import get_pset
imported = time.perf_counter()
arena = get_arena({map!r})
tree = parse_program({line!r}, get_pset("stack"))
outcomes = play(tree, arena, battles=1000)
played = time.perf_counter()
print(json.dumps({{"import_s": imported - start, "first_play_s": played - imported,
    "in_process_s": played - start, "wins": int(outcomes.win.sum())}}))
"""


def load_suite(random_count, seed=2024):
    """The suite: ``[(name, set name, tree)]``, examples first, then the random trees."""
    from soldier_deap.programs import sets
    from soldier_deap.programs.parse import parse_program

    suite, seen = [], set()
    try:
        from soldier_deap.programs.files import example_names, load_behaviour

        for name in example_names():
            behaviour = load_behaviour(name)
            if len(behaviour.trees) == 1:
                suite.append((name, behaviour.set_name, behaviour.tree))
                seen.add(str(behaviour.tree))
    except ImportError:  # no shipped examples yet
        pass
    stack = sets.get_pset("stack")
    for name, line in [("rules_example", RULES_EXAMPLE), *SEARCHERS.items()]:
        tree = parse_program(line, stack)
        if str(tree) not in seen:
            suite.append((name, "stack", tree))
    rng = random.Random(seed)
    for k in range(random_count):
        depth = 2 + k % 7  # ramped: every depth 2..8 in turn, grow or full by DEAP
        tree = sets.gen_program(stack, depth, depth, rng=rng, kind="half_and_half")
        suite.append((f"random_{k:02d}", "stack", tree))
    return suite


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    result = function(*args, **kwargs)
    return result, time.perf_counter() - start


def measure_member(name, set_name, tree, arena, ref_battles, fast_battles):
    from soldier_deap.engine import jit
    from soldier_deap.engine.play import play
    from soldier_deap.engine.reference import play_reference
    from soldier_deap.programs.sets import get_pset
    from soldier_deap.records import Outcomes

    pset = get_pset(set_name)
    records, ref_s = timed(play_reference, tree, pset, arena, seed=0, battles=ref_battles)
    with jit.threads(1):
        one, fast1_s = timed(play, tree, arena, seed=0, battles=fast_battles)
    with jit.threads(None):
        _, fast2_s = timed(play, tree, arena, seed=0, battles=fast_battles)
    differ = Outcomes.from_records(records).equal_battles(one[:ref_battles])
    return {
        "name": name,
        "set": set_name,
        "nodes": len(tree),
        "mean_steps": float(one.steps.mean()),
        "win_rate": float(one.win.mean()),
        "reference_battles": ref_battles,
        "fast_battles": fast_battles,
        "reference_s": ref_s,
        "fast_1core_s": fast1_s,
        "fast_all_cores_s": fast2_s,
        "reference_bps": ref_battles / ref_s,
        "fast_1core_bps": fast_battles / fast1_s,
        "fast_all_cores_bps": fast_battles / fast2_s,
        "ratio_1core": (fast_battles / fast1_s) / (ref_battles / ref_s),
        "disagreements": len(differ),
    }


def strongest(suite, arena, battles):
    from soldier_deap.engine.play import tally
    from soldier_deap.scores import points_fitness

    scored = [
        (points_fitness(tally(tree, arena, seed=7, battles=battles)), name, set_name, tree)
        for name, set_name, tree in suite
        if not name.startswith("random_")
    ]
    return max(scored, key=lambda s: s[0])


def run_child(code):
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    wall = time.perf_counter() - start
    return json.loads(done.stdout.strip().splitlines()[-1]), wall


def generation(suite, arena, programs, battles, seed=7):
    from soldier_deap.engine.play import play_many
    from soldier_deap.programs import sets

    stack = sets.get_pset("stack")
    trees = [tree for _, set_name, tree in suite if set_name != "typed"][:programs]
    rng = random.Random(seed)
    while len(trees) < programs:
        depth = 2 + len(trees) % 7
        trees.append(sets.gen_program(stack, depth, depth, rng=rng, kind="half_and_half"))
    outcomes, wall = timed(play_many, trees, arena, seed=3, battles=battles, pset=stack)
    return {
        "programs": programs,
        "battles_each": battles,
        "mean_nodes": sum(len(t) for t in trees) / len(trees),
        "wall_s": wall,
        "battles_per_s": programs * battles / wall,
        "steps_played": int(sum(int(o.steps.sum()) for o in outcomes)),
    }


def write_json(path, data):
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".throughput-", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as handle:
            json.dump(data, handle, indent=2)
            handle.write("\n")
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a smaller run, under a minute")
    parser.add_argument("--map", default="paper", help="map of every battle (default paper)")
    parser.add_argument(
        "--out",
        default=os.path.join(ROOT, "benchmarks", "results", "throughput.json"),
        help="the JSON file to write (default benchmarks/results/throughput.json)",
    )
    args = parser.parse_args(argv)
    q = args.quick
    sizes = {
        "random_trees": 10 if q else 50,
        "reference_battles": 60 if q else 400,
        "fast_battles": 6000 if q else 40_000,
        "tally_battles": 100_000 if q else 400_000,
        "generation_programs": 500 if q else 2000,
        "generation_battles": 120,
    }
    started = time.perf_counter()
    load_at_start = list(os.getloadavg())
    import numba

    from soldier_deap.arena import get_arena
    from soldier_deap.engine import jit
    from soldier_deap.engine.play import play

    arena = get_arena(args.map)
    suite = load_suite(sizes["random_trees"])
    _, compile_s = timed(play, suite[0][2], arena, battles=10)  # compile or load the cache
    members = []
    for name, set_name, tree in suite:
        row = measure_member(
            name, set_name, tree, arena, sizes["reference_battles"], sizes["fast_battles"]
        )
        members.append(row)
        print(
            f"{name:16s} {row['nodes']:4d} nodes  ref {row['reference_bps']:8.0f}/s  "
            f"fast 1 core {row['fast_1core_bps']:10.0f}/s  all {row['fast_all_cores_bps']:10.0f}/s"
            f"  x{row['ratio_1core']:6.0f}" + ("  DISAGREES" if row["disagreements"] else ""),
            flush=True,
        )
    total = {
        key: sum(r[key] for r in members)
        for key in ("reference_s", "fast_1core_s", "fast_all_cores_s")
    }
    ref_bps = len(members) * sizes["reference_battles"] / total["reference_s"]
    fast1_bps = len(members) * sizes["fast_battles"] / total["fast_1core_s"]
    fast2_bps = len(members) * sizes["fast_battles"] / total["fast_all_cores_s"]
    totals = {
        **total,
        "reference_bps": ref_bps,
        "fast_1core_bps": fast1_bps,
        "fast_all_cores_bps": fast2_bps,
        "ratio_1core": fast1_bps / ref_bps,
        "disagreements": sum(r["disagreements"] for r in members),
    }
    print(
        f"{'total':16s}             ref {ref_bps:8.0f}/s  fast 1 core {fast1_bps:10.0f}/s  "
        f"all {fast2_bps:10.0f}/s  x{totals['ratio_1core']:6.0f}",
        flush=True,
    )

    fitness, best_name, best_set, best_tree = strongest(suite, arena, 20_000 if not q else 5000)
    child, child_wall = run_child(
        CHILD_TALLY.format(
            root=ROOT,
            map=args.map,
            line=str(best_tree),
            set_name=best_set,
            battles=sizes["tally_battles"],
        )
    )
    big_tally = {
        "behaviour": best_name,
        "points_fitness": fitness,
        "battles": sizes["tally_battles"],
        "process_wall_s": child_wall,
        **child,
    }
    print(
        f"tally of {best_name}: {sizes['tally_battles']} battles in {child['wall_s']:.2f} s, "
        f"peak rss {child['maxrss_after_mib']:.0f} MiB, "
        f"traced peak {child['tracemalloc_peak_mib']:.1f} MiB",
        flush=True,
    )

    gen = generation(suite, arena, sizes["generation_programs"], sizes["generation_battles"])
    print(
        f"generation: {gen['programs']} programs x {gen['battles_each']} battles in "
        f"{gen['wall_s']:.2f} s (translation included)",
        flush=True,
    )

    start_child, start_wall = run_child(
        CHILD_START.format(root=ROOT, map=args.map, line=RULES_EXAMPLE)
    )
    second = {"process_wall_s": start_wall, **start_child}
    print(
        f"second process: plays after {start_child['in_process_s']:.2f} s "
        f"(import {start_child['import_s']:.2f} s), {start_wall:.2f} s with interpreter start",
        flush=True,
    )

    result = {
        "quick": q,
        "map": args.map,
        "sizes": sizes,
        "machine": {
            "python": platform.python_version(),
            "numba": numba.__version__,
            "cpus": os.cpu_count(),
            "numba_threads": jit.thread_count(),
            "threading_layer": _threading_layer(),
            "platform": platform.platform(),
            # other work on the machine slows the all-cores figures first
            "load_average_at_start": load_at_start,
            "load_average_at_end": list(os.getloadavg()),
        },
        "first_call_s": compile_s,
        "members": members,
        "total": totals,
        "tally": big_tally,
        "generation": gen,
        "second_process": second,
        "targets": {
            "ratio_1core_at_least_50": totals["ratio_1core"] >= 50,
            "tally_400k_within_10s": big_tally["wall_s"] * 400_000 / sizes["tally_battles"] <= 10,
            "tally_peak_below_1GiB": big_tally["maxrss_after_mib"] < 1024,
            "generation_2000x120_within_15s": gen["wall_s"] * 2000 / gen["programs"] <= 15,
            "second_process_within_2s": second["in_process_s"] < 2,
        },
        "benchmark_wall_s": time.perf_counter() - started,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    write_json(args.out, result)
    print(f"targets: {result['targets']}")
    print(f"wrote {args.out} ({result['benchmark_wall_s']:.0f} s)")
    return result


def _threading_layer():
    try:
        import numba

        return numba.threading_layer()
    except Exception:  # only known once a parallel kernel ran
        return None


if __name__ == "__main__":
    main()
