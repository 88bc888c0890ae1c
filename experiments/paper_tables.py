"""The paper's results tables: every technique, R runs each, tested on every map.

Runs plain GP (points, then staged fitness), stack GP, typed GP and the four
contextual GPs (rooms, stages, automatic xy, automatic generic) ``--runs``
times each, with seeds derived from ``--seed``, the technique and the run
(``soldier_deap.reproduce.techniques.SEED_RULE``), each under the same budget. Each run is
one call of ``soldier_deap.evolution.run.run`` with the settings of the
technique's experiment script (``soldier_deap.evolution.techniques.settings_for``),
into ``OUT/TECHNIQUE/run-R``; its champion is
then tested on every other map of ``--maps`` (the training map's test is the
run's own ``test.json``). Then ``docs/results.md`` and its figures are written
from the run folders (``--report-only`` only does that).

``--preset`` picks the search settings of every run (the paper's by default).
Each preset has its own run folder (``runs/paper_tables``, ``runs/paper_tables-strong``)
and page (``docs/results.md``, ``docs/results_strong.md``), and a folder made with one
preset is refused with another, so two presets' runs never mix. ``--also FOLDER``
puts the main table of another folder's runs on the page too: run the paper preset's
report with ``--also runs/paper_tables-strong`` and ``docs/results.md`` shows both.

It resumes: a run whose folder holds a complete test and the tests on every
map is not run again, an unfinished one continues from its checkpoint (with
what is left of its ``--minutes``). Stop it with Ctrl-C and run the same
command again. Run as ``python experiments/paper_tables.py`` or, with each
run's evaluation distributed, ``python -m scoop experiments/paper_tables.py``.

Default budget: 8 techniques x 3 runs = 24 runs of 4 minutes is 96
minutes of evolution; a 400,000-battle test takes a few seconds, and a run
overshoots its minutes by at most one generation (seconds; a contextual
refinement or specialization step, up to about a minute): under two hours.
"""

import argparse
import glob
import os
import platform
import shlex
import subprocess
import sys
import time

from soldier_deap.arena import DEFAULT_MAP, shipped_maps
from soldier_deap.argtypes import non_negative_int, positive_int, positive_minutes
from soldier_deap.atomic import write_json
from soldier_deap.cli import DEFAULT_TEST_BATTLES
from soldier_deap.evolution import parallel
from soldier_deap.evolution.argv import command_line
from soldier_deap.evolution.checkpoint import CheckpointError, read_checkpoint
from soldier_deap.evolution.presets import PRESETS
from soldier_deap.evolution.run import run
from soldier_deap.evolution.techniques import settings_for
from soldier_deap.reproduce import techniques
from soldier_deap.reproduce.maps import test_on_maps
from soldier_deap.reproduce.report import write_report
from soldier_deap.reproduce.techniques import TECHNIQUES, read_json

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_MINUTES = 4.0
TEST_SEED = 0  # the seed of `soldier-deap test` and of every run's own final test
"""The one seed of every champion's tests on the other maps."""


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--runs", type=positive_int, default=3, help="runs per technique (default 3, at most 99)"
    )
    parser.add_argument("--techniques", nargs="+", choices=list(TECHNIQUES), default=None,
                        metavar="NAME",
                        help=f"a subset of: {' '.join(TECHNIQUES)} (default: all)")  # fmt: skip
    default_minutes = f"per run (default {DEFAULT_MINUTES} unless --generations)"
    parser.add_argument("--minutes", type=positive_minutes, default=None, help=default_minutes)
    parser.add_argument("--generations", type=positive_int, default=None,
                        help="per run (default 1000, the scripts' own)")  # fmt: skip
    parser.add_argument("--population", type=positive_int, default=1000,
                        help="per run (default 1000, whatever the --preset)")  # fmt: skip
    parser.add_argument("--battles", type=positive_int, default=120,
                        help="per evaluation (default 120, whatever the --preset)")  # fmt: skip
    parser.add_argument("--preset", default="paper", choices=sorted(PRESETS),
                        help="search settings of every run (the paper's by default)")  # fmt: skip
    parser.add_argument(
        "--seed", type=non_negative_int, default=0, help="base of the seeds (default 0)"
    )
    parser.add_argument(
        "--map", default=DEFAULT_MAP, help=f"the training map (default {DEFAULT_MAP})"
    )
    parser.add_argument("--maps", nargs="+", default=None, help="test maps (default: shipped)")
    parser.add_argument(
        "--test-battles",
        type=positive_int,
        default=DEFAULT_TEST_BATTLES,
        help="battles of a champion's test on each map (default %(default)s)",
    )
    parser.add_argument(
        "--test-seed",
        type=non_negative_int,
        default=TEST_SEED,
        help="seed of those tests (default %(default)s)",
    )
    parser.add_argument("--out", default=None,
                        help="run folder (default runs/paper_tables, or -PRESET after it"
                        " for another preset)")  # fmt: skip
    parser.add_argument("--also", action="append", default=[], metavar="FOLDER",
                        help="another run folder whose main table the page shows too"
                        " (repeatable; default: none)")  # fmt: skip
    parser.add_argument(
        "--docs",
        default=os.path.join(ROOT, "docs"),
        help="report folder (default: the repository's docs)",
    )
    parser.add_argument("--report-only", action="store_true", help="write the report only")
    parser.add_argument(
        "--workers", type=positive_int, default=1, help="processes per run (default 1)"
    )
    parser.add_argument("--quiet", action="store_true", help="no line per generation")
    args = parser.parse_args(argv)
    if args.runs > 99:
        parser.error("--runs: at most 99")
    args.techniques = args.techniques or list(TECHNIQUES)
    args.maps = args.maps or shipped_maps()
    if args.minutes is None and args.generations is None:
        args.minutes = DEFAULT_MINUTES
    args.out = args.out or default_out(args.preset)
    return args


