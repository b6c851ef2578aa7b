"""The benchmark's pure-core loop (benchmarks/benchmark.py (c)) still runs against the
cores' step API: the benchmark is not part of the suite, so a changed signature would
otherwise surface only when someone measures.  Nothing here is timed."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCHMARK = Path(__file__).resolve().parents[2] / 'benchmarks' / 'benchmark.py'


def test_the_pure_loop_runs_a_move_on_the_cores():
    spec = importlib.util.spec_from_file_location('benchmark', BENCHMARK)
    assert spec is not None and spec.loader is not None
    benchmark = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(benchmark)
    found = benchmark.core_step_times(steps=2000)  # the move starts at step 10
    assert found['steps'] == 2000
    assert set(found['servo_update_us']) == set(found['plant_update_us'])
    assert found['servo_update_us']['max'] >= found['servo_update_us']['mean'] > 0.0
