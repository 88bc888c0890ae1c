"""Seconds of a whole generation of a real run, by phase, in-process and under SCOOP.

A seeded stack-set run (population 2,000 x 120 battles by default) is evolved
for ``--warm`` generations, so the programs are evolved rather than random,
then ``--repeats`` more generations of ``eaSoldier`` are timed, phase by phase:

- ``battles``: the kernel calls (``engine.play.run_pack``);
- ``lowering``: trees to code (``engine.play.prepare``);
- ``variation``: ``algorithms.vary`` (clones, crossover, mutation, repair, limits);
- ``rest``: the rest of the generation (tallies, statistics, hall of fame, log).

Every setup also reports ``evaluation`` (``evaluate_population``, which holds
the battles and the lowering). Under SCOOP the battles run in the workers, so
the root reports no ``battles``; its ``lowering`` is what the root itself
lowered (the tasks carry packed code), and ``rest`` is what is neither
evaluation nor variation. Under SCOOP the root also reports ``waiting``: the
time it sat blocked waiting for the workers' results with nothing of its own
left to play, a core standing idle (part of ``evaluation``).

Three ways to run it:

- ``python benchmarks/generation.py`` (the default): runs the measurement in
  fresh processes side by side, in-process with 2 numba threads and under
  ``python -m scoop -n 2``, alternating the setups ``--rounds`` times so that
  a shared machine's load falls on all of them alike; with ``--baseline DIR``
  (a checkout of older code, e.g. ``git archive``) it measures that code too.
  Prints, per setup, the mean over the timed generations of each one's
  fastest round, phase ratios and code ratios from that one run, checks
  that every setup evolved the same population, and writes
  ``benchmarks/results/generation.json`` atomically.
- ``python benchmarks/generation.py --child [--threads 2]``, or under
  ``python -m scoop -n 2 benchmarks/generation.py --child``: one measurement,
  printed as one JSON line.
- ``--code DIR`` (with ``--child``): import ``soldier_deap`` from ``DIR``.

``--selection lexicase`` measures the strong preset's search (``staged-wins``,
lexicase selection) instead of the paper's tournaments.

Usage: ``python benchmarks/generation.py [--population 2000] [--warm 5]
[--repeats 3] [--rounds 2] [--baseline DIR] [--now DIR]``.
"""

import argparse
import hashlib
import json
import os
import platform
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PHASES = ("battles", "lowering", "variation", "rest")


def _arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=2000, help="of the run (default 2000)")
    parser.add_argument("--battles", type=int, default=120, help="per evaluation (default 120)")
    parser.add_argument(
        "--selection",
        choices=("tournament", "lexicase"),
        default="tournament",
        help="tournament: the paper's staged fitness and tournaments of 2 (issue 11's setting);"
        " lexicase: the strong preset's staged-wins fitness and lexicase selection"
        " (default tournament)",
    )
    parser.add_argument("--warm", type=int, default=5, help="generations before timing (default 5)")
    parser.add_argument("--repeats", type=int, default=3, help="timed generations (default 3)")
    parser.add_argument("--seed", type=int, default=1, help="of the run (default 1)")
    parser.add_argument(
        "--threads", type=int, default=0, help="numba threads (default 0: numba's default)"
    )
    parser.add_argument("--child", action="store_true", help="one measurement, as JSON")
    parser.add_argument(
        "--code",
        default=ROOT,
        help="with --child: the checkout to import soldier_deap from (default: this one)",
    )
    parser.add_argument(
        "--rounds", type=int, default=2, help="alternations of the setups (default 2)"
    )
    parser.add_argument(
        "--baseline", default=None, help="also measure this older checkout (default: none)"
    )
    parser.add_argument(
        "--now", default=ROOT, help="the checkout measured as 'now' (default: this one)"
    )
    parser.add_argument(
        "--scoop-workers", type=int, default=2, help="workers of the SCOOP setups (default 2)"
    )
    parser.add_argument(
        "--out",
        default=os.path.join(ROOT, "benchmarks", "results", "generation.json"),
        help="the JSON file to write (default benchmarks/results/generation.json)",
    )
    return parser.parse_args(argv)


