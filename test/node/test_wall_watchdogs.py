"""The wall-clock watchdogs of the loop, over real DDS in private contexts: the plant's
reference watchdog (no current reference for reference_timeout: output off, ready line
low), the servo's encoder watchdog (no sample for encoder_timeout: FAULT_ENCODER, output
off), a gap of dropped samples the servo coasts over, and a servo process killed while
the loop runs.

Bounds are in sample periods, never in wall time: in wall mode rig time is the ticks of
the plant's sample clock (a tick that comes late advances one period, not two), and the
servo's watchdog counts its own ticks, so a loaded machine stretches the wall time of a
trip but not its count of periods.
"""

from __future__ import annotations

import contextlib
import math
import signal
import subprocess
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from ywagon_msgs.msg import (
    CurrentReference,
    EncoderSample,
    MoveCommand,
    PlantTruth,
    PlantTruthBatch,
    ServoState,
    ServoStatus,
)

from ros_support import INSTALL, batch_rows, node_environment, private_context, spin_until
from tpsys_host.rigs import rig_file
from ywagon_common.cdr import CdrLayout
from ywagon_common.ros_io import (
    BATCH_QOS,
    COMMAND_QOS,
    LOG_QOS,
    STATUS_QOS,
    control_qos,
    time_from_ns,
)
from ywagon_plant.plant_node import PlantNode
from ywagon_servo.servo_node import ServoNode

PERIOD = 420e-6  # s, the default sample period of plant and servo
WAIT = 30.0  # s, for anything that must happen (a loaded 2-core machine)


def _periods(timeout: float, period: float = PERIOD) -> int:
    """A timeout in whole sample periods, as the plant's PeriodSchedule rounds it."""
    return max(1, round(timeout / period))


def _destroy(executor, *nodes) -> None:
    executor.shutdown()
    for node in nodes:
        node.destroy_node()


