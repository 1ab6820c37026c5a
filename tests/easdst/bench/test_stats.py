"""Bootstrap intervals, Wilcoxon signed-rank tests and Holm's correction (easdst.bench.stats)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import wilcoxon

from easdst.bench.stats import TOO_FEW, PairedTest, bootstrap_mean, holm, wilcoxon_paired

VALUES = [3.1, 4.7, 2.2, 5.9, 4.4, 3.8, 6.1, 2.9]


def test_the_bootstrap_interval_covers_the_mean_and_lies_inside_the_data_range():
    iv = bootstrap_mean(VALUES)
    assert iv.mean == pytest.approx(np.mean(VALUES))
    assert min(VALUES) <= iv.low < iv.mean < iv.high <= max(VALUES)
    assert iv.n == len(VALUES)


def test_the_same_seed_gives_the_same_interval_and_another_seed_another():
    a, b = bootstrap_mean(VALUES, seed=1), bootstrap_mean(VALUES, seed=1)
    assert (a.low, a.high) == (b.low, b.high)
    c = bootstrap_mean(VALUES, seed=2)
    assert (c.low, c.high) != (a.low, a.high)


def test_the_bootstrap_is_the_percentile_method_on_numpy_resamples():
    arr = np.asarray(VALUES)
    rng = np.random.default_rng(7)
    means = arr[rng.integers(0, arr.size, size=(500, arr.size))].mean(axis=1)
    low, high = np.quantile(means, [0.025, 0.975])
    iv = bootstrap_mean(VALUES, b=500, seed=7)
    assert (iv.low, iv.high) == (pytest.approx(low), pytest.approx(high))


def test_a_wider_level_gives_a_wider_interval_and_missing_values_are_dropped():
    narrow = bootstrap_mean(VALUES, level=0.5)
    wide = bootstrap_mean(VALUES, level=0.99)
    assert wide.low < narrow.low and wide.high > narrow.high
    assert bootstrap_mean([*VALUES, None, math.nan, math.inf]).n == len(VALUES)
    empty = bootstrap_mean([None, math.nan])
    assert empty.n == 0 and math.isnan(empty.mean) and empty.text() == "n/a"


def test_an_interval_above_zero_excludes_it_in_that_direction():
    assert bootstrap_mean([1.0, 2.0, 3.0, 2.5, 1.5]).excludes_zero() == "above"
    assert bootstrap_mean([-1.0, -2.0, -3.0, -2.5, -1.5]).excludes_zero() == "below"
    assert bootstrap_mean([-1.0, 1.0, -2.0, 2.0, 0.5]).excludes_zero() is None


def test_wilcoxon_matches_scipy_on_fixed_data_with_pratt_zero_handling():
    a = [10.0, 12.0, 9.5, 14.0, 11.0, 13.0, 10.0, 12.5]
    b = [9.0, 12.0, 9.0, 12.0, 10.5, 11.0, 10.5, 11.0]
    test = wilcoxon_paired(a, b, names=("X", "Y"))
    ref = wilcoxon(np.subtract(a, b), zero_method="pratt")
    assert (test.a, test.b, test.n) == ("X", "Y", 8)
    assert test.statistic == pytest.approx(ref.statistic)
    assert test.p == pytest.approx(ref.pvalue)
    assert test.median_diff > 0


def test_a_one_sided_test_halves_the_exact_p_in_the_claimed_direction():
    a = [5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
    b = [4.0, 4.5, 6.5, 6.0, 8.9, 7.0]
    two = wilcoxon_paired(a, b)
    greater = wilcoxon_paired(a, b, alternative="greater")
    less = wilcoxon_paired(a, b, alternative="less")
    assert two.p == pytest.approx(2 / 2**6)  # exact: all six differences positive
    assert greater.p == pytest.approx(1 / 2**6)
    assert less.p == pytest.approx(1.0)


def test_fewer_than_five_instances_are_refused_without_a_p_value():
    test = wilcoxon_paired([1.0, 2.0, 3.0, 4.0, None], [0.0, 1.0, 2.0, 3.0, 1.0])
    assert test.n == 4 and test.p is None and test.note == TOO_FEW and not test.tested


def test_identical_methods_are_not_tested():
    test = wilcoxon_paired([1.0] * 6, [1.0] * 6)
    assert test.p is None and "zero" in test.note


def test_holm_adjusts_step_down_and_skips_tests_without_p():
    def t(p):
        return PairedTest("a", "b", 10, 1.0, p, 0.0)

    out = holm([t(0.01), t(0.04), t(None), t(0.03)])
    # sorted 0.01, 0.03, 0.04 with m = 3: 0.03, max(0.03, 0.06), max(0.06, 0.04)
    assert [o.p_holm for o in out] == [
        pytest.approx(0.03),
        pytest.approx(0.06),
        None,
        pytest.approx(0.06),
    ]
    assert holm([t(0.9), t(0.8)])[0].p_holm == 1.0
