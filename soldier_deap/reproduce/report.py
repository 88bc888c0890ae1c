"""The markdown page of the paper's tables (``docs/results.md``), from run folders.

:func:`write_report` is what ``experiments/paper_tables.py`` calls after its
runs (and alone with ``--report-only``); the data and figures come from
:mod:`soldier_deap.reproduce.techniques`.
"""

import os

import numpy as np

from soldier_deap.atomic import write_text
from soldier_deap.reproduce import stats, techniques
from soldier_deap.reproduce.techniques import RATES, REFERENCE, TECHNIQUES, percent, spread


def page_names(preset):
    """Return the file names ``(page, success figure, curves figure)`` of a preset's report.

    The paper preset's are ``results.md``, ``results_success.png`` and
    ``results_curves.png``; another preset's carry its name (``results_strong.md``).
    """
    stem = "results" if preset == "paper" else f"results_{preset}"
    return f"{stem}.md", f"{stem}_success.png", f"{stem}_curves.png"


def write_report(out, docs, names, maps, command="", preset="paper", also=()):
    """Write a preset's page and its two figures (:func:`page_names`) into ``docs``.

    Args:
        out: The folder of the runs (``OUT/TECHNIQUE/run-R``), all of ``preset``.
        docs: The folder to write into (created if needed).
        names: The technique names to report, in order.
        maps: The maps of the generalization table.
        command: The command that made the report, quoted on the page.
        preset: The ``--preset`` of the runs: it names the page.
        also: Other run folders (of other presets, say) whose main tables the
            page shows after its own, each with the presets its runs were made with.

    Returns:
        The path of the markdown file.
    """
    finished, unfinished = techniques.load_runs(out, names)
    others = [(folder, *techniques.load_runs(folder, names)) for folder in also]
    page, success, curves = page_names(preset)
    os.makedirs(docs, exist_ok=True)
    path = os.path.join(docs, page)
    comparisons = techniques.compare(finished)
    text = markdown(finished, unfinished, comparisons, maps, out, command, preset, others)
    write_text(path, text)
    techniques.plot_success(finished, os.path.join(docs, success))
    techniques.plot_curves(finished, os.path.join(docs, curves))
    return path


def _table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return lines


def _paper(value):
    return "--" if value is None else str(value)


def _runs_cell(records, unfinished):
    return f"{len(records)}" + (f" (+{unfinished} unfinished)" if unfinished else "")


def _main_table(finished, unfinished):
    header = ["Technique", "Runs"]
    for rate in RATES:
        header += [f"{rate.capitalize()}: paper", f"{rate.capitalize()}: ours"]
    rows = []
    for name, records in finished.items():
        row = [f"`{name}`", _runs_cell(records, unfinished[name])]
        for i, rate in enumerate(RATES):
            row += [_paper(TECHNIQUES[name].paper[i]),
                    spread([r["test"]["test"][rate]["rate"] for r in records])]  # fmt: skip
        rows.append(row + [_median_int([r["test"]["generations"] for r in records])])
    return _table([*header, "Generations"], rows)


def _median_int(values):
    return "--" if not values else f"{float(np.median(values)):g}"


def _interval(rate):
    return f"{percent(rate['rate'])} [{percent(rate['low'])}, {percent(rate['high'])}]"


def _best_table(finished):
    rows = []
    for name, records in finished.items():
        if not records:
            rows.append([f"`{name}`", "--", "--", *["--"] * len(RATES), "--"])
            continue
        best = techniques.best_run(records)
        test = best["test"]["test"]
        seed = best["paper"].get("seed", "?")
        rows.append([f"`{name}`", best["run"], seed, *[_interval(test[r]) for r in RATES],
                     f"{test['n']:,}"])  # fmt: skip
    header = ["Technique", "Run", "Seed", *(r.capitalize() for r in RATES), "Test battles"]
    return _table(header, rows)


