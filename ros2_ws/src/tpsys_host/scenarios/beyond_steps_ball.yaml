# Table D.1's six steps with the servo options beyond the seed on the as-built ball rig
# (issue 15, docs/beyond.md): beyond_steps.yaml with tpsys_host.beyond.ours('ball'), which
# trusts the wagon's accelerometer while it moves as well (the stiff ball wagon's sensor
# and counts agree; the air wagon's yaw mode turns its read head), each step expected
# within the specification (8 um, 25 ms):
#   ./scripts/run.sh --rig ball_y_as_built --scenario beyond_steps_ball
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
  kalman_force_noise: 0.5                # the ball's moving set (beyond.BALL_MOVING)
  kalman_disturbance_noise: 5.0
  kalman_measurement_noise: 1.4433756729740645e-07  # the count's 0.5 um / sqrt 12
  controller_poles_hz: [-80.0, -60.0, -45.0]
  standstill_delay: 0.05
  standstill_poles_hz: [-23.087, -18.576, -8.027]
  standstill_kalman_force_noise: 5.012
  standstill_kalman_disturbance_noise: 3.979
  standstill_kalman_measurement_noise: 5.127e-07
  standstill_blend_time: 0.09089
  kalman_acceleration_noise: 0.1         # trusted while moving (air: 23.88)
  standstill_kalman_acceleration_noise: 0.03
  kalman_acceleration_bias_noise: 0.03
