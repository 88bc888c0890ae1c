"""A study of soldier quality: named configurations, R seeds each, under one budget.

Each configuration of ``soldier_deap.reproduce.study.CONFIGS`` (or
``--configs NAME ...``) is run once for each seed of ``--seeds`` into
``OUT/CONFIG/seed-S``, as ``experiments/stack_gp.py`` with the
configuration's options and the budget (``--population``, ``--generations``
and/or ``--minutes``); every champion is tested on ``--test-battles``
battles; then ``--report`` (default ``OUT/report.md``) is written from the
run folders with medians, ranges, trapped runs and the comparison with
``--reference``.

It resumes: a run with a complete test is not run again, an unfinished one
continues from its checkpoint. Stop it with Ctrl-C and run the same command
again. Run as ``python experiments/quality.py`` or, each run's evaluation
distributed, ``python -m scoop experiments/quality.py``.
"""

import argparse
import os
import shlex
import sys
import time

from soldier_deap.arena import shipped_maps
from soldier_deap.argtypes import non_negative_int, positive_int, positive_minutes
from soldier_deap.atomic import write_json
from soldier_deap.evolution import parallel
from soldier_deap.evolution.argv import command_line, given_options
from soldier_deap.evolution.checkpoint import CheckpointError
from soldier_deap.evolution.run import run
from soldier_deap.evolution.settings import RunSettings
from soldier_deap.reproduce import study, techniques
from soldier_deap.reproduce.maps import FILE, test_on_maps


