"""The battle kernel's speed against an older checkout's, side by side in one run.

Issue 12 made the kernel read named tuples instead of positional ones (a split into
small inline helpers was measured at 1.3-3.5x the time and reverted, commit 4d2d8c1);
this benchmark checks that such changes cost nothing. For each checkout (``--now``,
default this one, and ``--baseline DIR``, e.g. a ``git archive`` of an older
commit) a fresh process imports ``soldier_deap`` from that checkout, plays a few
battles to load or compile the kernel, then times ``engine.play.tally`` of the
same behaviours on the same battles, on one numba thread and on all of them.
The checkouts alternate ``--rounds`` times, so that a shared machine's load
falls on both alike; each figure is the fastest round. Prints battles per second
and the ratio now / baseline, checks that both played the same battles (equal
tallies), and writes ``benchmarks/results/kernel.json`` atomically.

Usage: ``python benchmarks/kernel.py --baseline DIR [--battles 200000] [--rounds 3]``.
"""

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BEHAVIOURS = ("champion_stack", "scout", "typed_scout")


def _arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="the older checkout")
    parser.add_argument(
        "--now", default=ROOT, help="the checkout measured as 'now' (default: this one)"
    )
    parser.add_argument(
        "--battles", type=int, default=200_000, help="per behaviour (default 200000)"
    )
    parser.add_argument(
        "--rounds", type=int, default=3, help="alternations of the checkouts (default 3)"
    )
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)  # internal
    parser.add_argument(
        "--out",
        default=os.path.join(ROOT, "benchmarks", "results", "kernel.json"),
        help="the JSON file to write (default benchmarks/results/kernel.json)",
    )
    return parser.parse_args(argv)


def child(args):
    """Time the behaviours' tallies with the checkout ``args.child``; return a dict."""
    sys.path.insert(0, os.path.abspath(args.child))
    import numba

    from soldier_deap.arena import get_arena
    from soldier_deap.engine.play import tally
    from soldier_deap.programs.files import load_behaviour

    arena, threads = get_arena("paper"), numba.get_num_threads()
    result = {"code": os.path.abspath(args.child)}
    for name in BEHAVIOURS:
        # the files of this script's checkout, so that both checkouts play the same programs
        behaviour = load_behaviour(os.path.join(ROOT, "soldier_deap", "examples", f"{name}.txt"))
        trees, selector = behaviour.for_arena(arena)
        pset = behaviour.pset()
        tally(trees, arena, battles=200, pset=pset, selector=selector)  # load the kernel
        for count in (1, threads):
            numba.set_num_threads(count)
            started = time.perf_counter()
            t = tally(trees, arena, battles=args.battles, pset=pset, selector=selector)
            seconds = time.perf_counter() - started
            result[f"{name} threads={count}"] = {"seconds": seconds, "tally": t.to_dict()}
        numba.set_num_threads(threads)
    return result


def main(argv=None):
    """Alternate the two checkouts, print the ratios, write the JSON; return 0."""
    args = _arguments(argv)
    if args.child:
        print(json.dumps(child(args)))
        return 0
    best = {}
    for _ in range(args.rounds):
        for label, code in (("now", args.now), ("baseline", args.baseline)):
            command = [sys.executable, os.path.abspath(__file__), "--baseline", args.baseline,
                       "--battles", str(args.battles), "--child", code]  # fmt: skip
            done = subprocess.run(command, capture_output=True, text=True, check=True)
            measured = json.loads(done.stdout.strip().splitlines()[-1])
            for key, value in measured.items():
                if key == "code":
                    continue
                kept = best.setdefault(label, {}).get(key)
                if kept is None or value["seconds"] < kept["seconds"]:
                    best[label][key] = value
    rows = {}
    print(f"{'behaviour, threads':<32} {'now b/s':>12} {'baseline b/s':>14} {'now/baseline':>13}")
    for key in best["now"]:
        now, old = best["now"][key], best["baseline"][key]
        if now["tally"] != old["tally"]:
            raise SystemExit(f"{key}: the checkouts played different battles")
        ratio = old["seconds"] / now["seconds"]
        rows[key] = {
            "now_battles_per_second": args.battles / now["seconds"],
            "baseline_battles_per_second": args.battles / old["seconds"],
            "speed_ratio_now_over_baseline": ratio,
        }
        print(f"{key:<32} {args.battles / now['seconds']:>12,.0f}"
              f" {args.battles / old['seconds']:>14,.0f} {ratio:>13.3f}")  # fmt: skip
    sys.path.insert(0, ROOT)
    from soldier_deap.atomic import write_json

    write_json(args.out, {
        "what": "battle kernel speed, this checkout against a baseline, fastest of the rounds",
        "battles": args.battles, "rounds": args.rounds,
        "now": os.path.abspath(args.now), "baseline": os.path.abspath(args.baseline),
        "results": rows,
    })  # fmt: skip
    print(f"written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