# ------------------------------------------------------------------ the plant's watchdog
def test_plant_reference_watchdog_trips_after_its_timeout_in_periods_and_resets():
    """Wall mode, reference_timeout 50 ms at a 5 ms period: 10 periods.  (The driver
    shares the test's Python executor with the plant; at 420 us it cannot answer in
    time.)  Before the first answer the plant waits for a servo at 0 A and does not
    trip.  The driver answers 0.5 A, then stops: the held 0.5 A drives 10 late periods
    in a row, the sample after them reports the amplifier not ready (within 11 periods
    of the last answer) and the truth current is 0 while tripped.  Answers again: ready
    again, 0.5 A in the truth."""
    period, timeout = 0.005, 0.05
    trip = _periods(timeout, period)
    current = 0.5
    with private_context() as (context, _domain):
        plant = PlantNode(
            context=context,
            parameter_overrides=[
                Parameter('clock_mode', value='wall'),
                Parameter('sample_period', value=period),
                Parameter('reference_timeout', value=timeout),
                # hold the clock until the driver listens: it sees the samples from step 0
                Parameter('wait_for_subscribers', value=1),
                Parameter('wait_for_log_subscribers', value=1),
            ],
        )
        driver = rclpy.create_node('driver', namespace='ywagon', context=context)
        qos = control_qos('best_effort')
        reference_pub = driver.create_publisher(CurrentReference, 'current_reference', qos)
        samples: list[EncoderSample] = []
        truths: dict[int, PlantTruth] = {}
        answer: list[float | None] = [None]  # the current to answer with; None: silent
        answered: list[int] = []  # the steps answered

        def on_sample(sample: EncoderSample) -> None:
            samples.append(sample)
            if answer[0] is not None:
                reference_pub.publish(
                    CurrentReference(
                        header=sample.header,
                        step=sample.step,
                        current=answer[0],
                        amplifier_enable=True,
                    )
                )
                answered.append(sample.step)

        driver.create_subscription(EncoderSample, 'encoder', on_sample, qos)
        driver.create_subscription(
            PlantTruth, 'plant_truth', lambda t: truths.__setitem__(t.step, t), LOG_QOS
        )
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(plant)
        executor.add_node(driver)
        try:
            assert spin_until(
                executor,
                lambda: plant.count_subscribers('/ywagon/current_reference') > 0
                and reference_pub.get_subscription_count() > 0,
                timeout=WAIT,
            )

            # --- no servo yet: three timeouts' worth of samples, the amplifier ready
            assert spin_until(executor, lambda: len(samples) >= 3 * trip, timeout=WAIT)
            assert all(s.amplifier_ready and s.applied_step == -1 for s in samples)
            assert not plant._schedule.tripped

            # --- answers come: the answered current in the truth
            answer[0] = current
            assert spin_until(
                executor,
                lambda: answered
                and any(t.current == current for k, t in truths.items() if k > answered[0]),
                timeout=WAIT,
            )
            # run answered for a while (a spurious trip on a stall healed since)
            assert spin_until(
                executor,
                lambda: samples[-1].step > answered[0] + 100
                and samples[-1].amplifier_ready
                and samples[-1].applied_step >= 0,
                timeout=WAIT,
            )

            # --- answers stop: the held current drives `trip` late periods, then 0 A
            answer[0] = None
            last_answered = answered[-1]
            assert spin_until(
                executor,
                lambda: any(not s.amplifier_ready for s in samples if s.step > last_answered),
                timeout=WAIT,
            )
            off = next(s for s in samples if s.step > last_answered and not s.amplifier_ready)
            assert all(s.amplifier_ready for s in samples if last_answered <= s.step < off.step)
            # the period after the last answered sample is the first that can run late,
            # the trip the sample after `trip` late periods
            assert off.step - last_answered <= trip + 1, (off.step, last_answered, trip)
            seen = [s for s in samples if last_answered < s.step < off.step]
            assert len(seen) <= trip, len(seen)  # the unanswered samples before the trip
            assert off.current_monitor == 0.0 and off.applied_step == -1
            end = off.step + 5
            assert spin_until(
                executor,
                lambda: all(k in truths for k in range(off.step - trip, end + 1)),
                timeout=WAIT,
            )
            # exactly `trip` periods in a row ran late (the truth at k notes period k-1),
            # on the held reference ...
            late = range(off.step - trip + 1, off.step + 1)
            assert all(truths[k].reference_late for k in late), [
                (k, truths[k].reference_late) for k in late
            ]
            assert not truths[off.step - trip].reference_late
            assert all(truths[k].current == current for k in late if k < off.step)
            # ... and from the trip on the output stage is off
            assert all(truths[k].current == 0.0 for k in range(off.step, end + 1))
            assert plant._plant.watchdog_tripped

            # --- answers again: the watchdog resets, the current flows again
            answer[0] = current
            assert spin_until(
                executor,
                lambda: samples[-1].step > end
                and samples[-1].amplifier_ready
                and samples[-1].applied_step > last_answered,
                timeout=WAIT,
            )
            back = samples[-1].step
            assert spin_until(
                executor,
                lambda: any(t.current == current for k, t in truths.items() if k > back),
                timeout=WAIT,
            )
        finally:
            _destroy(executor, plant, driver)


