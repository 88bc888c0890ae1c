"""What checkpoints cost a run: the same seeded run without, paced, and after every generation.

The three setups evolve the same generations (one seed: the same programs,
the same battles), so the difference of their wall times is what writing
checkpoints costs:

- ``none``: ``--checkpoint-every`` larger than the run, so only the final
  checkpoint is written;
- ``paced``: the default, ``--checkpoint-share 0.05`` (:class:`Pacer`: the
  next checkpoint waits until the last one's cost is 5% of the time since);
- ``every``: ``--checkpoint-share 1``, a checkpoint after every generation.

Each setup is ``experiments/stack_gp.py`` in a fresh process (in-process
evaluation, the default preset); its time is the run's own ``elapsed``
(the wall time its generations and checkpoints took, which is also what a
``--minutes`` budget counts). The setups alternate ``--rounds`` times and
the fastest round of each is kept. Prints the seconds, the overhead ratios
and whether every setup ended alike; writes ``benchmarks/results/checkpoints.json``.

Usage: ``python benchmarks/checkpoints.py [--population 500]
[--generations 400] [--rounds 1]``.
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile

from soldier_deap.atomic import write_json

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SETUPS = {
    "none": ["--checkpoint-every", "100000000"],
    "paced": ["--checkpoint-share", "0.05"],
    "every": ["--checkpoint-share", "1"],
}


def _arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=500, help="of the run (default 500)")
    parser.add_argument("--generations", type=int, default=400, help="of the run (default 400)")
    parser.add_argument("--seed", type=int, default=1, help="of the run (default 1)")
    parser.add_argument(
        "--rounds", type=int, default=1, help="alternations of the setups (default 1)"
    )
    parser.add_argument(
        "--out",
        default=os.path.join(ROOT, "benchmarks", "results", "checkpoints.json"),
        help="the JSON file to write (default benchmarks/results/checkpoints.json)",
    )
    return parser.parse_args(argv)


def _run(args, options, folder):
    """One run in a fresh process; return its elapsed seconds and hall of fame."""
    cmd = [sys.executable, os.path.join(ROOT, "experiments", "stack_gp.py")]
    cmd += ["--population", str(args.population), "--generations", str(args.generations)]
    cmd += ["--seed", str(args.seed), "--out", folder, "--test-battles", "0"]
    cmd += ["--validation-battles", "0", *options]
    env = dict(os.environ, PYTHONPATH=ROOT)
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stderr}")
    with open(os.path.join(folder, "checkpoint.json"), encoding="utf-8") as handle:
        checkpoint = json.load(handle)
    return {
        "elapsed": checkpoint["elapsed"],
        "generations": checkpoint["generation"],
        "hall_of_fame": [item["program"] for item in checkpoint["hall_of_fame"]["items"]],
        "checkpoint_bytes": os.path.getsize(os.path.join(folder, "checkpoint.json")),
    }


def main(argv=None):
    """Run the setups side by side, print the table and ratios, write the JSON."""
    args = _arguments(argv)
    measured = {name: [] for name in SETUPS}
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for name, options in SETUPS.items():
                folder = os.path.join(tmp, f"{name}-{r}")
                measured[name].append(_run(args, options, folder))
    best = {name: min(runs, key=lambda m: m["elapsed"]) for name, runs in measured.items()}
    base = best["none"]["elapsed"]
    print(f"population {args.population}, {args.generations} generations, seed {args.seed}")
    for name, m in best.items():
        print(f"{name:6s} {m['elapsed']:8.2f} s   overhead {m['elapsed'] / base - 1:+6.1%}")
    ratios = {f"{name} / none": m["elapsed"] / base for name, m in best.items()}
    same = len({json.dumps(m["hall_of_fame"]) for m in best.values()}) == 1
    print(f"the same hall of fame in every setup: {same}")
    summary = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "load_average_1_5_15_min": {"before": load_before, "after": os.getloadavg()},
        "command": " ".join(["python", "benchmarks/checkpoints.py", *sys.argv[1:]]),
        "population": args.population,
        "generations": args.generations,
        "rounds": args.rounds,
        "elapsed_seconds": {name: m["elapsed"] for name, m in best.items()},
        "ratios": ratios,
        "same_hall_of_fame": same,
        "final_checkpoint_bytes": best["none"]["checkpoint_bytes"],
    }
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    write_json(args.out, summary)  # atomic: a temporary file, then a rename


if __name__ == "__main__":
    main()
