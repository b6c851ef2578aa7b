"""The loop statistics the nodes report on /diagnostics: the answer-time histogram."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ywagon_common.loop_statistics import ANSWER_BINS_PER_PERIOD, Histogram, LoopStatistics

PERIOD = 420e-6


def test_histogram_quantiles_are_upper_bin_edges():
    histogram = Histogram(10e-6, 10)
    for value in (1e-6, 12e-6, 15e-6, 31e-6):
        histogram.add(value)
    assert histogram.total == 4
    assert histogram.quantile(0.25) == pytest.approx(10e-6)  # 1 us: bin [0, 10)
    assert histogram.quantile(0.5) == pytest.approx(20e-6)  # 12 and 15 us: bin [10, 20)
    assert histogram.quantile(1.0) == pytest.approx(40e-6)  # 31 us: bin [30, 40)
    assert histogram.at_or_above(20e-6) == 1
    assert histogram.at_or_above(10e-6) == 3


def test_histogram_last_bin_takes_what_is_beyond_it():
    histogram = Histogram(10e-6, 4)
    histogram.add(1.0)
    assert histogram.counts == [0, 0, 0, 1]
    assert histogram.quantile(0.99) == pytest.approx(40e-6)


def test_empty_histogram_has_no_quantile():
    assert math.isnan(Histogram(10e-6, 4).quantile(0.5))


@given(st.lists(st.floats(min_value=0.0, max_value=2 * PERIOD), min_size=1, max_size=200))
def test_histogram_quantile_bounds_the_sorted_values(values):
    """The p-quantile bin's upper edge is at least the true quantile and less than one bin
    above it."""
    width = PERIOD / ANSWER_BINS_PER_PERIOD
    histogram = Histogram(width, 3 * ANSWER_BINS_PER_PERIOD)
    for value in values:
        histogram.add(value)
    ordered = sorted(values)
    for fraction in (0.5, 0.99):
        true = ordered[math.ceil(fraction * len(ordered)) - 1]
        found = histogram.quantile(fraction)
        assert true <= found + 1e-15
        assert found <= true + width + 1e-15


def test_answer_figures_appear_once_a_loop_has_answers():
    statistics = LoopStatistics(PERIOD)
    assert 'answer_time_p50_us' not in statistics.report()  # the servo's loop: none
    for microseconds in (100, 120, 150, 250):
        statistics.answer_time.add(microseconds * 1e-6)
    report = statistics.report()
    assert report['answer_time_p50_us'] == pytest.approx(126.0)  # 120 us: bin [115.5, 126)
    assert report['answer_time_p99_us'] == pytest.approx(252.0)  # 250 us: bin [241.5, 252)
    assert report['answers_over_half_period'] == 1  # 250 us >= 210 us
    assert statistics.report()['answers_over_half_period'] == 1  # cumulative, not reset
