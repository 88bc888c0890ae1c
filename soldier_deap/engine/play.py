"""Public entry points of the fast engine: validate, lower, allocate, call the kernel.

- :func:`play`: one behaviour (a tree, or genes with a selector) on a range of
  battle indices, as :class:`~soldier_deap.records.Outcomes` (and node hit counts).
- :func:`tally`: the same, summed into a :class:`~soldier_deap.scores.Tally`
  chunk by chunk, so 400,000 battles take flat memory.
- :func:`play_many`: many behaviours on the same battle indices (common random
  numbers) in one parallel kernel call.
- :func:`evaluate_pack`: the same for behaviours already :func:`prepare` d,
  straight to one :class:`~soldier_deap.scores.Tally` each (and, if asked, each
  battle's case score); what evolution calls.

Battle ``i`` of seed ``s`` is the same battle in every call, whatever the
chunking or the split of indices, and the same as the reference engine's.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from deap import gp

from soldier_deap import contexts, rng, scores
from soldier_deap.arena.tables import TABLE_DTYPES
from soldier_deap.engine import jit, kernels
from soldier_deap.engine.arrays import RuleNumbers, TableArrays
from soldier_deap.engine.batch import lower_many
from soldier_deap.engine.pack import Pack, distinct, pack
from soldier_deap.programs.parse import parse_program
from soldier_deap.programs.sets import get_pset
from soldier_deap.records import Outcomes
from soldier_deap.rules import DEFAULT_RULES, Rules
from soldier_deap.scores import Tally

_TABLES = ("cell_xy", "sees", "toward", "wall_dist", "ray_cell", "step_to", "next_step",
           "safe_cell", "sneak_step", "sneak_hidden", "hidden_start", "hidden_cells")  # fmt: skip
_TABLE_CACHE: dict = {}


def _canonical(array, dtype):
    # One dtype and one read-only, C-contiguous layout whatever built the arena, so
    # numba compiles (and caches) a single specialisation of the kernel.
    array = jit.int_table(np.ascontiguousarray(array, dtype=dtype)).view()
    array.setflags(write=False)
    return array


def kernel_tables(arena) -> tuple:
    """The arena's tables as the kernel's ``tab`` tuple (see :mod:`.kernels`), cached per map.

    The last, ``looks``, is ``sees`` transposed to ``[bad cell, facing, good cell]``.
    """
    key = (arena.key, jit.DISABLED)
    if key not in _TABLE_CACHE:
        tables = tuple(_canonical(getattr(arena, name), TABLE_DTYPES[name]) for name in _TABLES)
        looks = _canonical(np.transpose(arena.sees, (2, 0, 1)), TABLE_DTYPES["sees"])
        _TABLE_CACHE[key] = TableArrays(*tables, looks)
    return _TABLE_CACHE[key]


def kernel_rules(rules: Rules) -> tuple:
    """``rules`` as the kernel's ``rl`` tuple: three ``int`` then five ``float``."""
    return RuleNumbers(
        int(rules.steps), int(rules.registers), int(rules.stack_size),
        float(rules.hit_base), float(rules.hit_slope), float(rules.hit_floor),
        float(rules.injured_factor), float(rules.moving_factor),
    )  # fmt: skip


def _seed_mix(seed: int) -> np.uint64:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    return np.uint64(rng.mix64(int(seed) & rng.MASK))


def _check_count(name, value, low):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def _trees(behaviour, pset):
    """The genes of a behaviour: a tree, a behaviour line, or a list of them."""
    if isinstance(behaviour, (gp.PrimitiveTree, str)):
        behaviour = [behaviour]
    genes = []
    for gene in behaviour:
        if isinstance(gene, str):
            gene = parse_program(gene, pset if pset is not None else get_pset("stack"))
        if not isinstance(gene, gp.PrimitiveTree):
            raise TypeError(f"a gene must be a PrimitiveTree or a behaviour line, got {type(gene)}")
        genes.append(gene)
    if not genes:
        raise ValueError("a behaviour needs at least one gene")
    return genes