def parse_args(argv=None):
    """Parse the study's command line."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--configs", nargs="+", choices=list(study.CONFIGS), metavar="NAME",
                        default=None,
                        help=f"a subset of: {' '.join(study.CONFIGS)} (default: all)")  # fmt: skip
    parser.add_argument("--seeds", nargs="+", type=non_negative_int, default=[101, 102, 103],
                        help="a run per seed and configuration (default 101 102 103)")  # fmt: skip
    parser.add_argument("--population", type=positive_int, default=None,
                        help="per run (default: the configuration's preset)")  # fmt: skip
    parser.add_argument("--generations", type=positive_int, default=100,
                        help="per run (default 100)")  # fmt: skip
    parser.add_argument("--minutes", type=positive_minutes, default=None,
                        help="per run (default: no time limit)")  # fmt: skip
    parser.add_argument("--battles", type=positive_int, default=None,
                        help="per evaluation (default: the configuration's preset)")  # fmt: skip
    parser.add_argument(
        "--set",
        dest="set_name",
        default="stack",
        help="primitive set (default stack, unless a configuration names one)",
    )
    parser.add_argument(
        "--map",
        default="paper",
        help="the training map (default paper, unless a configuration names one)",
    )
    parser.add_argument("--test-battles", type=positive_int, default=400_000,
                        help="battles of each champion's test (default 400000)")  # fmt: skip
    parser.add_argument(
        "--engagement-battles", type=positive_int, default=study.ENGAGEMENT_BATTLES,
        help="test battles replayed (reference engine) to see how a champion's fights begin"
        " (default %(default)s)",
    )  # fmt: skip
    parser.add_argument(
        "--reference", default="paper", help="configuration compared with (default paper)"
    )
    parser.add_argument("--out", default=os.path.join("runs", "quality"),
                        help="the study's run folder (default %(default)s)")  # fmt: skip
    parser.add_argument("--report", default=None, help="the report (default OUT/report.md)")
    parser.add_argument("--report-only", action="store_true", help="write the report only")
    parser.add_argument(
        "--workers", type=positive_int, default=1, help="processes per run (default 1)"
    )
    parser.add_argument("--quiet", action="store_true", help="no line per generation")
    args = parser.parse_args(argv)
    args.configs = args.configs or list(study.CONFIGS)
    # never docs/quality.md, the study's hand-written page
    args.report = args.report or os.path.join(args.out, "report.md")
    return args


def run_settings(name, seed, args, checkpoint):
    """The settings of configuration ``name``'s run with ``seed``, and its command line.

    The command line (``experiments/stack_gp.py``'s options) is what the
    run's ``study.json`` keeps of it.
    """
    folder = study.run_folder(args.out, name, seed)
    fields = dict(set_name=args.set_name, population=args.population,
                  generations=args.generations, seed=seed, map=args.map, out=folder,
                  test_battles=args.test_battles, workers=args.workers,
                  quiet=args.quiet)  # fmt: skip
    # the configuration's options come next, so a configuration may train on its own maps
    options = study.CONFIGS[name][1]
    budget = {"battles": args.battles} if args.battles else {}
    if args.minutes:  # the whole run's budget: a resumed run counts what it has spent
        budget["minutes"] = args.minutes
    if checkpoint:
        budget["resume"] = checkpoint
    settings = RunSettings(**{**fields, **given_options(options), **budget})
    return settings, [*command_line(fields), *options, *command_line(budget)]


def ensure_run(name, seed, args, command):
    """Evolve (or continue) and test one run; return whether it evolved."""
    folder = study.run_folder(args.out, name, seed)
    test = techniques.read_json(os.path.join(folder, "test.json")) or {}
    if test.get("test", {}).get("n") == args.test_battles:
        return False
    os.makedirs(folder, exist_ok=True)
    checkpoint = os.path.join(folder, "checkpoint.json")
    checkpoint = checkpoint if os.path.exists(checkpoint) else None
    settings, argv = run_settings(name, seed, args, checkpoint)
    record_path = os.path.join(folder, "study.json")
    record = techniques.read_json(record_path) or {"config": name, "seed": seed, "sessions": []}
    record["options"] = study.CONFIGS[name][1]
    record["budget"] = {"population": args.population, "generations": args.generations,
                        "minutes": args.minutes, "battles": args.battles}  # fmt: skip
    session = {"start": techniques.now(), "argv": argv, "command": command}
    record["sessions"].append(session)
    write_json(record_path, record)
    print(f"== {name} seed {seed}" + (" (resumed)" if checkpoint else "") + f" -> {folder}",
          flush=True)  # fmt: skip
    started = time.monotonic()
    try:
        result = run(settings)
    finally:
        session.update(end=techniques.now(), wall_seconds=time.monotonic() - started)
        write_json(record_path, record)
    if result.test is None:  # run.py caught a Ctrl-C and saved the checkpoint
        raise KeyboardInterrupt
    return True


def generalize(name, seed, args):
    """Test the run's champion on every shipped map (``generalization.json``); return it.

    Also replays ``--engagement-battles`` of its test battles to see how its
    fights begin (``engagements.json``, :func:`study.write_engagements`).
    """
    folder = study.run_folder(args.out, name, seed)
    if not os.path.exists(os.path.join(folder, "test.json")):
        return techniques.read_json(os.path.join(folder, FILE)) or {}
    tested = test_on_maps(folder, shipped_maps(), args.test_battles, 0)[0]
    study.write_engagements(folder, args.engagement_battles)  # how its fights begin
    return tested


def budget_text(args):
    """The budget of every run, in words."""
    parts = [f"population {args.population or 'of the preset'}",
             f"{args.generations} generations"]  # fmt: skip
    if args.minutes:
        parts.append(f"at most {args.minutes:g} minutes")
    return (
        ", ".join(parts)
        + f"; the {args.set_name} set and map `{args.map}` unless a configuration names"
        " another (`--set typed`, `--map a,b,c` in its options)"
    )


def main(argv=None):
    """Run what is missing, then write the report; return an exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    prefix = ["python", "-m", "scoop"] if parallel.scoop_running() else ["python"]
    shown = [a for a in argv if a != "--report-only"]  # the report says how to make the runs
    command = shlex.join([*prefix, "experiments/quality.py", *shown])
    status = 0
    if not args.report_only:
        try:
            for seed in args.seeds:  # every configuration's first seed first
                for name in args.configs:
                    ensure_run(name, seed, args, command)
                    generalize(name, seed, args)
        except KeyboardInterrupt:
            print("interrupted: run the same command again to continue", file=sys.stderr)
            status = 130
        except (CheckpointError, ValueError) as error:
            print(f"error: {error}", file=sys.stderr)
            status = 2
    found = study.load_study(args.out, args.configs)
    rows = study.study_rows(found, args.reference)
    path = study.write_quality(
        args.report, rows, args.reference, budget_text(args), command,
        test_battles=args.test_battles,
    )  # fmt: skip
    print(f"{path}: {sum(r['runs'] for r in rows)} finished runs")
    return status


if __name__ == "__main__":
    status = main()
    if status:  # a plain exit: SCOOP reports SystemExit(0) as an error
        sys.exit(status)
