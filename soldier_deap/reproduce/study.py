"""Studies of soldier quality: named configurations, R seeds each, one budget.

``experiments/quality.py`` runs each configuration of :data:`CONFIGS` (a set
of run options on top of the experiment script's, e.g. ``--preset paper`` or
``--selection lexicase``) once per seed into ``OUT/CONFIG/seed-S/`` (the
files of :func:`soldier_deap.evolution.run.run`, plus ``study.json``: how the
run was made). :func:`load_study` reads those folders; :func:`study_rows`
and :func:`write_quality` turn them into the rows of ``docs/quality.md``:
medians and ranges of the champions' four test rates, the *trapped* runs
(champion success below :data:`TRAPPED_BELOW`), and the comparison of each
configuration's success with a reference configuration by the statistics of
:mod:`soldier_deap.reproduce.stats` (Mann-Whitney U, Vargha-Delaney A12,
Holm's correction).
"""

import glob
import os
from datetime import datetime, timezone

import numpy as np

from soldier_deap.atomic import write_json, write_text
from soldier_deap.reproduce import techniques
from soldier_deap.reproduce.techniques import RATES, read_json, read_log
from soldier_deap.rules import DEFAULT_RULES

TRAPPED_BELOW = 0.20
"""A run whose champion wins less than this share of its test battles is *trapped*."""


def _wins(*options):
    # the paper's settings with the staged-wins fitness, then ``options``
    return ["--preset", "paper", "--fitness", "staged-wins", *options]


def _strong(*options):
    # the default preset's settings with ``options``
    return ["--preset", "strong", *options]


_OWN_FLOOR = str(DEFAULT_RULES.hit_floor)
# the typed set's default settings since session 8 (presets.SET_PRESETS), spelt out so the
# configuration keeps its meaning if the preset changes again
_APPROACH_RANGE = ("--cases", "approach", "--curriculum", "300", "--curriculum-floor", "0")


# the strong preset's own settings, for a set whose preset walks up (SET_PRESETS)
_NO_WALK_UP = ("--cases", "staged", "--curriculum", "0", "--curriculum-floor", _OWN_FLOOR)


def _strong_typed(*options):
    # the typed set under the `strong` preset as it was before it took the typed set's own
    # settings (session 8): the staged case levels and no curriculum, then ``options``
    return _strong("--set", "typed", *_NO_WALK_UP, *options)


def _walker_configs(set_name, what):
    # a set with SNEAK_UP under the strong preset's own settings, and with the walk-up ones
    return {
        f"strong-{set_name}": (
            f"the `strong` preset's own settings with the `{set_name}` set {what}",
            _strong("--set", set_name, *_NO_WALK_UP),
        ),
        f"strong-{set_name}-approach-range": (
            f"the `{set_name}` set with the typed sets' walk-up settings (the `approach`"
            " cases, the range curriculum)",
            _strong("--set", set_name, *_APPROACH_RANGE),
        ),
    }


