"""Parent selection for a noisy, deceptive fitness made of many battles.

The paper selects by tournaments of two on one staged number. This module
adds what issue 13's study tried, as DEAP-style selection functions
``sel*(individuals, k, ...) -> list`` that draw from the global ``random``
(the loop loads the run's own random state into it), and the registry
:data:`SELECTIONS` that :func:`register_selection` puts into a toolbox:

- ``tournament``: DEAP's ``selTournament`` (size ``GPConfig.tournament``).
- ``double``: DEAP's ``selDoubleTournament``, fitness tournaments of size
  ``tournament`` whose winners meet in size tournaments (parsimony 1.4): bloat
  control without a hard wall.
- ``lexicase``: lexicase selection over the generation's battles
  (:func:`selLexicase`): each parent is the survivor of the battles taken in
  a random order, keeping at each the individuals with the best case score
  (:func:`soldier_deap.cases.case_scores`). Its ``ties`` (:data:`TIES`)
  say which of the individuals that tie on every battle is picked: any
  (``random``, the textbook algorithm) or one of the smallest
  (``smallest``: bloat control that costs the search nothing, since the
  individuals it chooses among behaved the same on every battle).
"""

import operator
import random

import numpy as np
from deap import tools

from soldier_deap.engine.jit import njit

TIES = ("random", "smallest")
"""How :func:`selLexicase` picks among the individuals left tied on every battle."""


def selLexicase(individuals, k, ties="random"):  # noqa: N802 - DEAP's naming
    """Select ``k`` individuals by lexicase selection over their battles.

    Every individual carries ``cases``, ``int8[B]``, one score a battle, all on
    the same ``B`` battles (the generation's). For each pick the battles are
    shuffled; the candidates (at first all) are cut, battle by battle, to
    those with that battle's best score, until one is left or the battles run
    out; a survivor is picked at random (``ties="random"``) or at random
    among the survivors of the fewest nodes (``ties="smallest"``). Draws from
    the global ``random``.

    Args:
        individuals: A list of evaluated individuals with ``cases``: programs
            (their ``len`` is their size for ``ties="smallest"``) or contextual
            individuals (lists of genes with a ``tree`` each: the genes' nodes).
        k: How many to select (with replacement).
        ties: A name of :data:`TIES`.

    Returns:
        A list of ``k`` of the ``individuals`` (the same objects).
    """
    return lexicase_picker(individuals, ties)(k)


def lexicase_picker(individuals, ties="random"):
    """``pick(k) -> list``: :func:`selLexicase` of ``individuals``, grouped once.

    ``pick(k)`` makes the same draws and returns the same individuals as
    ``selLexicase(individuals, k, ties)`` would at that moment; a breeding
    loop that asks for one or two parents at a time from a population it does
    not change makes one picker for it (grouping the individuals' case rows
    is most of a call's time). Arguments as for :func:`selLexicase`.
    """
    if not individuals:
        raise ValueError("selLexicase needs individuals to select from")
    _check_ties(ties)
    members, rows = _distinct_rows(individuals)
    pools, sizes = _pools(individuals, members, ties)

    def pick(k):
        survivors, picks = _draws(rows, sizes, int(k))
        if np.any(survivors < 0):  # distinct rows cannot tie on every battle
            raise AssertionError("lexicase: distinct case rows tied on every battle")
        return [individuals[int(pools[s][p])] for s, p in zip(survivors, picks, strict=True)]

    return pick


def _check_ties(ties):
    if ties not in TIES:
        raise ValueError(f"unknown lexicase ties {ties!r}; known: {', '.join(TIES)}")


# Each pick shuffles the battles with ``random.shuffle`` and draws its survivor with
# ``random.randrange``: in Python that was most of a strong-preset generation's
# selection. The kernel below makes exactly those draws from the same Mersenne Twister
# words: CPython's ``getrandbits(k)`` is, for ``k <= 32``, one 32-bit word shifted
# right by ``32 - k`` (``_randbelow`` rejects and draws again), and for ``k = 32 * n``
# the next ``n`` words, the first the least significant. The global state is then put
# back and moved on by the words used, so runs keep every draw of the textbook
# algorithm.
def _draws(rows, sizes, k):
    """``(survivor row, index in its group)``, ``int64[k]`` each, from the global ``random``."""
    state = random.getstate()
    count = k * (2 * rows.shape[1] + 8) + 64
    while True:
        bits = random.getrandbits(32 * count).to_bytes(4 * count, "little")
        words = np.frombuffer(bits, dtype="<u4").astype(np.int64)
        survivors, picks, used = _lexicase_kernel(rows, sizes, k, words)
        random.setstate(state)
        if used >= 0:
            break
        count *= 2  # rejections ran past the words drawn: draw more, the same ones first
    if used:
        random.getrandbits(32 * used)
    return survivors, picks


@njit
def _below(n, words, at):
    # CPython's _randbelow_with_getrandbits(n) on words[at:]: (value, next at), at -1 if
    # the words ran out
    bits = 0
    while (1 << bits) <= n:
        bits += 1
    while at < words.shape[0]:
        r = words[at] >> (32 - bits)
        at += 1
        if r < n:
            return r, at
    return 0, -1


