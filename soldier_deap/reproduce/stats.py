"""Rank statistics for comparing runs: Mann-Whitney U, Vargha-Delaney A12, Holm.

numpy only (the project keeps its dependencies few). Used by the paper's
tables (``experiments/paper_tables.py``) to compare the success rates of the
runs of two techniques::

    u, p = mann_whitney_u(ours, stack)       # two-sided
    a12 = vargha_delaney_a12(ours, stack)    # P(ours > stack) + P(tie) / 2
    adjusted = holm([p1, p2, p3])            # family-wise error over comparisons

With few runs the exact test is coarse: with 3 runs against 3 the smallest
two-sided p-value is ``2 / C(6, 3) = 0.1``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

EXACT_LIMIT = 400
""":func:`mann_whitney_u` is exact when ``len(x) * len(y) <= EXACT_LIMIT``."""


def _samples(x: Sequence[float], y: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    a = np.asarray(x, dtype=float).ravel()
    b = np.asarray(y, dtype=float).ravel()
    if a.size == 0 or b.size == 0:
        raise ValueError(f"both samples need values, got sizes {a.size} and {b.size}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError("samples must be finite numbers")
    return a, b


def midranks(values: Sequence[float]) -> np.ndarray:
    """Return the ranks (1-based) of ``values``, ties sharing their mean rank."""
    v = np.asarray(values, dtype=float).ravel()
    order = np.argsort(v, kind="mergesort")
    ranks = np.empty(v.size)
    i = 0
    while i < v.size:
        j = i
        while j + 1 < v.size and v[order[j + 1]] == v[order[i]]:
            j += 1
        ranks[order[i : j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def u_statistic(x: Sequence[float], y: Sequence[float]) -> float:
    """Return Mann-Whitney ``U`` of ``x``: pairs with ``x > y``, plus half the ties."""
    a, b = _samples(x, y)
    ranks = midranks(np.concatenate([a, b]))
    return float(ranks[: a.size].sum() - a.size * (a.size + 1) / 2)


def _rank_sum_counts(doubled: np.ndarray, n1: int) -> np.ndarray:
    """Count the ``n1``-subsets of ``doubled`` (integer ranks) by their sum.

    Exactly what enumerating every assignment of the pooled ranks to the first
    sample gives, computed by dynamic programming (subset-sum counting).
    """
    total = int(doubled.sum())
    counts = np.zeros((n1 + 1, total + 1), dtype=np.int64)
    counts[0, 0] = 1
    for i, r in enumerate(int(d) for d in doubled):
        for k in range(min(i + 1, n1), 0, -1):
            counts[k, r:] += counts[k - 1, : total + 1 - r]
    return counts[n1]


def mann_whitney_u(
    x: Sequence[float], y: Sequence[float], exact: bool | None = None
) -> tuple[float, float]:
    """Return ``(U, p)`` of the two-sided Mann-Whitney U (Wilcoxon rank-sum) test.

    ``U`` counts the pairs in which ``x`` beats ``y`` (ties count one half).
    The exact p-value (when ``exact`` is true, or by default when
    ``len(x) * len(y) <= EXACT_LIMIT``) is ``2 * min(P(U' <= U), P(U' >= U))``
    (at most 1) over all ways of splitting the pooled midranks into samples of
    the two sizes, so ties are handled exactly. Otherwise it uses the normal
    approximation with the tie-corrected variance and a continuity correction
    of 1/2.

    Args:
        x: The first sample (at least one finite number).
        y: The second sample.
        exact: Force the exact (``True``) or the normal (``False``) p-value.

    Returns:
        ``(U, p)``: floats, ``0 <= U <= len(x) * len(y)``, ``0 < p <= 1``.

    Raises:
        ValueError: If a sample is empty or holds a non-finite value, or if
            an exact test is forced on samples too large to enumerate.
    """
    a, b = _samples(x, y)
    n1, n2 = a.size, b.size
    n = n1 + n2
    ranks = midranks(np.concatenate([a, b]))
    u = float(ranks[:n1].sum() - n1 * (n1 + 1) / 2)
    if exact is None:
        exact = n1 * n2 <= EXACT_LIMIT
    if exact:
        doubled = np.rint(2 * ranks).astype(np.int64)  # midranks are halves: exact integers
        if n1 > n2:  # count subsets of the smaller sample: the same p, smaller numbers
            doubled, n1 = np.concatenate([doubled[n1:], doubled[:n1]]), n2
        if math.comb(n, n1) >= 2**62:
            raise ValueError(f"samples of {a.size} and {b.size} are too large for the exact test")
        counts = _rank_sum_counts(doubled, n1)
        observed = int(doubled[:n1].sum())
        below = int(counts[: observed + 1].sum())
        above = int(counts[observed:].sum())
        p = 2 * min(below, above) / int(counts.sum())
        return u, min(1.0, p)
    _, tie_sizes = np.unique(ranks, return_counts=True)
    ties = float((tie_sizes.astype(float) ** 3 - tie_sizes).sum())
    variance = n1 * n2 / 12 * ((n + 1) - ties / (n * (n - 1)))
    if variance <= 0:  # every value equal
        return u, 1.0
    z = max(0.0, abs(u - n1 * n2 / 2) - 0.5) / math.sqrt(variance)
    return u, min(1.0, math.erfc(z / math.sqrt(2)))


def vargha_delaney_a12(x: Sequence[float], y: Sequence[float]) -> float:
    """Return Vargha and Delaney's A12: ``P(X > Y) + P(X = Y) / 2``.

    0.5 means no effect; by their guide, about 0.56, 0.64 and 0.71 (or the
    mirror values below 0.5) are small, medium and large effects.

    Raises:
        ValueError: If a sample is empty or holds a non-finite value.
    """
    a, b = _samples(x, y)
    greater = (a[:, None] > b[None, :]).sum()
    equal = (a[:, None] == b[None, :]).sum()
    return float((greater + 0.5 * equal) / (a.size * b.size))


def a12_magnitude(a12: float) -> str:
    """Return Vargha and Delaney's word for an A12: negligible, small, medium, large."""
    distance = abs(a12 - 0.5)
    if distance < 0.06:
        return "negligible"
    if distance < 0.14:
        return "small"
    if distance < 0.21:
        return "medium"
    return "large"


def holm(pvalues: Sequence[float]) -> list[float]:
    """Return Holm's step-down adjusted p-values, in the order given.

    The ``i``-th smallest of ``m`` p-values (``i`` from 0) is multiplied by
    ``m - i``; each adjusted value is then raised to the largest before it in
    that order (so they keep the order of the raw ones) and capped at 1.

    Raises:
        ValueError: If a p-value is outside [0, 1].
    """
    p = np.asarray(pvalues, dtype=float).ravel()
    if not ((p >= 0) & (p <= 1)).all():
        raise ValueError(f"p-values must lie in [0, 1], got {list(pvalues)}")
    m = p.size
    order = np.argsort(p, kind="mergesort")
    adjusted = np.empty(m)
    running = 0.0
    for i, index in enumerate(order):
        running = max(running, min(1.0, (m - i) * p[index]))
        adjusted[index] = running
    return adjusted.tolist()
