"""What a run prints: a line per generation, readable fitness, the closing lines."""

import os

STAGE_NAMES = {
    "staged": {1: "find", 2: "find+win", 3: "fight"},
    "staged-wins": {1: "find", 2: "win"},
}
"""Names of the stages of the staged fitnesses, for progress lines."""


def fitness_text(fitness, values):
    """A fitness as a person reads it: ``stage 2 (win) 0.6700``, or its number(s)."""
    stages = STAGE_NAMES.get(fitness)
    if stages and len(values) == 2:
        stage = int(values[0])
        return f"stage {stage} ({stages.get(stage, '?')}) {values[1]:.4g}"
    return ", ".join(f"{v:.4g}" for v in values)


def duration_text(seconds):
    """``seconds`` in minutes (90 s and over) or seconds, as a person reads a duration."""
    return f"{seconds / 60:.0f} min" if seconds >= 90 else f"{seconds:.0f} s"


def progress_line(record, fitness="", generations=None, left=None):
    """One line of a run's progress; ``left``: an estimate of the seconds to go."""
    best = record["best"]
    of = f" of {generations}" if generations else ""
    eta = "" if left is None else f"  ~{duration_text(left)} left"
    polish = record.get("polish")
    if polish is not None:
        eta += f"\n  polish: {polish}"
    return (
        f"gen {record['gen'] + 1:4d}{of}  best {fitness_text(fitness, best['fitness'])}  "
        f"success {best['success']:6.1%}  perfect {best['perfect']:6.1%}  "
        f"found {best['found']:6.1%}  killed {best['killed']:6.1%}  size {best['size']:4d}  "
        f"{record['seconds']:.1f} s{eta}"
    )


def what_next(result, folder):
    """The lines a finished run ends with: where its files are, what to run next."""
    best = result["best_file"]
    lines = [f"done: {result['generations']} generations in {duration_text(result['elapsed'])}."]
    lines.append(f"  best program: {best}")
    if "test" in result:
        lines.append(f"  its test:     {os.path.join(folder, 'test.json')}")
    lines.append(f"  progress:     {os.path.join(folder, 'progress.png')}")
    lines.append("next:")
    lines.append(f"  soldier-deap test {best} --map bunker     # on another map")
    lines.append(f"  soldier-deap replay {best} --pick first-loss --out loss.gif")
    lines.append(f"  soldier-deap show {best} --listing --battles 2000")
    return "\n".join(lines)
