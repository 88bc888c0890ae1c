import numpy as np
from PIL import Image

from soldier_deap.arena import get_arena
from soldier_deap.contexts import RoomSelector
from soldier_deap.engine.reference import play_reference
from soldier_deap.programs import sets
from soldier_deap.programs.parse import parse_program
from soldier_deap.review.plots import gene_usage, plot_gene_usage, plot_run

WALKER = "RETURN(IFGTZ(DISTANCE_IN_DIRECTION(0), MOVE_FORWARD, DO_TWO(1, TURN_LEFT, TURN_RIGHT)),"
WALKER += " 0.0, 0.0, 0.0, 0.0)"


def entry(gen, stage=2.0):
    return {
        "gen": gen,
        "fitness": {"avg": [stage, gen * 1.0], "max": [stage, gen * 2.0]},
        "size": {"avg": 40.0 + gen},
        "best": {"success": 0.5, "perfect": 0.2, "found": 0.9, "killed": 0.3, "size": 50},
    }


def test_plot_run_writes_a_png(tmp_path):
    path = tmp_path / "progress.png"
    plot_run([entry(g) for g in range(5)], path)
    with Image.open(path) as image:
        assert image.size == (800, 900)


def test_each_room_gene_runs_only_in_its_room_and_every_step_counts():
    arena = get_arena("paper")
    pset = sets.get_pset("stack")
    trees = [parse_program(WALKER, pset) for _ in range(4)]
    selector = RoomSelector.for_arena(arena)
    counts = gene_usage(trees, selector, arena, pset, seed=3, battles=30)
    records = play_reference(trees, pset, arena, seed=3, battles=30, selector=selector)
    assert counts.sum() == sum(r.steps for r in records)
    rooms = arena.map.rooms
    for gene in range(4):
        ys, xs = np.nonzero(counts[gene])
        assert set(rooms[ys, xs].tolist()) <= {gene + 1}  # room letters A..D are 1..4


def test_plot_gene_usage_draws_one_panel_per_gene(tmp_path):
    arena = get_arena("paper")
    counts = np.zeros((5, 21, 21), np.int64)
    counts[:, 5, 5] = [1, 2, 3, 4, 5]
    path = tmp_path / "usage.png"
    plot_gene_usage(counts, arena, path, labels=list("ABCDE"))
    with Image.open(path) as image:
        width, height = image.size
    assert width == 1280 and height == 680  # 4 columns, 2 rows


def test_a_contextual_log_draws_its_genes_apart_from_the_nodes(tmp_path, monkeypatch):
    from soldier_deap.review import plots

    def cgp_entry(gen):
        e = entry(gen)
        e["size"] = {"avg": 1.0 + gen / 4}  # a contextual log's size statistics count genes
        e["best"] = dict(e["best"], genes=1 + gen // 2, program=f"[3.0, 4.0] {WALKER}")
        return e

    drawn = {}
    real_save = plots._save

    def keep(fig, path):
        drawn[path] = [ax.get_ylabel() for ax in fig.axes]
        real_save(fig, path)

    monkeypatch.setattr(plots, "_save", keep)
    plot_run([cgp_entry(g) for g in range(5)], tmp_path / "cgp.png")
    plot_run([dict(entry(g), best=dict(entry(g)["best"], program=WALKER)) for g in range(5)],
             tmp_path / "gp.png")  # fmt: skip
    assert "genes" in drawn[tmp_path / "cgp.png"]
    assert "nodes of the best (all genes)" in drawn[tmp_path / "cgp.png"]
    assert "genes" not in drawn[tmp_path / "gp.png"] and "nodes" in drawn[tmp_path / "gp.png"]
    # a log from before "genes" was logged is still known by its first gene's context
    old = [cgp_entry(g) for g in range(3)]
    for e in old:
        del e["best"]["genes"]
    assert plots._contextual(old) and not plots._contextual([entry(0)])
