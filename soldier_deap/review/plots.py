"""Plots of a run from its log, and of where a contextual individual's genes run.

matplotlib with the Agg backend (no screen needed); figures are written to PNG
atomically (a temporary file, then a rename).
"""

import os

import numpy as np

from soldier_deap.atomic import save_figure


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    save_figure(fig, path, dpi=100)


def plot_run(entries, path, title=None):
    """Draw a run's progress per generation to ``path``: fitness, the four rates, size.

    ``entries`` are the run's log lines (dicts with ``gen``, ``fitness`` and
    ``size`` statistics and the ``best`` individual's rates, as in ``log.jsonl``).
    """
    plt = _pyplot()
    if not entries:
        raise ValueError("no generations to plot")
    gens = [e["gen"] for e in entries]
    fig, (ax_fit, ax_rates, ax_size) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    ax_fit.plot(gens, [e["fitness"]["max"][-1] for e in entries], label="best (last fitness value)")
    ax_fit.plot(gens, [e["fitness"]["avg"][-1] for e in entries], label="mean")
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
    ax_rates.set_ylim(0, 100)
    ax_rates.legend(loc="upper left")
    mean_size = [np.ravel(e["size"]["avg"])[0] for e in entries]
    ax_size.plot(gens, [e["best"]["size"] for e in entries], label="best's size")
    if _contextual(entries):
        # a contextual log's size statistics count genes; the best's size, all its nodes
        ax_size.set_ylabel("nodes of the best (all genes)")
        ax_genes = ax_size.twinx()
        ax_genes.step(gens, mean_size, "C2--", where="post", label="mean genes")
        if all("genes" in e["best"] for e in entries):
            ax_genes.step(gens, [e["best"]["genes"] for e in entries], "C3:", where="post",
                          label="best's genes")  # fmt: skip
        ax_genes.set_ylabel("genes")
        ax_genes.legend(loc="upper right")
    else:
        ax_size.plot(gens, mean_size, label="mean size")
        ax_size.set_ylabel("nodes")
    ax_size.set_xlabel("generation")
    ax_size.legend(loc="upper left")
    fig.suptitle(title or os.path.basename(os.path.dirname(os.path.abspath(path))))
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _contextual(entries):
    # a GP program's line starts with its root; a contextual one's with its first gene's
    # context (logs before "genes" was logged have only the line)
    best = entries[0]["best"]
    return "genes" in best or not best.get("program", "RETURN(").startswith("RETURN(")


def gene_usage(trees, selector, arena, pset, seed=0, battles=500, first_battle=0):
    """Count where each gene runs: int64 [genes, 21, 21] of steps per gene and cell (y, x).

    Plays ``battles`` battles with the reference engine; a step counts for the
    gene that ran and the cell the good soldier stood on when it decided.
    """
    from soldier_deap.engine.reference import play_reference

    counts = np.zeros((len(trees), arena.map.grid.shape[0], arena.map.grid.shape[1]), np.int64)
    indices = range(first_battle, first_battle + battles)
    for record in play_reference(trees, pset, arena, seed=seed, battles=indices,
                                 selector=selector, trajectory=True):  # fmt: skip
        events = record.trajectory
        for before, event in zip(events, events[1:], strict=False):
            x, y = before["good"][0], before["good"][1]
            counts[event["gene"], y, x] += 1
    return counts


def plot_gene_usage(counts, arena, path, labels=None, title=None):
    """Draw one heat map per gene of ``counts`` (int [genes, 21, 21]) over the map to ``path``."""
    plt = _pyplot()
    genes = counts.shape[0]
    cols = min(genes, 4)
    rows = (genes + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.4 * rows), squeeze=False)
    walls = np.ma.masked_where(arena.map.grid == 0, arena.map.grid)
    for g in range(rows * cols):
        ax = axes[g // cols][g % cols]
        ax.set_xticks([])
        ax.set_yticks([])
        if g >= genes:
            ax.axis("off")
            continue
        share = counts[g].sum() / max(1, counts.sum())
        image = ax.imshow(np.ma.masked_where(counts[g] == 0, counts[g]), cmap="viridis")
        ax.imshow(walls, cmap="gray_r", vmin=0, vmax=1.5)
        name = labels[g] if labels is not None else f"gene {g + 1}"
        ax.set_title(f"{name}: {share:.0%} of steps", fontsize=9)
        fig.colorbar(image, ax=ax, fraction=0.046, pad=0.02)
    fig.suptitle(title or "where each gene runs")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
