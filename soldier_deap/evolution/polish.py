"""Polishing: a local search that tests every guard edit of the best program, by racing.

The search's champions sit on a plateau whose way out is one edit of several
nodes made at once (``docs/quality.md``): subtree mutation draws it once in
millions, and every part of it alone loses, so no stepping stone leads there.
Every ``polish`` generations the run therefore takes its best program (the
population's best, or the last polish's when that one's edits lost before), lists
its guard edits (:func:`soldier_deap.programs.neighbours.leaf_edits`, tens of
thousands), and races them on common battles of their own (:func:`race`):
all on a few battles, the best of those on ten times more, and so on; the
last one left is kept when it beats the program it came from on the last
stage's battles (:func:`race_stages`). The run keeps the program a polish
ends with in every new population, like an elite, and offers it to the
choice of the champion. It is a memetic step (a hill climb inside the
evolutionary loop), deterministic from the programs and the generation, so
runs still repeat and resume exactly; its time counts in the run's budget
like any other.

The race's battles are indices from :data:`POLISH_FIRST_BATTLE`, a block for
each generation: neither training, retest, validation nor test battles.
"""

import time
from dataclasses import dataclass, replace

from deap import gp

from soldier_deap import scores
from soldier_deap.evolution.evaluate import EvalTask, pack_of, run_task
from soldier_deap.programs import neighbours

KEPT = (300, 30, 1)
"""How many edits each stage of a race keeps for the next (the last keeps the winner)."""


def race_stages(battles=200):
    """The stages of a race whose first plays ``battles``: ``((b, 300), (10 b, 30), (100 b, 1))``.

    Every edit plays the first stage; each later one plays ten times more
    battles, so the last (the one that decides) measures a difference of a
    point or two between the winner and the program it edits.
    """
    if battles < 1:
        raise ValueError(f"polish battles must be >= 1, got {battles}")
    return tuple((battles * 10**k, kept) for k, kept in enumerate(KEPT))


RACE = race_stages()
"""The default stages, ``(battles, kept)`` each."""

POLISH_FIRST_BATTLE = 3 << 37
"""First battle index of polishing (above :data:`algorithms.RETEST_FIRST_BATTLE`'s block)."""

CHUNK = 4000
"""Programs lowered and played together (bounds the memory of a large neighbourhood)."""


@dataclass(frozen=True)
class Polished:
    """What one polish did: the program polished, the edit found (or ``None``), the figures.

    ``parent`` is the index of the parent polished (0: the population's
    best, 1: the last polish's program; ``None``: both lost races before, so
    nothing was raced); ``before`` and ``after`` are the fitness values of
    the parent and of the edit on the race's last stage, ``success`` their
    success rates there; ``kept`` is ``"edit"``, ``"best"`` or ``"known"``:
    which program the run keeps (the better of the polish's result and the
    last polish's program).
    """

    parent: int | None
    edits: int
    leaf: str | None
    guard: str | None
    before: tuple
    after: tuple | None
    success: tuple
    kept: str
    seconds: float

    def text(self):
        """One line for the log: the edits raced, the winner, the success rates."""
        if self.parent is None:
            return "no polish: the programs to polish lost their races before"
        which = "the population's best" if self.parent == 0 else "the last polish's program"
        head = f"{self.edits} edits of {which} raced in {self.seconds:.0f} s: "
        kept = {"edit": "", "best": "", "known": "; the last polish's program stays"}[self.kept]
        if self.leaf is None:
            rate = f" (success {self.success[0]:.1%})" if self.success else ""
            return head + f"none beat it{rate}{kept}"
        before, after = self.success
        return head + f"{self.leaf} -> {self.guard}, success {before:.1%} -> {after:.1%}{kept}"


