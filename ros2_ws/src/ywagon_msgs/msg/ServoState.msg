# Everything the servo computed in one period (the CMOT's log), one message per period.
# Currents are in A (motor current), positions in m, in the scale frame.

std_msgs/Header header                     # stamp: the sample instant of step
uint64 step                                # servo period index k
uint32 move_id                             # the active (or last) move
uint8 state                                # ServoStatus.STATE_*
float64 reference_position                 # m
float64 reference_velocity                 # m/s
float64 reference_acceleration             # m/s^2
float64 reference_jerk                     # m/s^3
float64 measured_position                  # m, encoder ticks times resolution
float64 estimated_position                 # m, estimator output
float64 estimated_velocity                 # m/s, the velocity the feedback uses
float64 estimated_disturbance              # N, disturbance estimate as a resisting force
                                           # (m*a = Kf*i - d): dual observer, or the
                                           # integral observer's correction; else 0
float64 position_error                     # m, reference_position - measured_position
float64 velocity_error                     # m/s, reference_velocity - estimated_velocity
float64 integral_error                     # m*s, integrated position error (controller state)
float64 current_feedforward_acceleration   # A
float64 current_feedforward_friction       # A
float64 current_feedforward_cogging        # A
float64 current_disturbance_compensation   # A, the disturbance compensation alone
float64 current_feedback                   # A, state feedback plus the compensation
float64 current_command                    # A, total after saturation: what was sent
bool saturated                             # the total was clipped at the current limit
bool amplifier_enable                      # the enable line sent with current_command
int64 encoder_ticks                        # counts of the encoder sample this step used
bool encoder_ok                            # that sample's status was STATUS_OK
bool amplifier_ready                       # the amplifier's ready line in that sample
float64 current_monitor                    # A, the amplifier's current monitor in that
                                           # sample (NaN: not wired)
int64 applied_step                         # that sample's applied_step (the step whose
                                           # current the monitor shows)
float64 acceleration                       # m/s^2, that sample's accelerometer reading (NaN: none)
float64 compute_time                       # s, wall-clock time of the control step (not deterministic)
