# Table D.1's six steps with the servo options beyond the seed (issue 15, docs/beyond.md):
# tpsys_host.beyond.ours('air') at 210 us on a plant with an accelerometer on the wagon
# (beyond.ACCELEROMETER), each step expected within the specification (8 um, 25 ms).
# For the as-built air rig (its delay is in the filter's model; on the ideal air_y, which
# has none, the steps do not settle within the 0.3 s holds and the run fails; the ball
# rig's own tuning is beyond_steps_ball.yaml: these settings meet the specification at
# its nominal point too, but not at mass -20 %):
#   ./scripts/run.sh --rig air_y_as_built --scenario beyond_steps
# test/unit/test_beyond.py holds this file to beyond.steps_experiment().
name: beyond_steps
start_time: 0.1
moves:
  - {target: 0.1, hold: 0.3}
  - {by: 1.1, hold: 0.3, expect: {undershoot_um: 8, overshoot_um: 8, settling_ms: 25}}
  - {by: -1.1, hold: 0.3, expect: {undershoot_um: 8, overshoot_um: 8, settling_ms: 25}}
  - {by: 0.01, hold: 0.3, expect: {undershoot_um: 8, overshoot_um: 8, settling_ms: 25}}
  - {by: -0.01, hold: 0.3, expect: {undershoot_um: 8, overshoot_um: 8, settling_ms: 25}}
  - {by: 0.001, hold: 0.3, expect: {undershoot_um: 8, overshoot_um: 8, settling_ms: 25}}
  - {by: -0.001, hold: 0.3, expect: {undershoot_um: 8, overshoot_um: 8, settling_ms: 25}}
plant:
  accelerometer: true
  accelerometer_noise: 0.01
  accelerometer_bias: 0.1
  accelerometer_bandwidth: 1500.0
  accelerometer_scale_error: 0.02
  sample_period: 0.00021
servo:
  sample_period: 0.00021
  velocity_estimator: kalman
  kalman_input_delay: 0.000635           # 2 x 210 us + the amplifier's 215 us
  amplifier_fault_periods: 4             # the seed's 0.84 ms
  position_feedback: estimated
  kalman_force_noise: 0.08462
  kalman_disturbance_noise: 6.968
  kalman_measurement_noise: 7.623e-08
  controller_poles_hz: [-158.489, -65.244, -25.119]
  standstill_delay: 0.05
  standstill_poles_hz: [-23.087, -18.576, -8.027]
  standstill_kalman_force_noise: 5.012
  standstill_kalman_disturbance_noise: 3.979
  standstill_kalman_measurement_noise: 5.127e-07
  standstill_blend_time: 0.09089
  kalman_acceleration_noise: 23.88
  standstill_kalman_acceleration_noise: 0.03
  kalman_acceleration_bias_noise: 0.03