def default_out(preset):
    """The run folder of a preset: ``runs/paper_tables``, or ``runs/paper_tables-PRESET``."""
    name = "paper_tables" if preset == "paper" else f"paper_tables-{preset}"
    return os.path.join("runs", name)


class PresetMismatch(Exception):
    """A run folder holds runs of another preset than the command's."""


def check_presets(args):
    """Refuse a ``--out`` that holds runs made with another ``--preset``.

    Raises:
        PresetMismatch: Naming the first such run folder and both presets.
    """
    for name in args.techniques:
        for folder in sorted(glob.glob(os.path.join(args.out, name, "run-*"))):
            record = read_json(os.path.join(folder, "paper.json"))
            made = None if record is None else techniques.record_preset(record)
            if made is not None and made != args.preset:
                raise PresetMismatch(
                    f"{folder} was made with --preset {made}, not {args.preset}: give"
                    f" another --out (the default for {args.preset} is"
                    f" {default_out(args.preset)})"
                )


def _git(*command):
    try:
        done = subprocess.run(["git", *command], cwd=ROOT, capture_output=True, text=True,
                              timeout=30)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def machine(args):
    """Describe this machine and software for the report."""
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "commit": _git("rev-parse", "HEAD"),
        "dirty": None if status is None else bool(status),
        "scoop_workers": parallel.scoop_workers(),
        "workers": args.workers,
    }


def run_budget(args, checkpoint):
    """Return the budget settings of a run, with ``resume`` if there is a checkpoint."""
    minutes, generations = args.minutes, args.generations
    if checkpoint:
        data = read_checkpoint(checkpoint)
        if minutes and minutes - data["elapsed"] / 60 <= 0:  # its time is spent: test it
            return {"generations": max(1, data["generation"]), "resume": checkpoint}
    # minutes is the whole run's budget: a resumed run counts the time it has spent
    budget = {}
    if minutes:
        budget["minutes"] = minutes
    if generations:
        budget["generations"] = generations
    if checkpoint:
        budget["resume"] = checkpoint
    return budget


def test_done(folder, args):
    """Whether ``folder`` holds a run's complete test of ``--test-battles`` battles."""
    data = read_json(os.path.join(folder, "test.json")) or {}
    return data.get("test", {}).get("n") == args.test_battles