class _Timer:
    """Wraps a module function and adds the seconds spent in it to a total."""

    def __init__(self, module, name):
        self.module, self.name = module, name
        self.function = getattr(module, name)
        self.seconds = 0.0
        setattr(module, name, self)

    def __call__(self, *args, **kwargs):
        started = time.perf_counter()
        try:
            return self.function(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - started


def _scoop_socket():
    # The root blocks on this socket only while it waits for workers' results with
    # nothing of its own left to play: that time is a core standing idle.
    from scoop import _control

    return _control.execQueue.socket


def child(args):
    """Evolve ``args.warm`` generations, then time ``args.repeats``; return a dict."""
    sys.path.insert(0, os.path.abspath(args.code))
    if args.threads:
        import numba

        numba.set_num_threads(args.threads)

    from soldier_deap.arena import get_arena
    from soldier_deap.engine import play
    from soldier_deap.evolution import algorithms, parallel
    from soldier_deap.evolution.toolbox import GPConfig, make_toolbox

    if args.selection == "lexicase":  # the strong preset's search
        config = GPConfig(
            set_name="stack", battles=args.battles, fitness="staged-wins", selection="lexicase"
        )
    else:
        config = GPConfig(set_name="stack", battles=args.battles)
    toolbox = make_toolbox(config, get_arena(), seed=1)
    map_, workers, close = parallel.make_map(1)
    toolbox.register("map", map_)
    if hasattr(parallel, "chunks_for"):
        chunks = parallel.chunks_for(workers)
    else:  # older code (a --baseline) cut a generation in 4 pieces a worker
        chunks = 1 if workers == 1 else 4 * workers
    state = algorithms.new_state(toolbox, args.population, args.seed)
    warm_started = time.perf_counter()
    algorithms.eaSoldier(state, toolbox, args.warm, chunks=chunks)
    warm_seconds = time.perf_counter() - warm_started
    waiting = _Timer(_scoop_socket(), "_poll") if parallel.scoop_running() else None
    timers = {
        "battles": _Timer(play, "run_pack"),
        "lowering": _Timer(play, "prepare"),
        "variation": _Timer(algorithms, "vary"),
        "evaluation": _Timer(algorithms, "evaluate_population"),
    }
    generations = []
    for _ in range(args.repeats):
        for timer in (*timers.values(), *([waiting] if waiting else [])):
            timer.seconds = 0.0
        started = time.perf_counter()
        algorithms.eaSoldier(state, toolbox, state.generation + 1, chunks=chunks)
        whole = time.perf_counter() - started
        phases = {name: timer.seconds for name, timer in timers.items()}
        phases["rest"] = whole - phases["evaluation"] - phases["variation"]
        if workers == 1:  # the rest of the evaluation (tallies) is rest too
            phases["rest"] += phases["evaluation"] - phases["battles"] - phases["lowering"]
        else:  # the battles ran in the workers; "lowering" is what the root lowered
            phases["battles"] = None
        phases["whole"] = whole
        phases["waiting"] = waiting.seconds if waiting else None
        generations.append(phases)
    close()
    digest = hashlib.sha256(
        json.dumps(
            [str(ind) for ind in state.population] + [str(h) for h in state.hall_of_fame]
        ).encode()
    ).hexdigest()[:16]
    return {
        "code": os.path.abspath(args.code),
        "workers": workers,
        "scoop": parallel.scoop_running(),
        "threads": args.threads,
        "population": args.population,
        "battles": args.battles,
        "warm_generations": args.warm,
        "warm_seconds": warm_seconds,
        "generations": generations,
        "mean_size": sum(len(ind) for ind in state.population) / len(state.population),
        "population_digest": digest,
    }


def _run_child(args, code, scoop):
    prefix = ["-m", "scoop", "-n", str(args.scoop_workers)] if scoop else []
    cmd = [sys.executable, *prefix, os.path.abspath(__file__), "--child", "--code", code]
    cmd += ["--population", str(args.population), "--battles", str(args.battles)]
    cmd += ["--selection", args.selection]
    cmd += ["--warm", str(args.warm), "--repeats", str(args.repeats), "--seed", str(args.seed)]
    if not scoop:
        cmd += ["--threads", "2"]
    env = dict(os.environ, PYTHONPATH=os.path.abspath(code))
    # in the code's own folder: SCOOP's workers put their working folder first on the
    # path, so from elsewhere they would import whatever soldier_deap lives there
    done = subprocess.run(
        cmd, capture_output=True, text=True, env=env, check=False, cwd=os.path.abspath(code)
    )
    lines = [x for x in done.stdout.splitlines() if x.startswith("{")]
    if done.returncode != 0 or not lines:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stdout}\n{done.stderr}")
    return json.loads(lines[-1])


