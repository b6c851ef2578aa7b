"""The plant node in a private context, driven by a test node over real DDS."""

from __future__ import annotations

import contextlib
import math

import pytest
import rclpy
from builtin_interfaces.msg import Time
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure
from ywagon_msgs.msg import (
    CurrentReference,
    EncoderSample,
    FaultCommand,
    PlantTruth,
    PlantTruthBatch,
)

from ros_support import assert_batches_match, batch_rows, private_context, spin_until
from ywagon_common.parameters import ParameterError
from ywagon_common.ros_io import BATCH_QOS, COMMAND_QOS, LOG_QOS, STATUS_QOS, control_qos
from ywagon_plant.config import ATMOSPHERIC_PRESSURE
from ywagon_plant.plant_model import FaultKind
from ywagon_plant.plant_node import PlantNode

EPOCH_NS = 1_000_000_000
PERIOD_NS = 420_000


@contextlib.contextmanager
def plant_graph(parameters: list[Parameter], answer: bool):
    """A plant node (sim clock) and a driver playing the servo; answer: 0 A to every sample."""
    with private_context() as (context, _domain):
        plant = PlantNode(
            context=context,
            parameter_overrides=[Parameter('lockstep_timeout', value=0.05), *parameters],
        )
        driver = rclpy.create_node('driver', namespace='ywagon', context=context)
        qos = control_qos('best_effort')
        samples: list[EncoderSample] = []
        clocks: list[Clock] = []
        truths: list[PlantTruth] = []
        pressures: list[FluidPressure] = []
        reference_pub = driver.create_publisher(CurrentReference, 'current_reference', qos)

        def on_sample(sample: EncoderSample) -> None:
            """Record the sample and, if asked to, answer it."""
            samples.append(sample)
            if answer:
                reference_pub.publish(
                    CurrentReference(step=sample.step, current=0.0, amplifier_enable=True)
                )

        driver.create_subscription(EncoderSample, 'encoder', on_sample, qos)
        driver.create_subscription(Clock, '/clock', clocks.append, 10)
        driver.create_subscription(PlantTruth, 'plant_truth', truths.append, LOG_QOS)
        batches: list[PlantTruthBatch] = []
        driver.create_subscription(PlantTruthBatch, 'plant_truth_batch', batches.append, BATCH_QOS)
        driver.create_subscription(FluidPressure, 'air_pressure', pressures.append, STATUS_QOS)
        fault_pub = driver.create_publisher(FaultCommand, 'fault_command', COMMAND_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(plant)
        executor.add_node(driver)
        try:
            yield {
                'plant': plant,
                'reference_pub': reference_pub,
                'fault_pub': fault_pub,
                'samples': samples,
                'clocks': clocks,
                'truths': truths,
                'batches': batches,
                'pressures': pressures,
                'executor': executor,
            }
        finally:
            executor.shutdown()
            plant.destroy_node()
            driver.destroy_node()


@pytest.fixture
def graph():
    """A plant node (sim clock, fast resend) and a driver playing the servo, answering
    nothing; the truth comes as the batches."""
    with plant_graph([], answer=False) as nodes:
        yield (
            nodes['plant'],
            nodes['reference_pub'],
            nodes['samples'],
            nodes['clocks'],
            nodes['batches'],
            nodes['executor'],
        )


def _stamp(step: int) -> Time:
    """ROS time of a sample instant of the sim clock."""
    seconds, nanoseconds = divmod(EPOCH_NS + step * PERIOD_NS, 1_000_000_000)
    return Time(sec=seconds, nanosec=nanoseconds)


def _send_fault(nodes: dict, kind: int, inject: bool, start: Time = Time()) -> None:
    """Publish a FaultCommand once the plant has subscribed (reliable, not latched)."""
    assert spin_until(nodes['executor'], lambda: nodes['fault_pub'].get_subscription_count() > 0)
    nodes['fault_pub'].publish(FaultCommand(fault=kind, inject=inject, start_time=start))


def _status_by_step(samples: list[EncoderSample]) -> dict[int, int]:
    """Encoder status of each step (a resent sample carries the same status)."""
    return {sample.step: sample.status for sample in samples}


def test_unanswered_sample_is_resent_and_answered_sample_advances(graph):
    """Step 0 is resent until answered; the answer advances the plant to step 1."""
    plant, reference_pub, samples, clocks, batches, executor = graph
    assert spin_until(executor, lambda: len(samples) >= 2)  # the original and a resend
    assert {s.step for s in samples} == {0}
    assert all(s.ticks == 400_000 for s in samples)  # 0.2 m at 0.5 um per count
    # /clock runs one period ahead: the time up to which the plant integrates next.
    assert clocks and (clocks[-1].clock.sec, clocks[-1].clock.nanosec) == (1, PERIOD_NS)
    reference_pub.publish(CurrentReference(step=0, current=1.0, amplifier_enable=True))
    assert spin_until(executor, lambda: samples[-1].step == 1)
    stamp = samples[-1].header.stamp
    assert stamp.sec * 1_000_000_000 + stamp.nanosec == EPOCH_NS + PERIOD_NS
    assert spin_until(executor, lambda: 1 in batch_rows(batches))
    rows = batch_rows(batches)
    assert sorted(rows) == [0, 1]  # a resend repeats the sample, not the truth
    # 1 A for one period from rest: a = (Kf*1 - cogging - friction)/m, a few cm/s^2.
    assert 0.0 < rows[1]['velocity'] < 1e-3
    assert plant.count_publishers('/clock') == 1


def test_reference_for_another_step_is_ignored(graph):
    """A reference that does not answer the current step does not advance the plant."""
    _plant, reference_pub, samples, _clocks, _batches, executor = graph
    assert spin_until(executor, lambda: samples)
    reference_pub.publish(CurrentReference(step=5, current=1.0, amplifier_enable=True))
    assert spin_until(executor, lambda: len(samples) >= 3)  # two resends later
    assert {s.step for s in samples} == {0}


def test_truth_batches_carry_the_per_cycle_truth():
    """plant_truth_batch: every plant_truth record, log_batch_size of them a message."""
    with plant_graph([Parameter('log_batch_size', value=10)], answer=True) as nodes:
        truths, batches, executor = nodes['truths'], nodes['batches'], nodes['executor']
        assert spin_until(
            executor,
            lambda: batches and batches[-1].step[-1] >= 40 and truths and truths[-1].step >= 40,
        )
        assert max(len(batch.step) for batch in batches) == 10
        assert sorted(batch_rows(batches))[:41] == list(range(41))
        # the per-cycle topic is best effort (a live view): what came equals the batches
        assert_batches_match(batches, truths, [t.step for t in truths if t.step <= 40])


def test_the_accelerometer_reading_is_in_the_sample_and_nan_without_one():
    """With accelerometer true the sample carries the reading: on the default rig (no
    frame motion) the truth's acceleration plus the offset and the seeded noise, a new
    value every sample; without one, NaN."""
    with plant_graph([], answer=True) as nodes:
        assert spin_until(nodes['executor'], lambda: len(nodes['samples']) >= 5)
        assert all(math.isnan(s.acceleration) for s in nodes['samples'])
    offset, noise = 0.1, 0.01
    parameters = [
        Parameter('accelerometer', value=True),
        Parameter('accelerometer_bias', value=offset),
        Parameter('accelerometer_noise', value=noise),
    ]
    with plant_graph(parameters, answer=True) as nodes:
        samples, batches = nodes['samples'], nodes['batches']
        assert spin_until(nodes['executor'], lambda: 199 in batch_rows(batches))
        readings = {s.step: s.acceleration for s in samples}  # a resend repeats its reading
        truth = batch_rows(batches)
        errors = [readings[step] - truth[step]['acceleration'] - offset for step in range(200)]
        assert max(abs(e) for e in errors) < 6 * noise
        assert len(set(errors)) == len(errors)  # a new noise value every sample
        assert abs(sum(errors) / len(errors)) < 4 * noise / math.sqrt(len(errors))


def test_inconsistent_cogging_arrays_fail_at_declaration():
    """Cogging arrays of different lengths are a configuration error naming the parameter."""
    with private_context() as (context, _domain):
        with pytest.raises(ParameterError, match='cogging_phases'):
            PlantNode(
                context=context, parameter_overrides=[Parameter('cogging_phases', value=[1.8])]
            )


def test_fault_kinds_match_the_fault_command_constants():
    """FaultKind values are exactly FaultCommand's FAULT_* constants."""
    constants = {
        name[len('FAULT_') :]: getattr(FaultCommand, name)
        for name in dir(FaultCommand)
        if name.startswith('FAULT_') and name.isupper()
    }
    assert constants == {kind.name: kind.value for kind in FaultKind}


def test_fault_command_loses_the_encoder_signal_at_its_start_step_and_clears():
    """SIGNAL_LOST with start_time at step 20: samples 0-19 OK, 20 on lost; a clear restores OK."""
    with plant_graph([], answer=True) as nodes:
        samples, executor = nodes['samples'], nodes['executor']
        _send_fault(nodes, FaultCommand.FAULT_ENCODER_SIGNAL_LOST, True, _stamp(20))
        assert spin_until(executor, lambda: samples and samples[-1].step >= 30)
        status = _status_by_step(samples)
        assert all(status[k] == EncoderSample.STATUS_OK for k in range(0, 20) if k in status)
        assert all(
            status[k] == EncoderSample.STATUS_SIGNAL_LOST for k in range(20, 31) if k in status
        )
        _send_fault(nodes, FaultCommand.FAULT_ENCODER_SIGNAL_LOST, False)
        assert spin_until(executor, lambda: samples[-1].status == EncoderSample.STATUS_OK)


def test_air_pressure_is_published_and_falls_after_an_air_fault():
    """air_pressure every 10 steps at 6 bar gauge; from the fault at step 30 on it decays."""
    tau = 0.005
    parameters = [
        Parameter('air_pressure_period', value=10 * PERIOD_NS * 1e-9),
        Parameter('air_pressure_time_constant', value=tau),
    ]
    with plant_graph(parameters, answer=True) as nodes:
        pressures, executor = nodes['pressures'], nodes['executor']
        _send_fault(nodes, FaultCommand.FAULT_AIR_PRESSURE_LOSS, True, _stamp(30))
        assert spin_until(executor, lambda: len(pressures) >= 8)
        supply = ATMOSPHERIC_PRESSURE + 6e5
        for message in pressures:
            step = (
                (message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec)
                - EPOCH_NS
            ) // PERIOD_NS
            assert step % 10 == 0
            elapsed = max(0, step - 30) * PERIOD_NS * 1e-9
            expected = ATMOSPHERIC_PRESSURE + (supply - ATMOSPHERIC_PRESSURE) * math.exp(
                -elapsed / tau
            )
            assert message.fluid_pressure == pytest.approx(expected, rel=1e-9)
        assert pressures[-1].fluid_pressure < supply - 1e5


def test_rig_without_air_bearings_publishes_no_air_pressure_and_ignores_bad_faults():
    """air_bearings false: no air_pressure topic; air and unknown faults ignored, others act."""
    with plant_graph([Parameter('air_bearings', value=False)], answer=True) as nodes:
        plant, samples, executor = nodes['plant'], nodes['samples'], nodes['executor']
        assert plant.count_publishers('/ywagon/air_pressure') == 0
        assert spin_until(executor, lambda: samples and samples[-1].step > 5)
        _send_fault(nodes, FaultCommand.FAULT_AIR_PRESSURE_LOSS, True)
        _send_fault(nodes, 99, True)  # not a fault kind
        _send_fault(nodes, FaultCommand.FAULT_ENCODER_SIGNAL_LOST, True)
        assert spin_until(executor, lambda: samples[-1].status == EncoderSample.STATUS_SIGNAL_LOST)
        step = samples[-1].step
        assert spin_until(executor, lambda: samples[-1].step > step + 5)  # the loop runs on
        assert not nodes['pressures']


def test_wall_clock_integrates_each_answer_and_holds_through_a_late_one():
    """Wall mode: a period answered before the next tick is integrated with its answer (the
    wagon accelerates on 5 A) and its answer time recorded; unanswered ticks are counted
    late and still advance.  (A
    5 ms period: the driver shares the test's Python executor with the plant.)"""
    with private_context() as (context, _domain):
        plant = PlantNode(
            context=context,
            parameter_overrides=[
                Parameter('clock_mode', value='wall'),
                Parameter('sample_period', value=0.005),
            ],
        )
        driver = rclpy.create_node('driver', namespace='ywagon', context=context)
        qos = control_qos('best_effort')
        reference_pub = driver.create_publisher(CurrentReference, 'current_reference', qos)
        samples: list[EncoderSample] = []
        answering = [True]

        def on_sample(sample: EncoderSample) -> None:
            samples.append(sample)
            if answering[0]:
                reference_pub.publish(
                    CurrentReference(step=sample.step, current=5.0, amplifier_enable=True)
                )

        driver.create_subscription(EncoderSample, 'encoder', on_sample, qos)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(plant)
        executor.add_node(driver)
        try:
            assert spin_until(executor, lambda: len(samples) >= 100)
            steps = [s.step for s in samples]
            assert steps == list(range(steps[0], steps[0] + len(steps)))  # one per tick
            answered_late = plant._stats.late
            assert answered_late < len(samples) // 2, answered_late
            assert samples[-1].ticks > samples[0].ticks + 1000  # 5 A moved it (> 0.5 mm)
            # each answer in time is timed once, from its sample's publication
            timed = plant._stats.answer_time.total
            assert len(samples) - answered_late - 2 <= timed <= len(samples)
            assert 0.0 < plant._stats.report()['answer_time_p50_us'] <= 5000.0
            answering[0] = False
            count = len(samples)
            assert spin_until(executor, lambda: len(samples) >= count + 20)
            assert plant._stats.late >= answered_late + 19  # every tick without an answer
        finally:
            executor.shutdown()
            plant.destroy_node()
            driver.destroy_node()
