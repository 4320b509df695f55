"""Intervals and tests of lwprfq.reporting.stats, against closed forms computed here."""

import math

import numpy as np
import pytest

from lwprfq.reporting.stats import (
    fisher_p,
    interval_text,
    mean_interval,
    median_interval,
    number_text,
    proportion_interval,
)


def test_clopper_pearson_at_the_edges_has_its_closed_form():
    # with 0 (or n) successes of n the exact interval is [0, 1 - (alpha/2)^(1/n)]
    low, high = proportion_interval(0, 10)
    assert low == 0.0 and high == pytest.approx(1 - 0.025 ** (1 / 10))
    low, high = proportion_interval(10, 10)
    assert high == 1.0 and low == pytest.approx(0.025 ** (1 / 10))
    assert all(math.isnan(v) for v in proportion_interval(0, 0))


def test_fisher_exact_p_value_is_the_hypergeometric_sum():
    # 9 of 10 against 0 of 10: the two-sided p sums the tables at least as extreme
    p = fisher_p(9, 10, 0, 10)
    total = math.comb(20, 9)
    extreme = sum(math.comb(10, k) * math.comb(10, 9 - k) for k in (0, 9))
    assert p == pytest.approx(extreme / total)
    assert fisher_p(4, 10, 4, 10) == 1.0


def test_t_interval_matches_the_formula_and_is_cut_at_the_bounds():
    x = np.array([1.0, 2.0, 3.0, 10.0])
    low, high = mean_interval(x)
    half = 3.182446305284263 * x.std(ddof=1) / 2  # t_{0.975, 3} * s / sqrt(4)
    assert (low, high) == pytest.approx((x.mean() - half, x.mean() + half))
    assert mean_interval(x, bounds=(0, 5)) == (0.0, 5.0)
    assert mean_interval([7.0, 7.0, 7.0]) == (7.0, 7.0)
    assert all(math.isnan(v) for v in mean_interval([1.0, np.nan]))


def test_bootstrap_interval_of_the_median_is_reproducible_and_covers_it():
    x = np.random.default_rng(0).lognormal(size=16)
    a, b = median_interval(x), median_interval(x)
    assert a == b and a[0] <= np.median(x) <= a[1]


@pytest.mark.parametrize("value, text", [(1023.75, "1024"), (2994.0, "2994"), (53.36, "53.4"), (0.003061, "0.00306"),
                                         (4.0, "4"), (1.234e-6, "1.23e-06"), (float("nan"), "nan")])
def test_numbers_print_plainly(value, text):
    assert number_text(value) == text


def test_interval_text():
    assert interval_text(0.12155, 0.7376) == "[0.122, 0.738]"
    assert interval_text(float("nan"), 1.0) == "-"