CONFIGS = {
    "paper": ("the paper's settings: staged fitness, tournaments of 2", ["--preset", "paper"]),
    "wins": ("staged-wins fitness (find, then win), tournaments of 2", _wins()),
    "wins-lexicase": (
        "staged-wins fitness, lexicase selection over the generation's battles",
        _wins("--selection", "lexicase"),
    ),
    "wins-retest": (
        "staged-wins fitness, the 10 best of each generation retested on 1,000 battles",
        _wins("--retest", "1000"),
    ),
    "wins-islands": (
        "staged-wins fitness, 4 islands, ring migration every 10 generations",
        _wins("--islands", "4"),
    ),
    "wins-double": (
        "staged-wins fitness, double tournament (fitness 2, then size 1.4): bloat control",
        _wins("--selection", "double"),
    ),
    "wins-t4": ("staged-wins fitness, tournaments of 4", _wins("--tournament", "4")),
    "paper-retest": (
        "the paper's settings, the 10 best of each generation retested on 1,000 battles",
        ["--preset", "paper", "--retest", "1000"],
    ),
    "paper-lexicase": (
        "the paper's fitness for the hall of fame, lexicase selection of parents",
        ["--preset", "paper", "--selection", "lexicase"],
    ),
    "wins-lexicase-retest": (
        "staged-wins fitness, lexicase selection, the 10 best retested on 1,000 battles",
        _wins("--selection", "lexicase", "--retest", "1000"),
    ),
    "wins-lexicase-islands": (
        "staged-wins fitness, lexicase selection within 4 islands",
        _wins("--selection", "lexicase", "--islands", "4"),
    ),
    "strong": (
        "the `strong` preset with the paper's stack set (stack GP's default until session 20)",
        _strong(),
    ),
    "strong-small": (
        "the `strong` preset, lexicase picking the smallest of the individuals tied on every"
        " battle (bloat control)",
        _strong("--lexicase-ties", "smallest"),
    ),
    "strong-survive": (
        "the `strong` preset, lexicase's case scores ranking a draw above a loss",
        _strong("--cases", "survive"),
    ),
    "strong-close": (
        "the `strong` preset, lexicase's case scores ranking a draw above a loss and, between"
        " battles of one outcome, a closer free first shot higher",
        _strong("--cases", "close"),
    ),
    "strong-typed-close": (
        "the `strong` preset with the strongly typed set and the `close` case scores",
        _strong_typed("--cases", "close"),
    ),
    "strong-approach": (
        "the `strong` preset, lexicase's cases of a battle its outcome (a draw above a loss)"
        " and, as a case of its own, how close a free first shot came",
        _strong("--cases", "approach"),
    ),
    "strong-typed-approach": (
        "the `strong` preset with the strongly typed set and the `approach` cases",
        _strong_typed("--cases", "approach"),
    ),
    "strong-typed-approach-mixed": (
        "the `strong` preset with the strongly typed set, the `approach` cases and mixed"
        " mutation (a guard can be wrapped round an action in one step)",
        _strong_typed("--cases", "approach", "--mutation", "mixed"),
    ),
    "strong-curriculum": (
        "the `strong` preset, its first 300 generations trained on rules whose hit probability"
        " falls three times as fast with distance (0.12 a cell), eased linearly to the rules'"
        " own",
        _strong("--curriculum", "300"),
    ),
    "strong-typed-curriculum": (
        "the `strong` preset with the strongly typed set and the curriculum of 300 generations",
        _strong_typed("--curriculum", "300"),
    ),
    "strong-range": (
        "the `strong` preset, its first 300 generations trained on rules under which a shot"
        " from afar never hits (floor 0, 0.12 a cell: nothing beyond 7 cells), eased linearly"
        " to the rules' own",
        _strong("--curriculum", "300", "--curriculum-floor", "0"),
    ),
    "strong-typed-range": (
        "the `strong` preset with the strongly typed set and the range curriculum",
        _strong_typed("--curriculum", "300", "--curriculum-floor", "0"),
    ),
    "strong-approach-range": (
        "the `strong` preset, the `approach` cases and the range curriculum",
        _strong(*_APPROACH_RANGE),
    ),
    "strong-typed-approach-range": (
        "the `strong` preset with the strongly typed set, the `approach` cases and the range"
        " curriculum",
        _strong("--set", "typed", *_APPROACH_RANGE),
    ),
    "strong-sneak-approach-range": (
        "the typed set's defaults with the `typed-sneak` set (the typed set and SNEAK_UP, a"
        " step towards the enemy out of its sight)",
        _strong("--set", "typed-sneak", *_APPROACH_RANGE),
    ),
    "strong-sneak-islands": (
        "the `typed-sneak` set's defaults bred in 4 islands (lexicase within each deme of 250,"
        " each deme's best copied to the next every 10 generations)",
        _strong("--set", "typed-sneak", *_APPROACH_RANGE, "--islands", "4"),
    ),
    "strong-stealth-approach-range": (
        "the typed set's defaults with the `typed-stealth` set (`typed-sneak` and"
        " I_CAN_SNEAK_UP: whether SNEAK_UP's step begins a path the enemy does not see)",
        _strong("--set", "typed-stealth", *_APPROACH_RANGE),
    ),
    **_walker_configs(
        "stack-sneak", "(the stack set and SNEAK_UP: the stack set's walk-up in one node)"
    ),
    **_walker_configs(
        "stack-stalk",
        "(`stack-sneak` and DISTANCE_TO_ENEMY: a walk-up that can tell when to stop and shoot)",
    ),
    **_walker_configs(
        "stack-stealth",
        "(`stack-stalk` and IF_I_CAN_SNEAK_UP: whether SNEAK_UP's step begins a path the enemy"
        " does not see)",
    ),
    "strong-polish": (
        "the `strong` preset, the best program polished every 100 generations (every guard"
        " edit of its actions raced on common battles, the winner kept)",
        _strong("--polish", "100"),
    ),
    "strong-typed-polish": (
        "the `strong` preset with the strongly typed set, polished every 100 generations",
        _strong_typed("--polish", "100"),
    ),
    "strong-small-survive": (
        "the `strong` preset with both: the smallest of full ties, a draw above a loss",
        _strong("--lexicase-ties", "smallest", "--cases", "survive"),
    ),
    "strong-2000": (
        "the `strong` preset with the paper's population of 2,000",
        _strong("--population", "2000"),
    ),
    "strong-typed": (
        "the `strong` preset with the strongly typed set (its ENEMY_POSITION, DISTANCE_TO and"
        " MOVE_TO make walking up to the enemy before the first shot a small subtree)",
        _strong_typed(),
    ),
    "strong-typed-survive": (
        "the `strong` preset with the strongly typed set and a draw above a loss",
        _strong_typed("--cases", "survive"),
    ),
    "strong-mixed": (
        "the `strong` preset with mixed mutation (a subtree replaced, a new condition wrapped"
        " round a subtree, or a node taken away)",
        _strong("--mutation", "mixed"),
    ),
    "strong-typed-mixed": (
        "the `strong` preset with the strongly typed set and mixed mutation",
        _strong_typed("--mutation", "mixed"),
    ),
    "strong-40": (
        "the `strong` preset with 40 battles a generation (down-sampled lexicase: a third of"
        " the battles, more generations)",
        _strong("--battles", "40"),
    ),
    "strong-typed-40": (
        "the `strong` preset with the strongly typed set and 40 battles a generation"
        " (down-sampled lexicase: a third of the battles, more generations)",
        _strong_typed("--battles", "40"),
    ),
    **{
        f"cgp-{name}": (
            f"the `strong` preset, contextual GP with {what}",
            _strong("--context", context, *(["--evolve-contexts"] if evolve else [])),
        )
        for name, what, context, evolve in (
            ("rooms", "the rooms as contexts", "rooms", False),
            ("stages", "the stages of a fight as contexts", "stages", False),
            ("auto-xy", "evolved xy contexts (specialization from mutants)", "nearest xy", True),
            (
                "auto-generic",
                "evolved generic contexts (specialization from mutants)",
                "nearest generic",
                True,
            ),
        )
    },
    "strong-typed-approach-range-3maps": (
        "the `strong` preset with the strongly typed set, the `approach` cases and the range"
        " curriculum, trained on `paper`, `bunker` and `corridors` (tested on `paper`)",
        _strong("--set", "typed", *_APPROACH_RANGE, "--map", "paper,bunker,corridors"),
    ),
    "strong-sneak-approach-range-3maps": (
        "the main job's defaults (`typed-sneak`, the `approach` cases, the range curriculum)"
        " trained on `paper`, `bunker` and `corridors` (tested on `paper`)",
        _strong("--set", "typed-sneak", *_APPROACH_RANGE, "--map", "paper,bunker,corridors"),
    ),
    "strong-3maps": (
        "the `strong` preset trained on `paper`, `bunker` and `corridors` (tested on `paper`)",
        _strong("--map", "paper,bunker,corridors"),
    ),
}
"""Configuration name -> ``(description, run options)``."""