def _best(measurements):
    """Per-phase seconds of a timed generation: for each one, its fastest round; then the mean.

    Every round evolves the same generations (the same seed), so round ``r``'s
    generation ``k`` is the same work as any other round's; the fastest of them
    is the one the shared machine disturbed least.
    """
    fastest = [
        min((m["generations"][k] for m in measurements), key=lambda g: g["whole"])
        for k in range(len(measurements[0]["generations"]))
    ]
    mean = {}
    for phase in fastest[0]:
        values = [g[phase] for g in fastest]
        mean[phase] = None if None in values else sum(values) / len(values)
    return mean


def _line(name, phases):
    cells = []
    for phase in (*PHASES, "evaluation", "whole", "waiting"):
        value = phases.get(phase)
        cells.append("     -" if value is None else f"{value:6.3f}")
    return f"{name:28s} " + " ".join(cells)


def compare(args):
    """Run the setups side by side, print the table and ratios, write the JSON."""
    codes = {"now": os.path.abspath(args.now)}
    if args.baseline:
        codes["baseline"] = os.path.abspath(args.baseline)
    setups = {}
    for label, code in codes.items():
        setups[f"{label}_in_process_2_threads"] = (code, False)
        setups[f"{label}_scoop_{args.scoop_workers}_workers"] = (code, True)
    measured = {name: [] for name in setups}
    load_before = os.getloadavg()
    for _ in range(args.rounds):
        for name, (code, scoop) in setups.items():
            measured[name].append(_run_child(args, code, scoop))
    best = {name: _best(runs) for name, runs in measured.items()}
    heads = " ".join(f"{p[:6]:>6s}" for p in (*PHASES, "eval", "whole", "wait"))
    print(f"{'seconds per generation':28s} {heads}")
    for name, phases in best.items():
        print(_line(name, phases))
    ratios = {}
    for name, phases in best.items():
        if phases["battles"] is not None:
            ratios[f"{name}: non-battle share"] = 1.0 - phases["battles"] / phases["whole"]
    for label in codes:
        inproc = best[f"{label}_in_process_2_threads"]["whole"]
        scoop = best[f"{label}_scoop_{args.scoop_workers}_workers"]["whole"]
        ratios[f"{label}: scoop / in-process"] = scoop / inproc
    if args.baseline:
        for kind in ("in_process_2_threads", f"scoop_{args.scoop_workers}_workers"):
            for phase in (*PHASES, "evaluation", "whole", "waiting"):
                old, new = best[f"baseline_{kind}"][phase], best[f"now_{kind}"][phase]
                if old is not None and new:
                    ratios[f"baseline / now, {kind}, {phase}"] = old / new
    for name, value in ratios.items():
        print(f"{name}: {value:.2f}")
    digests = {m["population_digest"] for runs in measured.values() for m in runs}
    print(f"same population and hall of fame in every setup: {len(digests) == 1}")
    summary = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "load_average_1_5_15_min": {"before": load_before, "after": os.getloadavg()},
        "command": " ".join(["python", "benchmarks/generation.py", *sys.argv[1:]]),
        "population": args.population,
        "battles": args.battles,
        "selection": args.selection,
        "warm_generations": args.warm,
        "timed_generations_per_round": args.repeats,
        "rounds": args.rounds,
        "best_generation_seconds": best,
        "ratios": ratios,
        "same_population_everywhere": len(digests) == 1,
        "measurements": measured,
    }
    # imported here, not at the top: a --child imports soldier_deap from --code
    from soldier_deap.atomic import write_json

    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    write_json(args.out, summary)  # atomic: a temporary file, then a rename


def main(argv=None):
    """Entry point: a measurement with ``--child``, else the side-by-side comparison."""
    args = _arguments(argv)
    if args.child:
        print(json.dumps(child(args)), flush=True)
    else:
        compare(args)


if __name__ == "__main__":
    main()
