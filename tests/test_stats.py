import itertools
import math

import numpy as np
import pytest

from soldier_deap.reproduce.stats import (
    a12_magnitude,
    holm,
    mann_whitney_u,
    midranks,
    u_statistic,
    vargha_delaney_a12,
)


def brute_force_p(x, y):
    """Two-sided exact p by listing every split of the pooled values (no shortcuts)."""
    pooled = list(x) + list(y)
    observed = u_statistic(x, y)
    below = above = total = 0
    for chosen in itertools.combinations(range(len(pooled)), len(x)):
        rest = [pooled[i] for i in range(len(pooled)) if i not in chosen]
        u = u_statistic([pooled[i] for i in chosen], rest)
        below += u <= observed + 1e-9
        above += u >= observed - 1e-9
        total += 1
    return min(1.0, 2 * min(below, above) / total)


def test_the_briefs_hand_computed_example():
    assert mann_whitney_u([1, 2, 3], [4, 5, 6]) == (0.0, pytest.approx(0.1))
    assert mann_whitney_u([4, 5, 6], [1, 2, 3]) == (9.0, pytest.approx(0.1))
    assert vargha_delaney_a12([1, 2, 3], [4, 5, 6]) == 0.0
    assert vargha_delaney_a12([4, 5, 6], [1, 2, 3]) == 1.0
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])


def test_known_values_of_the_textbook_example():
    # The example of scipy.stats.mannwhitneyu's documentation.
    males, females = [19, 22, 16, 29, 24], [20, 11, 17, 12]
    assert mann_whitney_u(males, females) == (17.0, pytest.approx(1 / 9))
    u, p = mann_whitney_u(males, females, exact=False)
    assert u == 17.0 and p == pytest.approx(0.11134688653314041, rel=1e-9)
    # 3 against 3, fully separated, normal approximation by hand:
    # sigma^2 = 9 * 7 / 12, z = (4.5 - 0.5) / sigma.
    z = 4.0 / math.sqrt(9 * 7 / 12)
    assert mann_whitney_u([1, 2, 3], [4, 5, 6], exact=False)[1] == pytest.approx(
        math.erfc(z / math.sqrt(2))
    )


def test_full_separation_gives_two_over_the_number_of_splits():
    for n1, n2 in [(2, 2), (3, 4), (4, 4), (5, 3), (10, 10)]:
        u, p = mann_whitney_u(range(n1), range(100, 100 + n2))
        assert u == 0.0
        assert p == pytest.approx(2 / math.comb(n1 + n2, n1))


@pytest.mark.parametrize(
    "x, y",
    [
        ([1, 1, 2], [2, 3, 3, 3]),
        ([0.5, 0.5, 0.5], [0.5, 0.7, 0.2]),
        ([1, 2, 2, 4], [2, 3, 4]),
        ([3, 1, 4, 1, 5], [9, 2, 6, 5, 3]),
        ([0.7, 0.74, 0.7], [0.74, 0.74, 0.71]),
    ],
)
def test_the_exact_p_with_ties_is_the_enumeration_over_the_actual_ranks(x, y):
    u, p = mann_whitney_u(x, y)
    assert u == u_statistic(x, y)
    assert p == pytest.approx(brute_force_p(x, y))
    assert mann_whitney_u(y, x)[1] == pytest.approx(p)  # symmetric in the samples
    assert mann_whitney_u(y, x)[0] == len(x) * len(y) - u


def test_identical_samples_and_all_equal_values():
    assert mann_whitney_u([1, 2, 3], [1, 2, 3]) == (4.5, 1.0)
    assert mann_whitney_u([2, 2], [2, 2, 2]) == (3.0, 1.0)
    assert mann_whitney_u([2, 2], [2, 2, 2], exact=False) == (3.0, 1.0)
    assert vargha_delaney_a12([2, 2], [2, 2, 2]) == 0.5


def test_large_samples_use_the_normal_approximation_close_to_the_exact_value():
    rng = np.random.default_rng(5)
    x, y = rng.normal(0, 1, 20), rng.normal(0.8, 1, 20)  # 400 pairs: still exact
    exact = mann_whitney_u(x, y)[1]
    assert mann_whitney_u(x, y, exact=False)[1] == pytest.approx(exact, rel=0.1)
    big_x, big_y = np.arange(30.0), np.arange(30.0) + 12  # 900 pairs: normal
    assert mann_whitney_u(big_x, big_y) == mann_whitney_u(big_x, big_y, exact=False)
    assert mann_whitney_u(big_x, big_y)[1] < 0.01


def test_u_and_a12_count_pairs():
    x, y = [0.6, 0.7, 0.7], [0.7, 0.5]
    # pairs x > y: (0.6, 0.5), (0.7, 0.5) twice = 3; ties (0.7, 0.7) twice = 1
    assert u_statistic(x, y) == 4.0
    assert vargha_delaney_a12(x, y) == pytest.approx(4 / 6)
    assert midranks([3, 1, 3, 2]).tolist() == [3.5, 1.0, 3.5, 2.0]


def test_holm_keeps_the_order_and_caps_at_one():
    assert holm([]) == []
    assert holm([0.2]) == [0.2]
    assert holm([0.5, 0.4, 0.01]) == pytest.approx([0.8, 0.8, 0.03])
    assert holm([0.04, 0.04]) == pytest.approx([0.08, 0.08])
    with pytest.raises(ValueError):
        holm([0.5, 1.5])


def test_bad_samples_are_refused():
    with pytest.raises(ValueError, match="both samples"):
        mann_whitney_u([], [1.0])
    with pytest.raises(ValueError, match="finite"):
        vargha_delaney_a12([float("nan")], [1.0])
    with pytest.raises(ValueError, match="too large"):
        mann_whitney_u(range(40), range(100, 140), exact=True)


def test_a12_magnitudes():
    assert [a12_magnitude(v) for v in (0.5, 0.6, 0.3, 0.1)] == [
        "negligible",
        "small",
        "medium",
        "large",
    ]