ENGAGEMENTS_FILE = "engagements.json"
"""How a run's champion's fights begin (:func:`write_engagements`), in its folder."""

ENGAGEMENT_BATTLES = 1000
"""Test battles replayed by the reference engine for a champion's engagements."""


def write_engagements(folder, battles=ENGAGEMENT_BATTLES, seed=0):
    """Write ``folder/engagements.json`` for ``folder/best.txt`` unless it is there; return it.

    The file holds :func:`soldier_deap.review.engagements.engagements` of
    ``battles`` test battles (test seed ``seed``) on the ``paper`` map, each
    opening's distances summed up as their count and mean.
    """
    path = os.path.join(folder, ENGAGEMENTS_FILE)
    done = read_json(path)
    if done and done.get("battles") == battles and done.get("seed") == seed:
        return done
    from soldier_deap.arena import get_arena
    from soldier_deap.programs.files import load_behaviour
    from soldier_deap.review.engagements import engagements

    summary = engagements(load_behaviour(os.path.join(folder, "best.txt")), get_arena(),
                          seed, battles)  # fmt: skip
    openings = {}
    for name, row in summary.items():
        distances = row.pop("distances")
        row["mean_distance"] = sum(distances) / len(distances) if distances else None
        openings[name] = row
    data = {"battles": battles, "seed": seed, "map": "paper", "openings": openings}
    write_json(path, data)
    return data


