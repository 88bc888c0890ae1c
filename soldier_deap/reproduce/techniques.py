"""The paper's results tables, rebuilt from run folders: ``docs/results.md`` and its plots.

``experiments/paper_tables.py`` evolves each technique of :data:`TECHNIQUES`
several times into ``OUT/TECHNIQUE/run-R/`` (the files of
:func:`soldier_deap.evolution.run.run`, plus ``paper.json``, how the run was
made, and ``generalization.json``, its champion's tests on the other maps).
:func:`load_runs` reads those folders, and only them; :func:`compare` and
the plots work from what it returns, and
:func:`soldier_deap.reproduce.report.write_report` writes the markdown report
with the figures. The statistics are in :mod:`soldier_deap.reproduce.stats`.
"""

import glob
import json
import math
import os
from datetime import datetime, timezone

import numpy as np

from soldier_deap.atomic import save_figure
from soldier_deap.evolution.techniques import TECHNIQUES, Technique  # noqa: F401 - re-exported
from soldier_deap.reproduce import stats

RATES = ("perfect", "success", "found", "killed")
REFERENCE = "stack"
"""The technique every other one is compared with (the paper's baseline of its Results)."""


SEED_RULE = "seed = 10000 * BASE_SEED + 100 * TECHNIQUE_NUMBER + RUN"
"""How each run's seed is derived (TECHNIQUE_NUMBER: 1.. in :data:`TECHNIQUES` order)."""


def run_seed(base, name, run):
    """Return the seed of run ``run`` (1..99) of technique ``name`` (:data:`SEED_RULE`)."""
    if not 1 <= run <= 99:
        raise ValueError(f"run numbers go from 1 to 99, got {run}")
    return 10000 * base + 100 * (list(TECHNIQUES).index(name) + 1) + run


def read_json(path):
    """Return the JSON content of ``path``, or ``None`` if it is missing or unreadable."""
    try:
        with open(path, encoding="utf-8") as handle:
            return json.load(handle)
    except (OSError, ValueError):
        return None


def read_log(folder):
    """Return the entries of ``folder/log.jsonl`` (an empty list if there is none)."""
    try:
        with open(os.path.join(folder, "log.jsonl"), encoding="utf-8") as handle:
            return [json.loads(line) for line in handle if line.strip()]
    except (OSError, ValueError):
        return []


def load_runs(out, names):
    """Return ``(finished, unfinished)``: per technique name, its runs' records and a count.

    A finished run's record is a ``dict`` of ``folder``, ``run`` (its number),
    ``paper`` (``paper.json``), ``test`` (``test.json``), ``general``
    (``generalization.json``, maps -> results) and ``log``.
    """
    finished, unfinished = {}, {}
    for name in names:
        finished[name], unfinished[name] = [], 0
        for folder in glob.glob(os.path.join(out, name, "run-*")):
            test = read_json(os.path.join(folder, "test.json"))
            if not test or "test" not in test:
                unfinished[name] += 1
                continue
            general = read_json(os.path.join(folder, "generalization.json")) or {}
            finished[name].append({
                "folder": folder,
                "run": int(os.path.basename(folder).split("-")[1]),
                "paper": read_json(os.path.join(folder, "paper.json")) or {},
                "test": test,
                "general": general.get("maps", {}),
                "log": read_log(folder),
            })  # fmt: skip
        finished[name].sort(key=lambda r: r["run"])
    return finished, unfinished


def record_preset(record):
    """Return the ``--preset`` a run was made with, from its ``paper.json`` record.

    Records written before the preset was recorded carry it only in their
    sessions' ``argv``; those without either were made with the paper's
    settings, the only ones there were.
    """
    if record.get("preset"):
        return record["preset"]
    for session in record.get("sessions", []):
        argv = session.get("argv", [])
        if "--preset" in argv[:-1]:
            return argv[argv.index("--preset") + 1]
    return "paper"


def success_rates(records):
    """Return the test success rates of ``records`` (one per run)."""
    return [r["test"]["test"]["success"]["rate"] for r in records]


