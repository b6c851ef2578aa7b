# PlantTruth records in a batch: consecutive records as columns, one entry per sample period.
# The per-cycle topic carries the same records one by one; this batch is for
# consumers that need every sample but not a wake-up every period (the host).
# Each column has the unit of the field of the same name in the per-cycle message.

std_msgs/Header header    # stamp: the sample instant of the last record
int64[] stamp             # ns, header.stamp of each record
uint64[] step
float64[] position
float64[] velocity
float64[] acceleration
float64[] current
float64[] motor_force
float64[] friction_force
float64[] cogging_force
float64[] disturbance_force
float64[] payload_displacement
float64[] scale_displacement
float64[] encoder_offset
bool[] stuck
bool[] reference_late