def run_folder(out, name, seed):
    """The folder of configuration ``name``'s run with ``seed``."""
    return os.path.join(out, name, f"seed-{seed}")


def load_study(out, names):
    """Return ``{name: [record, ...]}``: the finished runs of each configuration.

    A record is a ``dict`` of ``folder``, ``seed``, ``study`` (``study.json``),
    ``test`` (``test.json``) and ``log`` (the generations' log entries), like
    the records of :func:`soldier_deap.reproduce.techniques.load_runs`.
    """
    found = {}
    for name in names:
        found[name] = []
        for folder in sorted(glob.glob(os.path.join(out, name, "seed-*"))):
            test = read_json(os.path.join(folder, "test.json"))
            study = read_json(os.path.join(folder, "study.json"))
            if not test or "test" not in test or not study:
                continue
            general = read_json(os.path.join(folder, "generalization.json")) or {}
            found[name].append(
                dict(folder=folder, seed=study["seed"], study=study, test=test,
                     log=read_log(folder), maps=general.get("maps", {}),
                     engagements=read_json(os.path.join(folder, ENGAGEMENTS_FILE)))
            )  # fmt: skip
        found[name].sort(key=lambda r: r["seed"])
    return found


def _rate(record, rate):
    return record["test"]["test"][rate]["rate"]


def study_rows(found, reference):
    """Return one row ``dict`` per configuration with runs: medians, ranges, trapped, tests.

    Keys: ``name``, ``runs``, ``seeds``, for each rate of
    :data:`~soldier_deap.reproduce.techniques.RATES` its values, ``trapped``
    (runs below :data:`TRAPPED_BELOW` success), ``generations`` (median) and,
    but for ``reference``, the comparison of success with it (``u``, ``p``,
    ``holm``, ``a12``, ``min_p`` as in :func:`techniques.compare`).
    """
    rows = []
    for name, records in found.items():
        if not records:
            continue
        row = dict(name=name, runs=len(records), seeds=[r["seed"] for r in records])
        for rate in RATES:
            row[rate] = [_rate(r, rate) for r in records]
        row["trapped"] = sum(s < TRAPPED_BELOW for s in row["success"])
        row["maps"] = {}
        for record in records:
            for map_name, entry in record.get("maps", {}).items():
                if entry.get("applicable"):
                    rate = entry["test"]["success"]["rate"]
                    row["maps"].setdefault(map_name, []).append(rate)
        row["generations"] = float(np.median([r["test"].get("generations", 0) for r in records]))
        met = [r["engagements"] for r in records if r["engagements"]]
        first = [e["openings"]["good first"] for e in met]
        row["engagement_battles"] = sorted({e["battles"] for e in met})
        row["unseen_share"] = [o["battles"] / e["battles"] for o, e in zip(first, met, strict=True)]
        row["unseen_distance"] = [o["mean_distance"] for o in first if o["battles"]]
        row["unseen_success"] = [o["win"] / o["battles"] for o in first if o["battles"]]
        rows.append(row)
    comparisons = {c["name"]: c for c in techniques.compare(found, reference)}
    for row in rows:
        row.update(comparisons.get(row["name"], {}))
    return rows