def _encode(selector, genes, arena, first):
    if selector is None:
        if len(genes) > 1:
            raise ValueError(f"a behaviour of {len(genes)} genes needs a selector")
        return first
    return selector.encode(arena)


def prepare(behaviours, arena, rules=DEFAULT_RULES, *, pset=None, selectors=None) -> Pack:
    """Lower and pack behaviours (trees, behaviour lines or lists of genes) for the kernel.

    ``selectors`` is ``None`` or one selector (or ``None``) per behaviour.
    """
    if selectors is None:
        selectors = [None] * len(behaviours)
    if len(selectors) != len(behaviours):
        raise ValueError(f"{len(selectors)} selectors for {len(behaviours)} behaviours")
    trees, counts, encoded = [], [], []
    first = contexts.encode_first(arena)  # one for every behaviour without a selector
    for behaviour, selector in zip(behaviours, selectors, strict=True):
        genes = _trees(behaviour, pset)
        trees.extend(genes)
        counts.append(len(genes))
        encoded.append(_encode(selector, genes, arena, first))
    lowered = lower_many(trees, rules.registers)
    individuals, start = [], 0
    for count in counts:
        individuals.append(lowered[start : start + count])
        start += count
    return pack(individuals, encoded)


def run_pack(packed: Pack, arena, rules, seed, first, battles, *, hit_counts=False):
    """Play battles ``first .. first+battles-1`` of every individual of ``packed``.

    Returns ``(out, row_counts)``: ``out`` is ``int16 [individuals * battles, 6]``
    (:data:`kernels.OUT_COLUMNS`, individual-major); ``row_counts`` is
    ``int64 [M]`` executions per code row, or ``None`` without ``hit_counts``.
    Without ``hit_counts``, individuals that play alike (:func:`.pack.distinct`)
    are played once and their rows copied: the same ``out``, fewer battles.
    """
    individuals = len(packed.gene_start) - 1
    if first + battles > np.iinfo(np.int64).max:
        raise ValueError(f"battle indices {first}..{first + battles - 1} do not fit int64")
    if individuals * battles == 0:
        out = np.zeros((individuals * battles, len(kernels.OUT_COLUMNS)), dtype=np.int16)
        return out, (np.zeros(len(packed.code), np.int64) if hit_counts else None)
    if hit_counts:
        who, inverse = np.arange(individuals, dtype=np.int64), None
    else:
        who, inverse = distinct(packed)
        if len(who) == individuals:
            inverse = None
    jobs = len(who) * battles
    out = np.zeros((jobs, len(kernels.OUT_COLUMNS)), dtype=np.int16)
    blocks = max(1, min(jobs, 8 * jit.thread_count()))
    width = len(packed.code) if hit_counts else 1
    icounts = np.zeros((blocks, width), dtype=np.int64)
    jit.kernel_call(
        kernels.play_jobs,
        packed.program_arrays(),
        packed.selector_arrays(),
        kernel_tables(arena),
        kernel_rules(rules),
        _seed_mix(seed),
        who,
        first,
        battles,
        blocks,
        packed.value_depth,
        bool(hit_counts),
        icounts,
        out,
    )
    if inverse is not None:
        out = out.reshape(len(who), battles, -1)[inverse].reshape(individuals * battles, -1)
    return out, (icounts.sum(axis=0) if hit_counts else None)


def _outcomes(out, first, battles):
    return Outcomes(
        found=out[:, 0] != 0,
        hits_given=out[:, 1],
        hits_taken=out[:, 2],
        win=out[:, 1] >= 2,
        loss=out[:, 2] >= 2,
        steps=out[:, 3],
        cells=out[:, 4],
        unseen_shot=out[:, 5],
        battle=np.arange(first, first + battles, dtype=np.int64),
    )


def _chunks(first, battles, chunk):
    chunk = _check_count("chunk", chunk, 1)
    for start in range(first, first + battles, chunk):
        yield start, min(chunk, first + battles - start)