def _stats_table(finished, comparisons):
    rows = []
    for c in comparisons:
        median = percent(float(np.median(techniques.success_rates(finished[c["name"]]))))
        kind = "exact" if c["exact"] else "normal"
        min_p = "--" if c["min_p"] is None else f"{c['min_p']:.3g}"
        rows.append([f"`{c['name']}`", c["n"], c["m"], median, f"{c['u']:g}",
                     f"{c['p']:.3g} ({kind})", f"{c['holm']:.3g}", min_p,
                     f"{c['a12']:.2f}", stats.a12_magnitude(c["a12"])])  # fmt: skip
    header = ["Technique", "Runs", f"{REFERENCE} runs", "Median success", "U", "p",
              "Holm p", "Smallest possible p", "A12", "Effect"]  # fmt: skip
    return _table(header, rows)


def _general_table(finished, maps):
    notes, rows = [], []
    for name, records in finished.items():
        row = [f"`{name}`"]
        for map_name in maps:
            results = [techniques.map_result(r, map_name) for r in records]
            rates = [x["success"]["rate"] for x in results if isinstance(x, dict)]
            reasons = sorted({x for x in results if isinstance(x, str)})
            cell = [spread(rates)] if rates else []
            for why in reasons:
                notes.append(f"{len(notes) + 1}. `{name}` on `{map_name}`: {why}")
                cell.append(f"n/a [{len(notes)}]")
            row.append(" ".join(cell) or "--")
        rows.append(row)
    training = {r["paper"].get("map") for rs in finished.values() for r in rs}
    header = ["Technique", *(f"{m} (training)" if m in training else m for m in maps)]
    return _table(header, rows), notes


def _budget(finished):
    papers = [r["paper"] for rs in finished.values() for r in rs]
    sessions = [s for p in papers for s in p.get("sessions", [])]

    def distinct(values):
        found = sorted({str(v) for v in values})
        return ", ".join(found) if found else "unknown"

    budgets = distinct(_budget_text(p.get("budget", {})) for p in papers)
    machines = distinct(
        f"{m.get('cpu_count')} CPUs, Python {m.get('python')}, {m.get('platform')}, "
        f"SCOOP workers {m.get('scoop_workers', 1)}, --workers {m.get('workers', 1)}"
        for m in (s.get("machine", {}) for s in sessions)
    )
    commits = distinct(
        (m.get("commit") or "unknown") + (" (with uncommitted changes)" if m.get("dirty") else "")
        for m in (s.get("machine", {}) for s in sessions)
    )
    wall = sum(s.get("wall_seconds", 0) for s in sessions)
    wall += sum(p.get("generalization_seconds", 0) for p in papers)
    starts = sorted(s["start"] for s in sessions if "start" in s)
    ends = sorted(s["end"] for s in sessions if "end" in s)
    dates = f"{starts[0]} to {ends[-1]}" if starts and ends else "unknown"
    test_seeds = distinct(p.get("test_seed") for p in papers)
    commands = distinct(s.get("command") for s in sessions if s.get("command"))
    return [
        f"- Budget of each run: {budgets}.",
        f"- Seeds: {techniques.SEED_RULE} (each run's seed is in the best-run table).",
        f"- Every champion is tested with test seed {test_seeds} on battle indices from 2**40"
        " (never training battles): on the training map by the run itself (`test.json`),"
        " on the other maps afterwards; so all champions meet the same battles.",
        f"- Machine: {machines}.",
        f"- Commit: {commits}.",
        f"- Dates (UTC): {dates}; total wall time of the runs and tests:"
        f" {wall / 3600:.2f} hours = {wall / 60:.1f} minutes ({len(sessions)} sessions).",
        f"- Commands: {commands}.",
    ]


def _budget_text(budget):
    parts = []
    if budget.get("minutes"):
        parts.append(f"{budget['minutes']:g} minutes")
    if budget.get("generations"):
        parts.append(f"{budget['generations']} generations")
    return (
        f"{' or '.join(parts) or 'unknown'}, population {budget.get('population')}, "
        f"{budget.get('battles')} battles per evaluation"
    )


def _presets(finished):
    made = sorted({techniques.record_preset(r["paper"]) for rs in finished.values() for r in rs})
    return ", ".join(f"`{p}`" for p in made) or "none finished"