# ------------------------------------------------------------------ the servo in wall mode
class WallDriver:
    """Plays the plant of a wall-mode servo: encoder samples with the steps it is told,
    the amplifier ready and following (its monitor reads the last answer's current, its
    applied_step is the last answer's step); collects the servo's output."""

    def __init__(self, context) -> None:
        self.node = rclpy.create_node('driver', namespace='ywagon', context=context)
        qos = control_qos('best_effort')
        self.encoder_pub = self.node.create_publisher(EncoderSample, 'encoder', qos)
        self.command_pub = self.node.create_publisher(MoveCommand, 'move_command', COMMAND_QOS)
        self.references: list[CurrentReference] = []
        self.states: list[ServoState] = []
        self.statuses: list[ServoStatus] = []
        self.reports: list[DiagnosticArray] = []
        self.sent: dict[int, int] = {}  # step -> stamp (ns) of the samples sent
        self.node.create_subscription(
            CurrentReference, 'current_reference', self.references.append, qos
        )
        self.node.create_subscription(ServoState, 'servo_state', self.states.append, LOG_QOS)
        self.node.create_subscription(
            ServoStatus, 'servo_status', self.statuses.append, STATUS_QOS
        )
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.reports.append, 10)

    def sample(self, step: int, ticks: int) -> None:
        """Publish the sample of step, stamped now (the plant's wall clock)."""
        stamp_ns = self.sent.setdefault(step, time.time_ns())
        last = self.references[-1] if self.references else None
        msg = EncoderSample(
            step=step,
            ticks=ticks,
            amplifier_ready=True,
            current_monitor=last.current if last else 0.0,
            applied_step=last.step if last else -1,
        )
        msg.header.stamp = time_from_ns(stamp_ns)
        self.encoder_pub.publish(msg)