def _played_chunks(packed, arena, rules, seed, battles, first, chunk, progress, hit_counts=False):
    # Both play and tally walk the battles in chunks: one chunk's arrays at a time.
    battles = _check_count("battles", battles, 0)
    first = _check_count("first_battle", first, 0)
    for start, size in _chunks(first, battles, chunk):
        out, counts = run_pack(packed, arena, rules, seed, start, size, hit_counts=hit_counts)
        yield _outcomes(out, start, size), counts
        if progress is not None:
            progress(size)


def play(
    behaviour,
    arena,
    rules: Rules = DEFAULT_RULES,
    seed: int = 0,
    battles: int = 1000,
    *,
    pset=None,
    selector=None,
    first_battle: int = 0,
    hit_counts: bool = False,
    chunk: int = 50_000,
    progress: Callable[[int], object] | None = None,
):
    """Play battles ``first_battle .. first_battle + battles - 1`` of one behaviour.

    Args:
        behaviour: A ``gp.PrimitiveTree`` of any soldier set, a behaviour line
            (parsed with ``pset``, default the stack set), or a list of them
            (the genes of a contextual individual, with ``selector``).
        arena: The :class:`~soldier_deap.arena.Arena` to play on.
        rules: The :class:`~soldier_deap.rules.Rules`.
        seed: The run's seed (``int >= 0``); with the battle index it fixes the
            battle's random stream.
        battles: How many battles (``int >= 0``).
        pset: Primitive set to parse behaviour lines with.
        selector: A selector of :mod:`soldier_deap.contexts` for several genes.
        first_battle: Index of the first battle (``int >= 0``).
        hit_counts: Also return how often each tree node was evaluated.
        chunk: Battles per kernel call (memory of one chunk only, results identical).
        progress: Called after each chunk with the number of battles that chunk
            finished (an increment, as ``tqdm.update`` takes it).

    Returns:
        :class:`~soldier_deap.records.Outcomes` of the ``battles`` battles, with
        ``battle`` the indices. With ``hit_counts``, ``(outcomes, counts)``:
        ``counts`` is ``int64 [len(tree)]`` in tree order for a single tree, or a
        list of such arrays, one per gene.
    """
    packed = prepare([behaviour], arena, rules, pset=pset, selectors=[selector])
    parts, rows = [], np.zeros(len(packed.code), np.int64)
    chunks = _played_chunks(packed, arena, rules, seed, battles, first_battle, chunk, progress,
                            hit_counts)  # fmt: skip
    for outcomes, counts in chunks:
        parts.append(outcomes)
        if hit_counts:
            rows += counts
    outcomes = Outcomes.concatenate(parts)
    if not hit_counts:
        return outcomes
    genes = packed.node_counts(rows)[0]
    single = isinstance(behaviour, (gp.PrimitiveTree, str))
    return outcomes, (genes[0] if single else genes)


def tally(
    behaviour,
    arena,
    rules: Rules = DEFAULT_RULES,
    seed: int = 0,
    battles: int = 1000,
    *,
    pset=None,
    selector=None,
    first_battle: int = 0,
    chunk: int = 50_000,
    progress: Callable[[int], object] | None = None,
) -> Tally:
    """Like :func:`play`, but return only the :class:`~soldier_deap.scores.Tally`.

    Per-battle arrays live one chunk at a time, so memory stays flat however
    many battles are played; the tally equals ``Tally.from_outcomes(play(...))``.
    """
    packed = prepare([behaviour], arena, rules, pset=pset, selectors=[selector])
    total = Tally.empty()
    for outcomes, _ in _played_chunks(packed, arena, rules, seed, battles, first_battle, chunk,
                                      progress):  # fmt: skip
        total = total + Tally.from_outcomes(outcomes, rules)
    return total