def percent(rate):
    """Format a rate in percent with one decimal (``"--"`` for ``None``)."""
    return "--" if rate is None else f"{100 * rate:.1f}"


def spread(rates):
    """Format ``median (min-max)`` of rates, in percent."""
    if not len(rates):
        return "--"
    return f"{percent(float(np.median(rates)))} ({percent(min(rates))}-{percent(max(rates))})"


def best_run(records):
    """Return the record of the best champion: highest test success, then perfect."""
    return max(records, key=lambda r: (r["test"]["test"]["success"]["rate"],
                                       r["test"]["test"]["perfect"]["rate"]))  # fmt: skip


def compare(finished, reference=REFERENCE):
    """Return one comparison ``dict`` per technique with runs, against ``reference``.

    Each holds ``name``, ``n``, ``m`` (runs), ``u``, ``p``, ``holm`` (Holm's
    adjustment over all comparisons), ``a12`` and ``min_p`` (the smallest
    two-sided p-value runs this many could give).
    """
    ref = success_rates(finished.get(reference, []))
    rows = []
    for name, records in finished.items():
        if name == reference or not records or not ref:
            continue
        ours = success_rates(records)
        u, p = stats.mann_whitney_u(ours, ref)
        exact = len(ours) * len(ref) <= stats.EXACT_LIMIT
        min_p = min(1.0, 2 / math.comb(len(ours) + len(ref), len(ref))) if exact else None
        rows.append(dict(name=name, n=len(ours), m=len(ref), u=u, p=p, exact=exact,
                         a12=stats.vargha_delaney_a12(ours, ref), min_p=min_p))  # fmt: skip
    for row, adjusted in zip(rows, stats.holm([r["p"] for r in rows]), strict=True):
        row["holm"] = adjusted
    return rows


def map_result(record, map_name):
    """Return the test summary of a run's champion on ``map_name`` or a reason it has none."""
    if map_name == record["paper"].get("map"):
        return record["test"]["test"]
    entry = record["general"].get(map_name)
    if entry is None:
        return "not tested"
    return entry["test"] if entry.get("applicable") else entry.get("reason", "not applicable")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_success(finished, path):
    """Box plot of the test success rates per technique, each run a dot, the paper an x."""
    plt = _pyplot()
    names = list(finished)
    fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(names)), 4.5))
    data = [[100 * v for v in success_rates(finished[n])] for n in names]
    ax.boxplot([d or [np.nan] for d in data], widths=0.5)
    for i, (name, values) in enumerate(zip(names, data, strict=True), 1):
        ax.plot([i] * len(values), values, "o", color="tab:blue", alpha=0.7)
        paper = TECHNIQUES[name].paper[1]
        if paper is not None:
            ax.plot([i], [paper], "x", color="tab:red", markersize=10, mew=2)
    ax.set_xticks(range(1, len(names) + 1), names, rotation=30, ha="right")
    ax.set_ylabel("success, % of test battles")
    ax.set_title("test success per run (dots), the paper's best (red x)")
    fig.tight_layout()
    _save(fig, path, plt)


def plot_curves(finished, path):
    """One panel per technique: each run's best individual's success per generation."""
    plt = _pyplot()
    names = list(finished)
    cols = min(4, max(1, len(names)))
    rows = (len(names) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3 * rows), squeeze=False)
    for k, ax in enumerate(axes.ravel()):
        if k >= len(names):
            ax.axis("off")
            continue
        for record in finished[names[k]]:
            log = record["log"]
            ax.plot([e["gen"] for e in log], [100 * e["best"]["success"] for e in log],
                    label=f"run {record['run']}", linewidth=1)  # fmt: skip
        ax.set_title(names[k], fontsize=10)
        ax.set_ylim(0, 100)
        ax.set_xlabel("generation")
        if k % cols == 0:
            ax.set_ylabel("best's success, % (training battles)")
        if finished[names[k]]:
            ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    _save(fig, path, plt)


def _save(fig, path, plt):
    save_figure(fig, path, dpi=100)
    plt.close(fig)


def now():
    """The current UTC time, ISO 8601 to the second."""
    return datetime.now(timezone.utc).replace(microsecond=0).isoformat()