def _other_tables(others):
    lines = []
    for folder, finished, unfinished in others:
        lines += [f"### `{folder}` (preset {_presets(finished)})", ""]
        lines += [*_main_table(finished, unfinished), ""]
    return lines


def markdown(finished, unfinished, comparisons, maps, out, command="", preset="paper", others=()):
    """Return the text of a preset's page from loaded runs (:func:`techniques.load_runs`).

    ``others``: ``(folder, finished, unfinished)`` of other run folders, whose
    main tables follow this page's own.
    """
    battles = sorted({r["test"]["test"]["n"] for rs in finished.values() for r in rs})
    runs = sorted({len(rs) for rs in finished.values()})
    labels = [(name, TECHNIQUES[name]) for name in finished]
    no_comparison = f"No comparison: `{REFERENCE}` or the other techniques have no finished run."
    _, success, curves = page_names(preset)
    title = "" if preset == "paper" else f", with the `{preset}` preset"
    lines = [
        f"# Results: the paper's tables, reproduced{title}",
        "",
        f"*Written by `experiments/paper_tables.py` on {techniques.now()} from the run folders in"
        f" `{out}`. Do not edit by hand: `--report-only` writes it again.*",
        "",
        f"Search settings (`--preset`) of these runs: {_presets(finished)}"
        " (`soldier_deap/evolution/presets.py`; `paper`: the paper's, `strong`: what"
        " `docs/quality.md` found best).",
        "",
        f"Each technique was evolved {' or '.join(map(str, runs)) or 'no'} times, each run with"
        " its own seed and the same budget; each run's champion (its `best.txt`) was tested"
        f" by the paper's test program on {' or '.join(f'{b:,}' for b in battles) or 'no'}"
        " battles (fast engine, battle indices no run trains on). Rates are percent of the"
        " test battles: perfect (won, never hit), success (won), found (saw the enemy),"
        " killed. Rules: `docs/engine.md`.",
        "",
        "## The paper and ours",
        "",
        *_main_table(finished, unfinished),
        "",
        "Paper: the best individual the paper reports, in percent as printed. Ours: the median"
        " over the runs (min-max) of the champions' test rates. Generations: the median reached.",
        "The paper's numbers are the best of runs of over 24 hours on 16 processors; ours are"
        " every run of a much smaller budget (below), so medians are expected to be lower.",
        "",
        *(f"- `{n}`: {t.label}; {t.script}; paper: {t.source}." for n, t in labels),
        "",
        *(
            [
                "## Other run folders, side by side",
                "",
                "The same table for the runs of other folders (`--also`), each made with the"
                " preset named:",
                "",
                *_other_tables(others),
            ]
            if others
            else []
        ),
        "## Best run of each technique",
        "",
        *_best_table(finished),
        "",
        "The champion with the highest test success (then perfect); brackets: 95% Wilson"
        " intervals.",
        "",
        f"## Success against `{REFERENCE}`",
        "",
        *(_stats_table(finished, comparisons) if comparisons else [no_comparison]),
        "",
        f"Each technique's test success rates (one per run) against `{REFERENCE}`'s: the"
        " two-sided Mann-Whitney U test (U counts the pairs of runs in which the technique"
        " wins, ties one half; exact p-value over every split of the pooled ranks when the"
        " samples are small, else the normal approximation with tie correction), Holm's"
        " correction over all the comparisons of the table, and Vargha and Delaney's A12"
        " (the chance that a run of the technique beats one of the reference; 0.5: no"
        " difference). With few runs per technique no p-value can be small: see the column"
        " of the smallest p-value the exact test could give.",
        "",
    ]
    general, notes = _general_table(finished, maps)
    lines += ["## Generalization: success on every map", "", *general, ""]
    lines += ["Success, median (min-max) over the runs' champions, trained on the training"
              " map. n/a: the champion cannot play there:", "", *notes, ""]  # fmt: skip
    lines += [
        "## Figures",
        "",
        f"![Test success per run and technique]({success})",
        "",
        f"![The best individual's success per generation, every run]({curves})",
        "",
        "## Budget and machine",
        "",
        *_budget(finished),
    ]
    if command:
        lines.append(f"- This page: `{command}`.")
    return "\n".join(lines) + "\n"
