"""Plots of a run from its log (matplotlib, PNG, no screen needed)."""

import os


def plot_run(entries, path, title=None):
    """Draw the best fitness and the best individual's four rates per generation to ``path``.

    ``entries`` are the run's log lines (dicts with ``gen``, ``fitness`` stats and
    ``best`` rates, as in ``log.jsonl``). The figure is written atomically.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not entries:
        raise ValueError("no generations to plot")
    gens = [e["gen"] for e in entries]
    fig, (ax_fit, ax_rates) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    best = [e["fitness"]["max"][-1] for e in entries]
    avg = [e["fitness"]["avg"][-1] for e in entries]
    ax_fit.plot(gens, best, label="best (last fitness value)")
    ax_fit.plot(gens, avg, label="mean")
    if len(entries[0]["fitness"]["max"]) > 1:
        ax_stage = ax_fit.twinx()
        ax_stage.step(gens, [e["fitness"]["max"][0] for e in entries], "k:", label="best stage")
        ax_stage.set_ylabel("stage")
        ax_stage.set_ylim(0.5, 3.5)
    ax_fit.set_ylabel("fitness")
    ax_fit.legend(loc="upper left")
    for key, label in (
        ("success", "successful"),
        ("perfect", "perfect"),
        ("found", "found the enemy"),
        ("killed", "killed"),
    ):
        ax_rates.plot(gens, [100 * e["best"][key] for e in entries], label=label)
    ax_rates.set_ylabel("best individual, % of its battles")
    ax_rates.set_xlabel("generation")
    ax_rates.set_ylim(0, 100)
    ax_rates.legend(loc="upper left")
    fig.suptitle(title or os.path.basename(os.path.dirname(os.path.abspath(path))))
    fig.tight_layout()
    tmp = f"{path}.tmp{os.getpid()}.png"
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    os.replace(tmp, path)
