"""The quality study harness: runs, resumes, and a report that agrees with its runs."""

import argparse
import json

import numpy as np

from soldier_deap.reproduce import stats, study
from tests.scripts import load_experiment

quality = load_experiment("quality")


def tiny(tmp_path):
    return [
        "--configs", "paper", "wins-lexicase", "--seeds", "3", "4", "5", "--population", "10",
        "--generations", "2", "--battles", "8", "--test-battles", "1000",
        "--engagement-battles", "40",
        "--out", str(tmp_path / "runs"), "--report", str(tmp_path / "quality.md"), "--quiet",
    ]  # fmt: skip


def success(tmp_path, name):
    folders = sorted((tmp_path / "runs" / name).glob("seed-*"))
    return [json.loads((f / "test.json").read_text())["test"]["success"]["rate"] for f in folders]


def test_the_study_runs_resumes_and_reports_its_own_runs(tmp_path, capsys):
    assert quality.main(tiny(tmp_path)) == 0
    first = capsys.readouterr().out
    assert first.count("== ") == 6  # two configurations x three seeds
    report = (tmp_path / "quality.md").read_text()
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in report.split("\n")]
    rows = {row[0].strip("`"): row for row in cells if len(row) == 11 and row[0][:1] == "`"}
    paper, lexicase = success(tmp_path, "paper"), success(tmp_path, "wins-lexicase")
    assert len(paper) == len(lexicase) == 3
    assert "is tested on 1,000 battles of the first map it trained on" in report  # --test-battles
    assert "2 generations; the stack set and map `paper` unless a configuration" in report
    for folder in (tmp_path / "runs" / "paper").glob("seed-*"):
        assert json.loads((folder / "test.json").read_text())["test"]["n"] == 1000

    def spread(rates):
        cell = f"{100 * np.median(rates):.1f} ({100 * min(rates):.1f}-{100 * max(rates):.1f})"
        return cell

    assert rows["wins-lexicase"][3] == spread(lexicase)
    assert rows["paper"][3] == spread(paper)
    assert rows["paper"][7] == str(sum(r < study.TRAPPED_BELOW for r in paper))
    _, p = stats.mann_whitney_u(lexicase, paper)
    assert rows["wins-lexicase"][9] == f"{p:.2g} ({min(1.0, p):.2g})"  # one comparison: Holm = p
    # every champion was tested on every shipped map
    for folder in (tmp_path / "runs" / "paper").glob("seed-*"):
        general = json.loads((folder / "generalization.json").read_text())
        assert {"paper", "bunker", "corridors"} <= set(general["maps"])
        assert (
            general["maps"]["paper"]["test"]["success"]
            == json.loads((folder / "test.json").read_text())["test"]["success"]
        )
    # how each champion's fights begin: the files, and the report's row from them
    unseen = []
    for folder in sorted((tmp_path / "runs" / "paper").glob("seed-*")):
        met = json.loads((folder / "engagements.json").read_text())
        assert met["battles"] == 40 and sum(o["battles"] for o in met["openings"].values()) == 40
        unseen.append(met["openings"]["good first"]["battles"] / 40)
    table = report[report.index("How the champions' fights begin") :]
    paper_row = next(line for line in table.splitlines() if line.startswith("| `paper`"))
    assert paper_row.split("|")[2].strip() == spread(unseen)
    # the same command again finds everything done: nothing is evolved again
    assert quality.main(tiny(tmp_path)) == 0
    assert "== " not in capsys.readouterr().out
    # the runs' options are the configuration's
    record = json.loads((tmp_path / "runs" / "wins-lexicase" / "seed-3" / "study.json").read_text())
    assert record["options"] == study.CONFIGS["wins-lexicase"][1]
    checkpoint = json.loads(
        (tmp_path / "runs" / "wins-lexicase" / "seed-3" / "checkpoint.json").read_text()
    )
    assert json.dumps(checkpoint).count('"lexicase"') >= 1


def test_contextual_configurations_run_as_the_technique_scripts_do(tmp_path):
    # a study's contextual run has the settings of its technique's own script
    from soldier_deap.evolution.options import technique_parser
    from soldier_deap.evolution.run import as_settings

    args = quality.parse_args(["--out", str(tmp_path), "--seeds", "7"])
    for name in ("cgp-rooms", "cgp-stages", "cgp-auto-xy", "cgp-auto-generic"):
        settings, argv = quality.run_settings(name, 7, args, None)
        script = technique_parser(name).parse_args(argv)
        assert settings == as_settings(script), name
        assert settings.context == study.CONFIGS[name][1][3]


def test_a_runs_command_line_is_its_settings(tmp_path):
    # study.json keeps a run's command line: the study's options, the configuration's, the budget
    from soldier_deap.evolution.options import add_cgp_arguments, add_run_arguments
    from soldier_deap.evolution.run import as_settings

    parser = add_cgp_arguments(add_run_arguments(argparse.ArgumentParser()), context=None)
    argv = ["--out", str(tmp_path), "--seeds", "7", "--set", "typed", "--population", "30"]
    args = quality.parse_args([*argv, "--minutes", "2.5", "--battles", "9", "--quiet"])
    for name in ("paper", "strong-40", "strong-2000", "strong-3maps", "strong-typed"):
        settings, argv = quality.run_settings(name, 7, args, "c.json")
        assert settings == as_settings(parser.parse_args(argv)), name
        assert argv[-6:] == ["--battles", "9", "--minutes", "2.5", "--resume", "c.json"]
    assert quality.run_settings("strong-40", 7, args, None)[0].battles == 9  # the study's wins
    assert quality.run_settings("strong-2000", 7, args, None)[0].population == 2000
    assert quality.run_settings("strong-3maps", 7, args, None)[0].map == "paper,bunker,corridors"


def test_every_configuration_is_a_run_the_command_line_makes(tmp_path):
    # each named configuration's options parse (a typo in one would stop a study mid-way),
    # and its settings are the ones its recorded command line gives a script
    from soldier_deap.evolution.argv import settings_parser
    from soldier_deap.evolution.run import as_settings

    parser = settings_parser()  # every option of a run, as a script reads them
    args = quality.parse_args(["--out", str(tmp_path), "--seeds", "7"])
    for name, (_, options) in study.CONFIGS.items():
        settings, argv = quality.run_settings(name, 7, args, None)
        assert settings == as_settings(parser.parse_args(argv)), name
        maps = [options[i + 1] for i, option in enumerate(options) if option == "--map"]
        assert settings.map == (maps[-1] if maps else args.map), name