def _fitnesses(trees, spec, first, map_, chunks):
    # (fitness values, tally) of each tree on battles first .. first + spec.battles - 1
    pieces = [trees[i : i + CHUNK] for i in range(0, len(trees), CHUNK)]
    tasks = []
    for piece in pieces:
        per = max(1, -(-len(piece) // chunks))
        tasks.extend(
            EvalTask(spec, 0, (), pack_of(piece[j : j + per], spec), first_battle=first)
            for j in range(0, len(piece), per)
        )
    out = []
    for results in map_(run_task, tasks):
        out.extend((tuple(v), scores.Tally(**t)) for v, t, _ in results)
    return out


def race(trees, spec, first, stages=RACE, map_=map, chunks=1):
    """Race ``trees[1:]`` against ``trees[0]`` on common battles; return the winner's index.

    Args:
        trees: Program trees; ``trees[0]`` is the one the others edit.
        spec: The run's ``EvalSpec`` (its fitness, maps and seed; its battles
            and cases are replaced by each stage's).
        first: The first battle index of the race; stage ``k`` plays the
            battles after stage ``k - 1``'s.
        stages: ``(battles, kept)`` pairs.
        map_: The ``map`` that plays the pieces (``toolbox.map``: SCOOP's, or the built-in).
        chunks: Pieces per batch of :data:`CHUNK` programs (one per worker or more).

    Returns:
        ``(index, (fitness of trees[0], fitness of the winner), (their tallies))``
        on the last stage's battles; ``index`` is 0 when no edit is left or
        none beats ``trees[0]`` there. Ties go to the tree listed first.
    """
    alive = list(range(1, len(trees)))
    base = best = None
    for battles, kept in stages:
        if not alive:
            break
        stage_spec = replace(spec, battles=battles, cases=False)
        playing = [trees[0]] + [trees[i] for i in alive]
        measured = _fitnesses(playing, stage_spec, first, map_, chunks)
        first += battles
        base, rest = measured[0], measured[1:]
        # best first; among equals, the one listed first
        ranked = sorted(range(len(alive)), key=lambda k: (rest[k][0], -k), reverse=True)[:kept]
        best = (alive[ranked[0]], rest[ranked[0]])
        alive = [alive[k] for k in sorted(ranked)]
    if best is None:
        return 0, (None, None), (None, None)
    if not best[1][0] > base[0]:
        return 0, (base[0], None), (base[1], None)
    return best[0], (base[0], best[1][0]), (base[1], best[1][1])


def _better(a, b, spec, first, battles, map_, chunks):
    # 0 if tree a does at least as well as tree b on the battles, else 1
    (fa, _), (fb, _) = _fitnesses(
        [a, b], replace(spec, battles=battles, cases=False), first, map_, chunks
    )
    return 0 if fa >= fb else 1


def polish(
    best, known, spec, pset, generation, rules, map_=map, chunks=1, stages=RACE,
    sizes=neighbours.GUARD_SIZES, settled=(),
):  # fmt: skip
    """Return ``(tree, Polished)``: the program to keep after polishing ``best`` or ``known``.

    The program polished is ``best`` (the population's best: each polish
    looks at the search's newest program, a different one of the plateau
    each time) or, when ``best`` is in ``settled`` (programs whose edits lost
    a race before), ``known`` (the last polish's program), unless it is
    settled too. Its guard edits race (:func:`race`); the result (the
    winning edit, or the program itself) then meets ``known`` on the last
    stage's count of fresh battles, and the better is kept.

    Args:
        best: A ``gp.PrimitiveTree``, the population's best by fitness.
        known: The last polish's program, or ``None``.
        spec: The run's ``EvalSpec``.
        pset: Its primitive set.
        generation: The generation (picks the race's block of battles).
        rules: The rules (size and height limits of an edit).
        map_: The ``map`` that plays the race (``toolbox.map``).
        chunks: Pieces per batch of programs (:func:`race`).
        stages: The race's stages (:data:`RACE`).
        sizes: The guards' slot sizes (:data:`soldier_deap.programs.neighbours.GUARD_SIZES`).
        settled: Texts of programs whose edits lost a race before.
    """
    maps = 1 + len(spec.more_maps)
    if stages[0][0] < maps:
        raise ValueError(
            f"a polish race's first stage plays {stages[0][0]} battles, fewer than the"
            f" {maps} training maps (--polish-battles must be at least {maps})"
        )
    started = time.monotonic()
    last = stages[-1][0]
    first = POLISH_FIRST_BATTLE + generation * (sum(b for b, _ in stages) + 2 * last)
    if known is not None and str(known) == str(best):
        known = None
    parents = [(i, t) for i, t in enumerate((best, known)) if t is not None]
    open_ = [(i, t) for i, t in parents if str(t) not in settled]
    if not open_:
        kept = (
            best
            if known is None
            else (best, known)[_better(best, known, spec, first, last, map_, chunks)]
        )
        report = Polished(
            None, 0, None, None, (), None, (), "best" if kept is best else "known", 0.0
        )
        return kept, replace(report, seconds=time.monotonic() - started)
    parent, tree = open_[0]  # the search's newest best, unless its edits lost a race before
    first += last
    edits = neighbours.leaf_edits(tree, pset, sizes, leaf_type=pset.main_type, rules=rules)
    trees = [tree] + [new for _, _, new in edits]
    index, (before, after), (t0, t1) = race(trees, spec, first, stages, map_, chunks)
    first += sum(b for b, _ in stages)
    result = tree if index == 0 else edits[index - 1][2]
    kept, which = result, ("edit" if index else ("best", "known")[parent])
    if known is not None and result is not known:
        if _better(result, known, spec, first, last, map_, chunks):
            kept, which = known, "known"
    success = () if t0 is None else (scores.rates(t0)["success"]["rate"],)
    report = Polished(parent, len(edits), None, None, before or (), None, success, which, 0.0)
    if index:
        leaf, nodes, _ = edits[index - 1]
        report = replace(
            report,
            leaf=leaf,
            guard=str(gp.PrimitiveTree(nodes)),
            after=after,
            success=(success[0], scores.rates(t1)["success"]["rate"]),
        )
    return kept, replace(report, seconds=time.monotonic() - started)