@njit
def _lexicase_kernel(rows, sizes, k, words):
    # rows: int8[R, B] distinct case rows; sizes: int64[R] each row's group size;
    # words: uint64[W] Mersenne Twister outputs. Returns (survivor int64[k], pick
    # int64[k], words used or -1): random.shuffle of one order of the battles per pick,
    # then random.randrange(group size)
    battles = rows.shape[1]
    order = np.arange(battles)
    scratch = np.empty(rows.shape[0], dtype=np.int64)
    survivors = np.empty(k, dtype=np.int64)
    picks = np.empty(k, dtype=np.int64)
    at = 0
    for pick in range(k):
        for i in range(battles - 1, 0, -1):
            j, at = _below(i + 1, words, at)
            if at < 0:
                return survivors, picks, -1
            order[i], order[j] = order[j], order[i]
        survivor = _survivor(rows, order, scratch)
        survivors[pick] = survivor
        if survivor < 0:
            picks[pick] = 0
            continue
        picks[pick], at = _below(sizes[survivor], words, at)
        if at < 0:
            return survivors, picks, -1
    return survivors, picks, at


@njit
def _survivor(rows, order, candidates):
    # rows: int8[R, B] distinct case rows; order: int64[B] the battles in the
    # order of this pick; candidates: int64[R] scratch. Returns the row left
    # after cutting to each battle's best in turn (-1 if several are left).
    n = rows.shape[0]
    for j in range(n):
        candidates[j] = j
    for case in order:
        if n == 1:
            break
        best = rows[candidates[0], case]
        for j in range(1, n):
            best = max(best, rows[candidates[j], case])
        kept = 0
        for j in range(n):
            if rows[candidates[j], case] == best:
                candidates[kept] = candidates[j]
                kept += 1
        n = kept
    return candidates[0] if n == 1 else -1


def _distinct_rows(individuals):
    # Filter distinct rows, not individuals: a population holds many copies of a
    # program, and copies survive every battle together. The draws are those of
    # the textbook algorithm (a survivor drawn among the individuals, in order).
    # (grouped by their bytes: np.unique(axis=0) compares structured views, and a
    # Ctrl-C inside such a comparison comes out of numpy as a TypeError)
    #
    # A breeding loop asks for one or two parents at a time from the same
    # population, so the grouping of the last population asked about is kept:
    # it was two thirds of a generation's time. The key is the identity of each
    # individual's cases (arrays an evaluation replaces, never changes); the
    # cache holds them, so their ids cannot be reused meanwhile.
    arrays = list(map(_CASES, individuals))
    last = _LAST.get("arrays")
    # identity, not equality: the ``smallest`` pools depend on the individuals too
    if last is None or len(last) != len(arrays) or any(map(operator.is_not, last, arrays)):
        cases = np.stack([np.asarray(a, dtype=np.int8) for a in arrays])
        groups = {}
        for i, row in enumerate(cases):
            groups.setdefault(row.tobytes(), []).append(i)
        members = [np.asarray(group) for group in groups.values()]
        rows = cases[[group[0] for group in members]]
        _LAST.clear()
        _LAST.update(arrays=arrays, members=members, rows=rows)
    return _LAST["members"], _LAST["rows"]


_LAST = {}
_CASES = operator.attrgetter("cases")


def _size(individual):
    # nodes: of the program, or of all the genes of a contextual individual
    if isinstance(individual, list) and individual and hasattr(individual[0], "tree"):
        return sum(len(gene.tree) for gene in individual)
    return len(individual)


def _pools(individuals, members, ties):
    # Each distinct row's individuals a survivor is drawn from (all, or the smallest),
    # and their counts; kept with the grouping, which _distinct_rows clears.
    key = ("pools", ties)
    if key not in _LAST:
        pools = members
        if ties == "smallest":
            pools = []
            for group in members:
                sizes = np.fromiter((_size(individuals[int(i)]) for i in group), np.int64)
                pools.append(group[sizes == sizes.min()])
        _LAST[key] = pools, np.fromiter(map(len, pools), np.int64, len(pools))
    return _LAST[key]


SELECTIONS = ("tournament", "double", "lexicase")
"""The names of the parent selections a run can use (``GPConfig.selection``)."""

PARSIMONY_SIZE = 1.4
"""The size tournament of ``double`` (Luke and Panait's recommended 1.4)."""


def needs_cases(name):
    """Whether selection ``name`` needs each battle's case score (``EvalSpec.cases``)."""
    return name == "lexicase"


def register_selection(toolbox, name, tournament, ties="random"):
    """Register ``toolbox.select`` as selection ``name`` (one of :data:`SELECTIONS`).

    ``tournament`` is the fitness tournament's size (``tournament``, ``double``);
    ``ties`` is how ``lexicase`` picks among individuals tied on every battle
    (:data:`TIES`).
    """
    if name == "tournament":
        toolbox.register("select", tools.selTournament, tournsize=tournament)
    elif name == "double":
        toolbox.register(
            "select",
            tools.selDoubleTournament,
            fitness_size=tournament,
            parsimony_size=PARSIMONY_SIZE,
            fitness_first=True,
        )
    elif name == "lexicase":
        _check_ties(ties)
        toolbox.register("select", selLexicase, ties=ties)
    else:
        raise ValueError(f"unknown selection {name!r}; known: {', '.join(SELECTIONS)}")
    return toolbox
