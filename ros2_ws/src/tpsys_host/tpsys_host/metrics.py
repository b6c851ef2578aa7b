"""The thesis's step and tracking metrics, computed from recorded signals (no rclpy).

Definitions (thesis Sec. 2.5.2, 6.1):

* overshoot: how far the measured position goes past the target after the reference
  has ended; undershoot: how far it is back toward where the wagon came from, after the
  reference has ended (the lag when the reference stops counts);
* settling time: from the end of the reference trajectory until the measured position
  stays within +-window (1 um) of the target;
* tracking errors: largest absolute and RMS value of reference minus actual position,
  velocity and acceleration while the reference moves; the velocity error at constant
  speed over the part of the move where the reference cruises.

Positions in m, times in s.  Quantities that cannot be computed are NaN.  Samples that
are NaN -- the periods a wall-clock servo missed -- are left out of every statistic.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

#: Slack on the settling window for float round-off of target and encoder positions, m.
WINDOW_SLACK = 1e-12


@dataclass(frozen=True)
class ErrorStatistic:
    """RMS and largest absolute value of an error signal (same unit as the signal)."""

    rms: float
    peak: float

    @classmethod
    def of(cls, error: np.ndarray) -> 'ErrorStatistic':
        """Statistic of an error array, its NaN entries left out; NaN when none is left."""
        error = _known(error)
        if error.size == 0:
            return cls(math.nan, math.nan)
        return cls(float(np.sqrt(np.mean(np.square(error)))), float(np.max(np.abs(error))))


@dataclass(frozen=True)
class MoveMetrics:
    """Metrics of one move (SI units: m, s, m/s, m/s^2, A)."""

    move_id: int
    start_position: float
    target_position: float
    reference_duration: float
    undershoot: float
    overshoot: float
    settling_time: float
    settled: bool
    position_error: ErrorStatistic
    velocity_error: ErrorStatistic
    acceleration_error: ErrorStatistic
    cruise_velocity_error: ErrorStatistic
    standstill_position_error: ErrorStatistic
    peak_current: float
    saturated_cycles: int

    def as_dict(self) -> dict:
        """Plain dict for JSON: nested statistics as dicts, NaN as None (JSON null)."""
        return _nan_to_none(asdict(self))


def _nan_to_none(value):
    if isinstance(value, dict):
        return {key: _nan_to_none(item) for key, item in value.items()}
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


@dataclass(frozen=True)
class MoveSignals:
    """Signals of one evaluation window, one entry per sample period.

    The window starts at the step the move starts and ends just before the next move
    starts; ``reference_end`` is the index of the first sample at which the reference
    rests at the target.  Velocity and acceleration are the actual (true) ones when the
    plant's truth is available, else the servo's estimate and NaN.
    """

    period: float
    reference_position: np.ndarray
    reference_velocity: np.ndarray
    reference_acceleration: np.ndarray
    measured_position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    current: np.ndarray
    saturated: np.ndarray
    reference_end: int


def _known(values: np.ndarray) -> np.ndarray:
    """The entries that are not NaN (the array itself when all are)."""
    missing = np.isnan(values)
    return values[~missing] if missing.any() else values


def settling_time(error: np.ndarray, window: float, period: float) -> tuple[float, bool]:
    """Time until |error| stays within window, from index 0; (NaN, False) if it never does.

    error: measured minus target from the end of the reference on, m.
    """
    outside = np.flatnonzero(np.abs(error) > window + WINDOW_SLACK)
    if outside.size == 0:
        return 0.0, True
    last = int(outside[-1])
    if last == error.size - 1:
        return math.nan, False
    return (last + 1) * period, True


def move_metrics(
    move_id: int,
    start_position: float,
    target_position: float,
    signals: MoveSignals,
    window: float = 1e-6,
) -> MoveMetrics:
    """All metrics of one move from its signals."""
    end = signals.reference_end
    direction = 1.0 if target_position >= start_position else -1.0
    after = signals.measured_position[end:] - target_position
    known = _known(after)
    overshoot = max(0.0, float(np.max(direction * known))) if known.size else math.nan
    undershoot = max(0.0, float(np.max(-direction * known))) if known.size else math.nan
    settle, settled = settling_time(after, window, signals.period)

    moving = slice(0, end)
    position_error = ErrorStatistic.of(
        signals.reference_position[moving] - signals.measured_position[moving]
    )
    velocity_error = ErrorStatistic.of(
        signals.reference_velocity[moving] - signals.velocity[moving]
    )
    acceleration_error = ErrorStatistic.of(
        signals.reference_acceleration[moving] - signals.acceleration[moving]
    )
    cruising = np.zeros(signals.reference_velocity.size, dtype=bool)
    cruising[moving] = (signals.reference_acceleration[moving] == 0.0) & (
        signals.reference_velocity[moving] != 0.0
    )
    cruise_velocity_error = ErrorStatistic.of(
        signals.reference_velocity[cruising] - signals.velocity[cruising]
    )
    standstill = ErrorStatistic.of(
        signals.reference_position[end:] - signals.measured_position[end:]
    )
    return MoveMetrics(
        move_id=move_id,
        start_position=start_position,
        target_position=target_position,
        reference_duration=end * signals.period,
        undershoot=undershoot,
        overshoot=overshoot,
        settling_time=settle,
        settled=settled,
        position_error=position_error,
        velocity_error=velocity_error,
        acceleration_error=acceleration_error,
        cruise_velocity_error=cruise_velocity_error,
        standstill_position_error=standstill,
        peak_current=float(np.max(np.abs(_known(signals.current))))
        if _known(signals.current).size
        else 0.0,
        saturated_cycles=int(np.count_nonzero(signals.saturated)),
    )


def format_table(metrics: list[MoveMetrics]) -> str:
    """The metrics as a fixed-width text table (um, ms, mm/s, m/s^2)."""
    header = (
        f"{'move':>4} {'from [m]':>9} {'to [m]':>9} {'under':>7} {'over':>7} "
        f"{'settle':>8} {'pos rms':>8} {'pos pk':>8} {'vel rms':>8} {'vel pk':>8} "
        f"{'acc rms':>8} {'I pk':>6}"
    )
    units = (
        f"{'':>4} {'':>9} {'':>9} {'[um]':>7} {'[um]':>7} {'[ms]':>8} {'[um]':>8} "
        f"{'[um]':>8} {'[mm/s]':>8} {'[mm/s]':>8} {'[m/s2]':>8} {'[A]':>6}"
    )
    lines = [header, units]
    for m in metrics:
        settle = f'{m.settling_time * 1e3:8.1f}' if m.settled else f"{'never':>8}"
        lines.append(
            f'{m.move_id:>4} {m.start_position:9.4f} {m.target_position:9.4f} '
            f'{m.undershoot * 1e6:7.2f} {m.overshoot * 1e6:7.2f} {settle} '
            f'{m.position_error.rms * 1e6:8.2f} {m.position_error.peak * 1e6:8.2f} '
            f'{m.velocity_error.rms * 1e3:8.3f} {m.velocity_error.peak * 1e3:8.3f} '
            f'{m.acceleration_error.rms:8.4f} {m.peak_current:6.2f}'
        )
    return '\n'.join(lines)
