import json
import math
import os
import shutil

import numpy as np
import pytest

from soldier_deap.reproduce import stats, techniques
from soldier_deap.reproduce.techniques import TECHNIQUES
from tests.scripts import load_experiment

NAMES = ["plain-points", "stack", "cgp-rooms"]


paper_tables = load_experiment("paper_tables")


def tiny(tmp_path, *extra):
    return [
        "--techniques", *NAMES, "--runs", "2", "--population", "10", "--generations", "2",
        "--battles", "8", "--test-battles", "1000", "--maps", "paper", "bunker",
        "--out", str(tmp_path / "runs"), "--docs", str(tmp_path / "docs"), "--quiet", *extra,
    ]  # fmt: skip


def section(text, heading):
    """Return (header, rows) of the first table after the heading that starts with ``heading``."""
    lines = text.split("\n")
    start = next(i for i, line in enumerate(lines) if line.startswith(f"## {heading}"))
    table = []
    for line in lines[start + 1 :]:
        if line.startswith("## "):
            break
        if line.startswith("|"):
            table.append([cell.strip() for cell in line.strip("|").split("|")])
    assert table[1][0] == "---"
    return table[0], {row[0].strip("`"): row for row in table[2:]}


def read_tests(tmp_path, name):
    folders = sorted((tmp_path / "runs" / name).glob("run-*"))
    return [json.loads((f / "test.json").read_text())["test"] for f in folders]


def fmt(rate):
    return f"{100 * rate:.1f}"


def spread(rates):
    return f"{fmt(float(np.median(rates)))} ({fmt(min(rates))}-{fmt(max(rates))})"


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("paper")
    first = paper_tables.reproduce(paper_tables.parse_args(tiny(tmp_path)))
    return tmp_path, first


def test_every_run_is_made_once_and_tested_on_every_map(pipeline):
    tmp_path, first = pipeline
    assert first["status"] == 0
    assert sorted(first["evolved"]) == sorted((n, r) for n in NAMES for r in (1, 2))
    seeds = set()
    for name in NAMES:
        for run in (1, 2):
            folder = tmp_path / "runs" / name / f"run-{run}"
            for file in ("checkpoint.json", "log.jsonl", "best.txt", "test.json", "progress.png"):
                assert (folder / file).exists(), (folder, file)
            record = json.loads((folder / "paper.json").read_text())
            assert record["seed"] == techniques.run_seed(0, name, run)
            assert record["sessions"][0]["machine"]["cpu_count"] == os.cpu_count()
            seeds.add(record["seed"])
            assert json.loads((folder / "test.json").read_text())["test"]["n"] == 1000
            bunker = json.loads((folder / "generalization.json").read_text())["maps"]["bunker"]
            if name == "cgp-rooms":  # its genes are for the rooms of paper
                assert not bunker["applicable"] and "not applicable" in bunker["reason"]
            else:
                assert bunker["applicable"] and bunker["test"]["n"] == 1000
    assert len(seeds) == 6


def test_the_report_has_a_row_per_technique_and_the_statistics_of_the_runs(pipeline):
    tmp_path, _ = pipeline
    text = (tmp_path / "docs" / "results.md").read_text()
    assert (tmp_path / "docs" / "results_success.png").stat().st_size > 1000
    assert (tmp_path / "docs" / "results_curves.png").stat().st_size > 1000
    header, rows = section(text, "The paper and ours")
    assert header[:4] == ["Technique", "Runs", "Perfect: paper", "Perfect: ours"]
    assert "Killed: ours" in header and header[-1] == "Generations"
    assert list(rows) == NAMES
    assert rows["stack"][header.index("Success: paper")] == "74"
    assert rows["stack"][header.index("Killed: paper")] == "19"
    assert rows["cgp-rooms"][header.index("Success: paper")] == "78"
    for name in NAMES:
        test = read_tests(tmp_path, name)
        assert rows[name][1] == "2"
        for rate in techniques.RATES:
            expected = spread([t[rate]["rate"] for t in test])
            assert rows[name][header.index(f"{rate.capitalize()}: ours")] == expected
    header, best = section(text, "Best run")
    assert list(best) == NAMES and header[3:7] == ["Perfect", "Success", "Found", "Killed"]
    general_header, general = section(text, "Generalization")
    assert general_header == ["Technique", "paper (training)", "bunker"]
    assert general["cgp-rooms"][2].startswith("n/a")
    assert "genes for A B C D" in text
    for heading in ("Budget and machine", "Figures"):
        assert f"## {heading}" in text
    assert "2 generations, population 10, 8 battles per evaluation" in text