def _p(value):
    return "--" if value is None else f"{value:.2g}"


def markdown(rows, reference, budget, command, notes="", test_battles=400_000):
    """The text of ``docs/quality.md`` from :func:`study_rows` (``test_battles`` a champion)."""
    lines = [
        "# Soldier quality: what the search needs",
        "",
        f"*Written by `experiments/quality.py` on {datetime.now(timezone.utc).isoformat()}"
        " from its run folders. `--report-only` writes it again.*",
        "",
        f"Budget of every run: {budget}. Each run's champion (its `best.txt`) is tested on"
        f" {test_battles:,} battles of the first map it trained on (`paper` unless the budget names"
        " another), battles that no run trains on. Rates: percent of the"
        " test battles, median (min-max) over the runs. *Trapped*: champion success below"
        f" {TRAPPED_BELOW:.0%}. Against `{reference}`: the two-sided Mann-Whitney U test of"
        " the runs' success, Holm's correction over the table, Vargha-Delaney A12 (the chance"
        " that a run of the row beats one of the reference).",
        "",
        "| configuration | what it is | runs | success | perfect | found | killed | trapped"
        " | generations | p (Holm) | A12 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        description = CONFIGS.get(row["name"], ("",))[0]
        versus = (
            "reference" if row["name"] == reference
            else f"{_p(row.get('p'))} ({_p(row.get('holm'))})"
        )  # fmt: skip
        a12 = "--" if row.get("a12") is None else f"{row['a12']:.2f}"
        lines.append(
            f"| `{row['name']}` | {description} | {row['runs']} | "
            + " | ".join(
                techniques.spread(row[r]) for r in ("success", "perfect", "found", "killed")
            )  # fmt: skip
            + f" | {row['trapped']} | {row['generations']:.0f} | {versus} | {a12} |"
        )
    maps = sorted({m for row in rows for m in row.get("maps", {})})
    if maps:
        lines += [
            "",
            "Success of the same champions on every shipped map (median (min-max); the"
            " champions of runs trained on one map meet the others for the first time):",
            "",
            "| configuration | " + " | ".join(f"`{m}`" for m in maps) + " |",
            "|---|" + "---|" * len(maps),
        ]
        for row in rows:
            cells = [techniques.spread(row["maps"].get(m, [])) for m in maps]
            lines.append(f"| `{row['name']}` | " + " | ".join(cells) + " |")
    replayed = sorted({b for row in rows for b in row.get("engagement_battles", [])})
    if replayed:
        lines += [
            "",
            "How the champions' fights begin (`soldier-deap show BEST --engagements"
            f" {'/'.join(map(str, replayed))}`, test seed 0, `paper`): the share of battles"
            " whose first aimed shot was the good soldier's while the enemy did not see it,"
            " that shot's mean distance in cells, and the success of those battles (median"
            " (min-max)):",
            "",
            "| configuration | unseen first shot | its distance | success after it |",
            "|---|---|---|---|",
        ]
        for row in rows:
            distance = row["unseen_distance"]
            distance = (
                f"{np.median(distance):.1f} ({min(distance):.1f}-{max(distance):.1f})"
                if distance else "--"
            )  # fmt: skip
            lines.append(
                f"| `{row['name']}` | {techniques.spread(row['unseen_share'])} | {distance} |"
                f" {techniques.spread(row['unseen_success'])} |"
            )
    lines += ["", f"Reproduce: `{command}`", ""]
    if notes:
        lines += [notes, ""]
    return "\n".join(lines)


def write_quality(path, rows, reference, budget, command, notes="", test_battles=400_000):
    """Write :func:`markdown` to ``path`` (atomically); return ``path``."""
    write_text(path, markdown(rows, reference, budget, command, notes, test_battles))
    return path
