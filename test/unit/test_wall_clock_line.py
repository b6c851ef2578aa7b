"""The orchestrator's line on how a wall-clock run held the period."""

from __future__ import annotations

from tpsys_host.orchestrator import wall_clock_line


def test_the_line_gives_late_and_missed_periods_and_the_answer_time():
    results = {
        'first_step': 0,
        'last_step': 3999,
        'late_periods': 8,
        'missed_periods': 2,
        'diagnostics': {
            'ywagon plant: loop': {'answer_time_p50_us': '147.0', 'answer_time_p99_us': '525.0'}
        },
    }
    assert wall_clock_line(results, 420e-6) == (
        'wall clock: 8 of 4000 periods late (0.20 %), 2 missed by the servo; '
        'answer time p50 147 us, p99 525 us of the 420 us period'
    )


def test_without_an_answer_time_report_the_line_gives_the_periods_only():
    results = {'first_step': 10, 'last_step': 109, 'late_periods': 1, 'missed_periods': 0}
    assert wall_clock_line(results, 420e-6) == (
        'wall clock: 1 of 100 periods late (1.00 %), 0 missed by the servo'
    )


def test_without_records_there_is_no_line():
    assert wall_clock_line({'first_step': None, 'last_step': None}, 420e-6) == ''
