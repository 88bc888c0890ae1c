"""What a run prints: readable fitness, generation N of M, an estimate, what next."""

import subprocess
import sys

from soldier_deap import __version__
from soldier_deap.evolution.progress import fitness_text, progress_line, what_next


def test_fitness_names_its_stage():
    assert fitness_text("staged", (3.0, -64360.0)) == "stage 3 (fight) -6.436e+04"
    assert fitness_text("staged", (2.0, 460.9)) == "stage 2 (find+win) 460.9"
    assert fitness_text("staged-wins", (2.0, 0.675)) == "stage 2 (win) 0.675"
    assert fitness_text("points", (12.5,)) == "12.5"


def test_aprogress_line_counts_generations_and_estimates_the_rest():
    record = {
        "gen": 2,
        "seconds": 1.25,
        "best": {"fitness": [1.0, 0.4], "success": 0.0, "perfect": 0.0, "found": 0.4,
                 "killed": 0.1, "size": 30},
    }  # fmt: skip
    line = progress_line(record, "staged", 10, 600.0)
    assert line.startswith("gen    3 of 10  best stage 1 (find) 0.4  ")
    assert line.endswith("1.2 s  ~10 min left")
    assert "~" not in progress_line(record, "staged")


def test_a_finished_run_says_where_its_files_are_and_what_to_run():
    text = what_next(
        {"best_file": "runs/a/best.txt", "generations": 7, "elapsed": 30.0, "test": {}}, "runs/a"
    )
    assert text.startswith("done: 7 generations in 30 s.")
    for part in (
        "runs/a/best.txt",
        "runs/a/test.json",
        "runs/a/progress.png",
        "soldier-deap test runs/a/best.txt",
        "soldier-deap replay runs/a/best.txt",
    ):
        assert part in text  # fmt: skip


def test_the_command_has_a_version():
    done = subprocess.run(
        [sys.executable, "-m", "soldier_deap.cli", "--version"], capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout.strip() == f"soldier-deap {__version__}"