def play_many(
    behaviours: Sequence,
    arena,
    rules: Rules = DEFAULT_RULES,
    seed: int = 0,
    battles: int = 120,
    *,
    pset=None,
    selectors: Sequence | None = None,
    first_battle: int = 0,
) -> list[Outcomes]:
    """Play many behaviours on the same battles (common random numbers), in one kernel call.

    Args:
        behaviours: A sequence of behaviours, each as :func:`play` takes it.
        arena: As for :func:`play`.
        rules: As for :func:`play`.
        seed: As for :func:`play`.
        battles: Battles per behaviour, the same indices for all.
        pset: As for :func:`play`.
        selectors: ``None``, or one selector (or ``None``) per behaviour.
        first_battle: As for :func:`play`.

    Returns:
        One :class:`~soldier_deap.records.Outcomes` of ``battles`` battles per
        behaviour, in order; each equals ``play(behaviour, ...)`` of the same battles.
    """
    battles = _check_count("battles", battles, 0)
    first_battle = _check_count("first_battle", first_battle, 0)
    behaviours = list(behaviours)
    if not behaviours:
        return []
    packed = prepare(behaviours, arena, rules, pset=pset, selectors=selectors)
    out, _ = run_pack(packed, arena, rules, seed, first_battle, battles)
    return [
        _outcomes(out[i * battles : (i + 1) * battles], first_battle, battles)
        for i in range(len(behaviours))
    ]


def tallies_of_out(out, individuals, battles, rules: Rules = DEFAULT_RULES) -> list[Tally]:
    """One :class:`~soldier_deap.scores.Tally` per individual of a :func:`run_pack` output.

    ``out`` is ``int16 [individuals * battles, 5]``, individual-major. Each tally
    equals ``Tally.from_outcomes`` of that individual's battles, counted for
    all individuals at once.
    """
    whole = _outcomes(out, 0, individuals * battles)
    shape = (individuals, battles)
    win, loss = whole.win.reshape(shape), whole.loss.reshape(shape)
    given, taken = whole.hits_given.reshape(shape), whole.hits_taken.reshape(shape)
    columns = {
        "found": np.count_nonzero(whole.found.reshape(shape), axis=1),
        "wins": np.count_nonzero(win, axis=1),
        "perfect": np.count_nonzero(win & (taken == 0), axis=1),
        "losses": np.count_nonzero(loss, axis=1),
        "draws": np.count_nonzero(~win & ~loss, axis=1),
        "hits_given_any": np.count_nonzero(given > 0, axis=1),
        "hits_taken_any": np.count_nonzero(taken > 0, axis=1),
        "steps_sum": whole.steps.reshape(shape).sum(axis=1, dtype=np.int64),
        "points_twentieths": scores.battle_point_units(whole, rules).reshape(shape).sum(axis=1),
    }
    names = list(columns)
    rows = zip(*(columns[name].tolist() for name in names), strict=True)
    return [Tally(n=battles, **dict(zip(names, row, strict=True))) for row in rows]


def evaluate_pack(packed: Pack, arena, rules: Rules, seed: int, first_battle: int, battles: int,
                  *, cases: bool | str = False):  # fmt: skip
    """Play battles ``first_battle ..`` of every individual of ``packed``, scored.

    Returns ``(tallies, case_scores)``: a list of one
    :class:`~soldier_deap.scores.Tally` per individual, equal to
    ``Tally.from_outcomes`` of its :func:`play_many` outcomes, and ``None`` or
    (with ``cases``) ``int8 [individuals, battles * k]`` (``k`` cases a battle) of
    :func:`soldier_deap.cases.case_scores`: ``cases`` is a name of
    :data:`soldier_deap.cases.CASE_LEVELS`, or ``True`` for ``"staged"``.
    """
    battles = _check_count("battles", battles, 0)
    first_battle = _check_count("first_battle", first_battle, 0)
    individuals = len(packed.gene_start) - 1
    out, _ = run_pack(packed, arena, rules, seed, first_battle, battles)
    tallies = tallies_of_out(out, individuals, battles, rules)
    if not cases:
        return tallies, None
    whole = _outcomes(out, first_battle, individuals * battles)
    # a level may give a battle more than one case (scores.approach_cases)
    return tallies, scores.case_scores(whole, cases).reshape(individuals, -1)