def ensure_run(name, number, args, command):
    """Evolve (or continue) and test run ``number`` of ``name``; return what it did."""
    folder = os.path.join(args.out, name, f"run-{number}")
    paper_path = os.path.join(folder, "paper.json")
    seed = techniques.run_seed(args.seed, name, number)
    budget = {"minutes": args.minutes, "generations": args.generations,
              "population": args.population, "battles": args.battles}  # fmt: skip
    record = read_json(paper_path) or {
        "technique": name, "run": number, "seed": seed, "map": args.map, "budget": budget,
        "script": TECHNIQUES[name].script, "preset": args.preset, "sessions": [],
        "generalization_seconds": 0.0,
    }  # fmt: skip
    evolved = False
    if not test_done(folder, args):
        os.makedirs(folder, exist_ok=True)
        checkpoint = os.path.join(folder, "checkpoint.json")
        checkpoint = checkpoint if os.path.exists(checkpoint) else None
        fields = dict(preset=args.preset, population=args.population, battles=args.battles,
                      seed=seed, map=args.map, out=folder, test_battles=args.test_battles,
                      test_seed=args.test_seed, workers=args.workers, quiet=args.quiet,
                      **run_budget(args, checkpoint))  # fmt: skip
        settings = settings_for(name, **fields)
        # the record keeps the run as the options of the technique's script
        session = {"start": techniques.now(), "argv": command_line(fields), "command": command,
                   "resumed": bool(checkpoint), "machine": machine(args)}  # fmt: skip
        record.update(seed=seed, map=args.map, budget=budget)
        record["sessions"].append(session)
        write_json(paper_path, record)
        print(f"== {name} run {number}, seed {seed}" + (" (resumed)" if checkpoint else "")
              + f" -> {folder}", flush=True)  # fmt: skip
        started = time.monotonic()
        try:
            result = run(settings)
        finally:
            session.update(end=techniques.now(), wall_seconds=time.monotonic() - started)
            write_json(paper_path, record)
        if result.test is None:  # run.py caught a Ctrl-C and saved the checkpoint
            raise KeyboardInterrupt
        evolved = True
    elif record.get("budget") != budget:
        print(f"note: {folder} was made with {record.get('budget')}; kept (delete it to redo it)")
    tested = generalize(folder, record, args)
    write_json(paper_path, record)
    return evolved, tested


def generalize(folder, record, args):
    """Test the run's champion on every map of ``--maps`` but the training map."""

    def shown(name, entry):
        record["test_seed"] = args.test_seed
        spent = record.get("generalization_seconds", 0.0)  # absent in older records
        record["generalization_seconds"] = spent + entry["seconds"]
        result = (f"success {entry['test']['success']['rate']:.1%}" if entry["applicable"]
                  else "not applicable")  # fmt: skip
        print(f"   {record['technique']} run {record['run']} on {name}: {result}", flush=True)

    maps = [m for m in args.maps if m != record["map"]]
    _, tested = test_on_maps(folder, maps, args.test_battles, args.test_seed, shown)
    return bool(tested)


def reproduce(args, command=""):
    """Run what is missing, write the report; return ``dict(evolved, tested, report, status)``."""
    evolved, tested, status = [], [], 0
    try:
        check_presets(args)
    except PresetMismatch as error:  # no run, and no page that would mix two presets
        print(f"error: {error}", file=sys.stderr)
        return {"evolved": evolved, "tested": tested, "report": None, "status": 2}
    if not args.report_only:
        try:
            for number in range(1, args.runs + 1):  # run 1 of every technique first
                for name in args.techniques:
                    did_evolve, did_test = ensure_run(name, number, args, command)
                    evolved += [(name, number)] if did_evolve else []
                    tested += [(name, number)] if did_test else []
        except KeyboardInterrupt:
            print("interrupted: run the same command again to continue", file=sys.stderr)
            status = 130
        except CheckpointError as error:
            print(f"error: {error}", file=sys.stderr)
            status = 2
    report = write_report(args.out, args.docs, args.techniques, args.maps, command,
                          preset=args.preset, also=args.also)  # fmt: skip
    print(f"{report}: {len(evolved)} runs evolved, {len(tested)} champions tested on other maps")
    return {"evolved": evolved, "tested": tested, "report": report, "status": status}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    prefix = ["python", "-m", "scoop"] if parallel.scoop_running() else ["python"]
    command = shlex.join([*prefix, "experiments/paper_tables.py", *argv])
    return reproduce(parse_args(argv), command)["status"]


if __name__ == "__main__":
    status = main()
    if status:  # a plain exit: SCOOP reports SystemExit(0) as an error
        sys.exit(status)
