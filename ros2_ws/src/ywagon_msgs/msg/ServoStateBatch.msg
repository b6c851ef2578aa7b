# ServoState records in a batch: consecutive records as columns, one entry per sample period.
# The per-cycle topic carries the same records one by one; this batch is for
# consumers that need every sample but not a wake-up every period (the host).
# Each column has the unit of the field of the same name in the per-cycle message.

std_msgs/Header header    # stamp: the sample instant of the last record
int64[] stamp             # ns, header.stamp of each record
uint64[] step
uint32[] move_id
uint8[] state
float64[] reference_position
float64[] reference_velocity
float64[] reference_acceleration
float64[] reference_jerk
float64[] measured_position
float64[] estimated_position
float64[] estimated_velocity
float64[] estimated_disturbance
float64[] position_error
float64[] velocity_error
float64[] integral_error
float64[] current_feedforward_acceleration
float64[] current_feedforward_friction
float64[] current_feedforward_cogging
float64[] current_disturbance_compensation
float64[] current_feedback
float64[] current_command
bool[] saturated
bool[] amplifier_enable
int64[] encoder_ticks
bool[] encoder_ok
bool[] amplifier_ready
float64[] current_monitor
int64[] applied_step
float64[] acceleration
float64[] compute_time
