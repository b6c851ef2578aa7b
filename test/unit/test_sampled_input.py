"""The servo's slow-sensor input (ywagon_servo.sampled_input.SampledInput), no rclpy."""

from __future__ import annotations

import math

from ywagon_servo.sampled_input import SampledInput

MS = 1_000_000  # ns


def test_no_reading_is_none():
    """Before the first reading there is no such sensor."""
    readings = SampledInput(100 * MS)
    assert readings.value_at(5 * MS) is None and readings.newest is None


def test_a_reading_applies_after_its_stamp_not_at_it():
    """A reading stamped at s is used by instants after s, not by the instant s itself,
    whether or not it arrived before that step ran."""
    readings = SampledInput(100 * MS)
    readings.add(10 * MS, 7e5)
    assert readings.value_at(10 * MS) is None
    assert readings.value_at(10 * MS + 1) == 7e5
    readings.add(20 * MS, 6e5)
    assert readings.value_at(20 * MS) == 7e5
    assert readings.value_at(25 * MS) == 6e5


def test_readings_out_of_order_are_placed_by_stamp():
    """A late-arriving older reading does not replace a newer one."""
    readings = SampledInput(100 * MS)
    readings.add(20 * MS, 6e5)
    readings.add(10 * MS, 7e5)
    assert readings.newest == 6e5
    assert readings.value_at(15 * MS) == 7e5
    assert readings.value_at(30 * MS) == 6e5


def test_of_readings_at_one_instant_the_last_taken_counts():
    """Wall mode gives readings that arrive within one control step the same instant:
    the one that came last is the newest, whatever its value."""
    readings = SampledInput(100 * MS)
    readings.add(10 * MS, 7e5)
    readings.add(10 * MS, 5e5)
    assert readings.newest == 5e5 and readings.value_at(11 * MS) == 5e5
    readings.add(10 * MS, 6e5)
    assert readings.newest == 6e5 and readings.value_at(11 * MS) == 6e5


def test_a_reading_older_than_the_timeout_is_nan():
    """Readings that stop coming: NaN once the newest is older than the timeout."""
    readings = SampledInput(100 * MS)
    readings.add(10 * MS, 7e5)
    assert readings.value_at(110 * MS) == 7e5
    assert math.isnan(readings.value_at(110 * MS + 1))