@contextlib.contextmanager
def wall_servo(**overrides):
    """A wall-mode servo with parameter overrides and a WallDriver in a private context,
    matched both ways; yields (servo, driver, executor)."""
    with private_context() as (context, _domain):
        servo = ServoNode(
            context=context,
            parameter_overrides=[
                Parameter('clock_mode', value='wall'),
                *(Parameter(name, value=value) for name, value in overrides.items()),
            ],
        )
        driver = WallDriver(context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(servo)
        executor.add_node(driver.node)
        try:
            # Matched on both writers' sides: in wall mode a resent sample is not answered
            # again, so the first answer must not be lost to discovery.
            assert spin_until(
                executor,
                lambda: driver.encoder_pub.get_subscription_count() > 0
                and servo._reference_pub.get_subscription_count() > 0
                and servo._state_pub.get_subscription_count() > 0
                and servo._status_pub.get_subscription_count() > 0
                and servo._diagnostics_pub.get_subscription_count() > 0,
                timeout=WAIT,
            )
            yield servo, driver, executor
        finally:
            _destroy(executor, servo, driver.node)


def wall_step(executor, driver: WallDriver, step: int, ticks: int) -> CurrentReference:
    """Send the sample of step (again while it may have been lost) until it is answered."""
    count = len(driver.references)
    for _ in range(100):
        driver.sample(step, ticks)
        if spin_until(executor, lambda: len(driver.references) > count, timeout=0.2):
            break
    assert len(driver.references) > count, f'no answer to step {step}'
    return driver.references[-1]


def _value(report: DiagnosticArray, key: str):
    """The value of key in the first status of a DiagnosticArray, or None."""
    return next((kv.value for kv in report.status[0].values if kv.key == key), None)


def test_servo_encoder_watchdog_switches_the_output_off_when_samples_stop():
    """encoder_timeout 10 ms: 24 periods (rounded up).  Five samples are answered with the
    output on; then none comes.  The servo's 24th tick without a sample latches
    FAULT_ENCODER ('no encoder sample ...') and sends a reference with the output off,
    for the step 24 periods after the last sample."""
    with wall_servo(encoder_timeout=0.01) as (servo, driver, executor):
        _samples_stop(servo, driver, executor, math.ceil(0.01 / PERIOD - 1e-9))


def test_servo_status_reports_the_encoder_watchdog_fault():
    """The same, on the status topic: the watchdog's fault is published with
    FAULT_ENCODER, STATE_FAULT and why (the host learns of it there, no control step
    runs after it)."""
    with wall_servo(encoder_timeout=0.01) as (servo, driver, executor):
        timeout_steps = math.ceil(0.01 / PERIOD - 1e-9)
        _samples_stop(servo, driver, executor, timeout_steps)
        assert spin_until(
            executor,
            lambda: any(s.fault == ServoStatus.FAULT_ENCODER for s in driver.statuses),
            timeout=5.0,
        ), [(s.step, s.state, s.fault, s.fault_message) for s in driver.statuses[-1:]]
        status = next(s for s in driver.statuses if s.fault == ServoStatus.FAULT_ENCODER)
        assert status.state == ServoStatus.STATE_FAULT
        assert f'no encoder sample for {timeout_steps} periods' in status.fault_message


def _samples_stop(servo, driver, executor, timeout_steps: int) -> None:
    """Five samples answered with the output on, then none: the watchdog's reference."""
    answers = [wall_step(executor, driver, step, 400_000) for step in range(5)]
    assert [a.step for a in answers] == list(range(5))
    assert all(a.amplifier_enable for a in answers)
    count = len(driver.references)
    # the samples stop: the watchdog's reference (output off) is the next thing to come
    assert spin_until(executor, lambda: len(driver.references) > count, timeout=WAIT)
    off = driver.references[count]
    assert not off.amplifier_enable and off.current == 0.0
    assert off.step == 4 + timeout_steps  # the last sample's step plus the quiet ticks
    assert servo._core.state.name == 'FAULT'
    assert f'no encoder sample for {timeout_steps} periods' in servo._core.fault_message


RATE = 2  # encoder counts per period: 1 um / 420 us = 2.38 mm/s


@pytest.mark.parametrize('estimator', ['raw_difference', 'filtered_difference'])
def test_dropped_samples_are_coasted_over_without_a_fault(estimator):
    """Samples 0-20, then 25-27: steps 21-24 never arrive (a gap of 4 periods, far below
    encoder_timeout).  Each sample is answered once with its own step and stamp, the
    servo logs exactly the steps it ran, no fault latches, and the four periods are
    counted missed (WallSampleClock, the core, /diagnostics).  The wagon moves at a
    constant 2 counts a period: the estimator coasts over the gap, so the velocity of
    step 25 spans the 5 periods since step 20 and is still the rate (without the coast
    the difference would be read over one period: 5 times the rate)."""
    with wall_servo(velocity_estimator=estimator, encoder_timeout=0.2, diagnostics_period=0.1) as (
        servo,
        driver,
        executor,
    ):
        _coast_over_a_gap(servo, driver, executor)


def _coast_over_a_gap(servo, driver, executor) -> None:
    steps = [*range(21), 25, 26, 27]
    answers = [wall_step(executor, driver, step, 400_000 + RATE * step) for step in steps]
    assert [a.step for a in answers] == steps
    assert len(driver.references) == len(steps)  # one answer per sample, none for the gap
    for answer in answers:
        stamp = answer.header.stamp
        assert stamp.sec * 1_000_000_000 + stamp.nanosec == driver.sent[answer.step]
    assert all(a.amplifier_enable for a in answers)
    assert spin_until(
        executor, lambda: driver.states and driver.states[-1].step == 27, timeout=WAIT
    )
    assert [s.step for s in driver.states] == steps  # the steps it was sent, no more
    assert all(s.state != ServoStatus.STATE_FAULT and s.amplifier_enable for s in driver.states)
    assert all(s.fault == ServoStatus.FAULT_NONE for s in driver.statuses)
    # the missed periods, where they are counted
    assert servo._wall.missed == 4
    assert servo._core.missed_periods == 4
    assert spin_until(
        executor, lambda: any(_value(r, 'step') == '27' for r in driver.reports), timeout=WAIT
    )
    report = next(r for r in driver.reports if _value(r, 'step') == '27')
    assert _value(report, 'missed_cycles') == '4'
    assert _value(report, 'missed_periods') == '4'
    assert _value(report, 'fault') == 'none'
    # the estimator coasted: the velocity after the gap is still the rate
    rate = RATE * 0.5e-6 / PERIOD
    by_step = {s.step: s for s in driver.states}
    for step in (10, 20, 25, 26, 27):
        assert by_step[step].estimated_velocity == pytest.approx(rate, rel=1e-6), step


def test_a_gap_of_encoder_timeout_latches_the_encoder_fault_at_its_step():
    """The contrast: a gap of encoder_timeout periods (0.2 s: 477) in the steps latches
    FAULT_ENCODER at the step after it, whose answer has the output off."""
    with wall_servo(encoder_timeout=0.2) as (servo, driver, executor):
        _long_gap(servo, driver, executor, math.ceil(0.2 / PERIOD - 1e-9))


def _long_gap(servo, driver, executor, timeout_steps: int) -> None:
    for step in range(5):
        assert wall_step(executor, driver, step, 400_000).amplifier_enable
    late = 4 + timeout_steps + 1
    answer = wall_step(executor, driver, late, 400_000)
    assert answer.step == late and not answer.amplifier_enable and answer.current == 0.0
    assert servo._core.missed_periods == timeout_steps
    assert spin_until(
        executor,
        lambda: any(s.fault == ServoStatus.FAULT_ENCODER for s in driver.statuses),
        timeout=WAIT,
    )
    status = next(s for s in driver.statuses if s.fault == ServoStatus.FAULT_ENCODER)
    assert status.step == late and status.state == ServoStatus.STATE_FAULT
    assert f'no encoder sample for {timeout_steps} periods' in status.fault_message


# ------------------------------------------------------------------ a killed servo process
def _executable(package: str, name: str) -> str:
    return str(INSTALL / package / 'lib' / package / name)


def _stop(process: subprocess.Popen | None) -> None:
    """Reap a process started here: SIGKILL it by its PID if it still runs."""
    if process is not None and process.poll() is None:
        process.kill()
    if process is not None:
        process.wait(timeout=30)


@pytest.mark.graph
def test_a_killed_servo_trips_the_plant_watchdog_and_cuts_the_current(tmp_path):
    """The air rig in wall mode, plant and servo as processes.  Once the loop runs, the
    servo is killed (SIGKILL): the plant's samples report the amplifier not ready within
    reference_timeout (0.1 s: 238 periods) of the last answer it got, after that many
    late periods on the held reference, and the truth current is 0 from then on.  The
    plant then stops cleanly on SIGINT."""
    # Explicit and generous: on a loaded 2-core machine the answers were seen to stop for
    # 20 ms during normal running; a spurious trip latches the servo's amplifier fault
    # (output off), and the held current would be 0 A.  The servo's encoder_timeout is
    # raised for the same reason (it is not under test here).
    reference_timeout = 0.1
    trip = _periods(reference_timeout)
    rig = str(rig_file('air_y'))
    encoder_layout = CdrLayout(EncoderSample)
    samples: list[tuple] = []  # (stamp, step, ticks, status, ready, monitor, applied_step)
    batches: list[PlantTruthBatch] = []
    statuses: list[ServoStatus] = []
    servo = plant = None
    with private_context() as (context, domain):
        node = rclpy.create_node('watcher', namespace='ywagon', context=context)
        node.create_subscription(
            EncoderSample,
            'encoder',
            lambda raw: samples.append(encoder_layout.decode(raw)),
            control_qos('best_effort', depth=10_000),
            raw=True,
        )
        node.create_subscription(PlantTruthBatch, 'plant_truth_batch', batches.append, BATCH_QOS)
        node.create_subscription(ServoStatus, 'servo_status', statuses.append, STATUS_QOS)
        stop_pub = node.create_publisher(MoveCommand, 'move_command', COMMAND_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        common = [
            '--ros-args',
            '--params-file',
            rig,
            '-p',
            'clock_mode:=wall',
            '-r',
            '__ns:=/ywagon',
        ]
        environment = node_environment(domain)
        try:
            with open(tmp_path / 'servo.err', 'wb') as err:
                servo = subprocess.Popen(
                    [_executable('ywagon_servo', 'servo'), *common, '-p', 'encoder_timeout:=1.0'],
                    stdin=subprocess.DEVNULL,
                    stdout=subprocess.DEVNULL,
                    stderr=err,
                    env=environment,
                )
            # the servo listens before the plant's clock starts (as the orchestrator does)
            assert spin_until(
                executor,
                lambda: node.count_subscribers('/ywagon/encoder') >= 2
                and stop_pub.get_subscription_count() > 0,
                timeout=WAIT,
            ), (tmp_path / 'servo.err').read_text()
            with open(tmp_path / 'plant.err', 'wb') as err:
                plant = subprocess.Popen(
                    [
                        _executable('ywagon_plant', 'plant'),
                        *common,
                        '-p',
                        'wait_for_subscribers:=2',
                        '-p',
                        'wait_for_log_subscribers:=1',
                        '-p',
                        f'reference_timeout:={reference_timeout}',
                    ],
                    stdin=subprocess.DEVNULL,
                    stdout=subprocess.DEVNULL,
                    stderr=err,
                    env=environment,
                )

            def running(periods: int) -> bool:
                """The last `periods` samples were ready and driven by the servo's answers."""
                tail = samples[-periods:]
                return (
                    len(tail) == periods
                    and all(s[4] and s[6] >= 0 for s in tail)
                    and tail[-1][6] > tail[0][6]
                )

            assert spin_until(executor, lambda: running(200), timeout=WAIT), (
                tmp_path / 'plant.err'
            ).read_text() + (tmp_path / 'servo.err').read_text()

            def healthy() -> bool:
                """The loop runs and the servo drives it (no fault latched)."""
                return (
                    bool(statuses)
                    and statuses[-1].fault == ServoStatus.FAULT_NONE
                    and running(500)
                )

            # A hiccup (the plant tripped before the servo's first answers came, or on a
            # stall) latches the servo's amplifier fault, output off: STOP clears it.
            for attempt in range(20):
                if spin_until(executor, healthy, timeout=2.0):
                    break
                if statuses and statuses[-1].fault != ServoStatus.FAULT_NONE:
                    stop_pub.publish(
                        MoveCommand(move_id=100 + attempt, profile=MoveCommand.PROFILE_STOP)
                    )
            assert healthy(), statuses[-1:]

            killed_at = samples[-1][1]
            servo.kill()  # SIGKILL by its PID: no goodbye, no last reference
            assert spin_until(executor, lambda: servo.poll() is not None, timeout=WAIT)
            assert servo.returncode == -signal.SIGKILL
            assert spin_until(
                executor, lambda: any(not s[4] for s in samples if s[1] > killed_at), timeout=WAIT
            )
            off = next(s for s in samples if s[1] > killed_at and not s[4])
            newest_answer = max(s[6] for s in samples if s[1] < off[1])
            # delay 1: answer A drives period A+1; periods A+2 on are late; the trip is
            # the sample after `trip` of them
            assert off[1] - newest_answer <= trip + 2, (off[1], newest_answer, trip)
            assert off[5] == 0.0 and off[6] == -1  # no current, no reference applied

            def truths() -> dict[int, dict]:
                return batch_rows(batches)

            end = off[1] + 20
            assert spin_until(executor, lambda: end in truths(), timeout=WAIT)
            rows = truths()
            # exactly `trip` periods in a row ran on the held reference ...
            late = range(off[1] - trip + 1, off[1] + 1)
            assert all(rows[k]['reference_late'] for k in late), [
                (k, rows[k]['reference_late']) for k in late
            ]
            assert not rows[off[1] - trip]['reference_late']
            # (the newest reference the plant had: late answers may still have come in)
            held = {rows[k]['current'] for k in late if k < off[1]}
            assert held and 0.0 not in held, held
            # ... and from the trip on the output stage is off: no current
            assert all(rows[k]['current'] == 0.0 for k in range(off[1], end + 1))

            plant.send_signal(signal.SIGINT)
            assert plant.wait(timeout=30) == 0, (tmp_path / 'plant.err').read_text()
        finally:
            _stop(servo)
            _stop(plant)
            _destroy(executor, node)