def test_the_statistics_match_a_direct_computation(pipeline, tmp_path):
    shutil.copytree(pipeline[0] / "runs", tmp_path / "runs")
    # Give the runs distinct success rates, so the tests have something to find.
    invented = {"plain-points": [0.61, 0.655], "stack": [0.72, 0.70], "cgp-rooms": [0.74, 0.69]}
    for name, values in invented.items():
        for run, value in enumerate(values, 1):
            path = tmp_path / "runs" / name / f"run-{run}" / "test.json"
            data = json.loads(path.read_text())
            data["test"]["success"]["rate"] = value
            path.write_text(json.dumps(data))
    done = paper_tables.reproduce(paper_tables.parse_args(tiny(tmp_path, "--report-only")))
    assert done["evolved"] == [] and done["tested"] == []
    text = (tmp_path / "docs" / "results.md").read_text()
    header, rows = section(text, "Success against")
    assert list(rows) == ["plain-points", "cgp-rooms"]
    stack = invented["stack"]
    raw = {n: stats.mann_whitney_u(invented[n], stack) for n in rows}
    adjusted = dict(zip(rows, stats.holm([raw[n][1] for n in rows]), strict=True))
    assert raw["plain-points"] == (0.0, pytest.approx(1 / 3))  # 2 / C(4, 2)
    for name, row in rows.items():
        u, p = raw[name]
        cell = dict(zip(header, row, strict=True))
        assert cell["Median success"] == fmt(float(np.median(invented[name])))
        assert cell["U"] == f"{u:g}"
        assert cell["p"] == f"{p:.3g} (exact)"
        assert cell["Holm p"] == f"{adjusted[name]:.3g}"
        assert cell["A12"] == f"{stats.vargha_delaney_a12(invented[name], stack):.2f}"
        assert cell["Smallest possible p"] == f"{2 / math.comb(4, 2):.3g}"
    assert rows["plain-points"][header.index("A12")] == "0.00"
    _, best = section(text, "Best run")
    assert best["cgp-rooms"][1] == "1"  # its run 1 has the higher success


def test_a_second_invocation_runs_nothing_and_an_unfinished_run_resumes(pipeline):
    tmp_path, _ = pipeline
    folder = tmp_path / "runs" / "stack" / "run-2"
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "runs").rglob("checkpoint.json")}
    again = paper_tables.reproduce(paper_tables.parse_args(tiny(tmp_path)))
    assert again["evolved"] == [] and again["tested"] == [] and again["status"] == 0
    assert stamps == {p: p.stat().st_mtime_ns for p in stamps}
    best = (folder / "best.txt").read_text()
    (folder / "test.json").unlink()  # as if stopped after its last checkpoint
    resumed = paper_tables.reproduce(paper_tables.parse_args(tiny(tmp_path)))
    assert resumed["evolved"] == [("stack", 2)] and resumed["tested"] == []
    session = json.loads((folder / "paper.json").read_text())["sessions"][-1]
    assert session["resumed"] and "--resume" in session["argv"]
    assert (folder / "best.txt").read_text() == best
    assert json.loads((folder / "test.json").read_text())["test"]["n"] == 1000


def test_each_technique_runs_the_settings_of_its_experiment_script():
    from soldier_deap.evolution.argv import command_line
    from soldier_deap.evolution.options import resolve_preset, technique_parser
    from soldier_deap.evolution.presets import PRESETS
    from soldier_deap.evolution.run import as_settings
    from soldier_deap.evolution.techniques import settings_for

    for name, technique in TECHNIQUES.items():
        args = resolve_preset(settings_for(name, seed=5, preset="paper"))
        assert (args.set_name, args.fitness) == (technique.set_name, technique.fitness)
        # under another preset a staged technique takes that preset's fitness
        args = resolve_preset(settings_for(name, preset="strong"))
        strong = PRESETS["strong"]["fitness"]
        assert args.fitness == (strong if technique.fitness == "staged" else technique.fitness)
        assert args.context == technique.context
        if technique.context:
            assert args.evolve_contexts == technique.evolve_contexts
        # the command line a record keeps is the same run for the technique's script
        fields = dict(preset="paper", population=10, seed=5, out="x", minutes=1 / 3, quiet=True,
                      resume="x/checkpoint.json")  # fmt: skip
        parsed = technique_parser(name).parse_args(command_line(fields))
        assert as_settings(parsed) == settings_for(name, **fields)
    seeds = {techniques.run_seed(b, n, r) for b in (0, 1) for n in TECHNIQUES for r in (1, 99)}
    assert len(seeds) == 2 * len(TECHNIQUES) * 2


def test_the_default_budget():
    args = paper_tables.parse_args([])
    assert (args.minutes, args.generations, args.population) == (4.0, None, 1000)
    assert args.test_battles == 400_000 and args.runs == 3 and args.techniques == list(TECHNIQUES)
    assert args.out == os.path.join("runs", "paper_tables") and "paper" in args.maps
    assert paper_tables.parse_args(["--generations", "30"]).minutes is None


def test_a_resumed_run_keeps_its_whole_budget_of_minutes(monkeypatch):
    # --minutes is a run's whole budget; the run counts the time its checkpoint has spent
    from soldier_deap.evolution.argv import command_line

    def budget_argv(args, checkpoint):  # as a run's record keeps it
        return command_line(paper_tables.run_budget(args, checkpoint))

    args = paper_tables.parse_args([])
    assert paper_tables.run_budget(args, None) == {"minutes": 4.0}
    assert budget_argv(args, None) == ["--minutes", "4"]
    monkeypatch.setattr(paper_tables, "read_checkpoint", lambda path: state)
    state = {"generation": 7, "elapsed": 60.0}
    assert budget_argv(args, "c.json") == ["--minutes", "4", "--resume", "c.json"]
    state = {"generation": 7, "elapsed": 300.0}  # spent: no new generation, only the tests
    assert paper_tables.run_budget(args, "c.json") == {"generations": 7, "resume": "c.json"}
    assert budget_argv(args, "c.json") == ["--generations", "7", "--resume", "c.json"]
    both = paper_tables.parse_args(["--minutes", "10", "--generations", "50"])
    assert budget_argv(both, "c.json") == [
        "--minutes", "10", "--generations", "50", "--resume", "c.json",
    ]  # fmt: skip


def test_each_preset_has_its_own_run_folder():
    assert paper_tables.parse_args([]).out == os.path.join("runs", "paper_tables")
    strong = paper_tables.parse_args(["--preset", "strong"])
    assert strong.out == os.path.join("runs", "paper_tables-strong")
    assert paper_tables.parse_args(["--preset", "strong", "--out", "x"]).out == "x"


def test_a_run_records_its_preset_and_older_records_are_read_too(pipeline):
    tmp_path, _ = pipeline
    record = json.loads((tmp_path / "runs" / "stack" / "run-1" / "paper.json").read_text())
    assert record["preset"] == "paper"
    assert techniques.record_preset(record) == "paper"
    older = {"sessions": [{"argv": ["--seed", "3", "--preset", "strong", "--quiet"]}]}
    assert techniques.record_preset(older) == "strong"
    assert techniques.record_preset({"sessions": [{"argv": ["--seed", "3"]}]}) == "paper"


def test_a_folder_of_another_preset_is_refused_and_nothing_is_written(pipeline, tmp_path, capsys):
    shutil.copytree(pipeline[0] / "runs", tmp_path / "runs")
    before = {p: p.read_bytes() for p in (tmp_path / "runs").rglob("*") if p.is_file()}
    for extra in ((), ("--report-only",)):
        args = paper_tables.parse_args(tiny(tmp_path, "--preset", "strong", *extra))
        done = paper_tables.reproduce(args)
        assert done["status"] == 2 and done["report"] is None and done["evolved"] == []
        error = capsys.readouterr().err
        folder = os.path.join(str(tmp_path / "runs"), "plain-points", "run-1")
        assert f"{folder} was made with --preset paper, not strong" in error
        assert "runs/paper_tables-strong" in error
    assert not (tmp_path / "docs").exists()
    assert before == {p: p.read_bytes() for p in before}


def test_another_presets_page_and_two_folders_side_by_side(pipeline, tmp_path):
    paper_runs = pipeline[0] / "runs"
    strong_runs = tmp_path / "strong"
    shutil.copytree(paper_runs, strong_runs)
    for path in strong_runs.rglob("paper.json"):  # the same runs, recorded as strong's
        record = json.loads(path.read_text())
        record["preset"] = "strong"
        path.write_text(json.dumps(record))
    argv = tiny(tmp_path, "--preset", "strong", "--report-only", "--also", str(paper_runs))
    argv[argv.index("--out") + 1] = str(strong_runs)
    done = paper_tables.reproduce(paper_tables.parse_args(argv))
    assert done["status"] == 0 and done["report"] == str(tmp_path / "docs" / "results_strong.md")
    text = (tmp_path / "docs" / "results_strong.md").read_text()
    assert text.startswith("# Results: the paper's tables, reproduced, with the `strong` preset")
    assert "Search settings (`--preset`) of these runs: `strong`" in text
    for figure in ("results_strong_success.png", "results_strong_curves.png"):
        assert f"]({figure})" in text and (tmp_path / "docs" / figure).stat().st_size > 1000
    assert not (tmp_path / "docs" / "results.md").exists()
    # the other folder's table: the paper pipeline's own main table, under its preset
    own = (pipeline[0] / "docs" / "results.md").read_text()
    _, paper_rows = section(own, "The paper and ours")
    lines = text.split("\n")
    start = lines.index(f"### `{paper_runs}` (preset `paper`)")
    table = [line for line in lines[start + 1 :] if line.startswith("|")][: 2 + len(NAMES)]
    rows = {
        row[0].strip("`"): row
        for row in ([c.strip() for c in t.strip("|").split("|")] for t in table[2:])
    }
    assert rows == paper_rows
