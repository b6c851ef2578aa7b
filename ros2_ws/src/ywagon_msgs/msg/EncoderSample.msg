# What the CMOT latches at a sample instant: the encoder counter, the servo
# amplifier's ready line and current monitor and, on a rig with one, the wagon's
# accelerometer (all read with the counter).

uint8 STATUS_OK = 0
uint8 STATUS_SIGNAL_LOST = 1   # read head reports loss of the scale signal; counts are not valid

std_msgs/Header header    # stamp: the latch instant
uint64 step               # servo period index k of the latch
int64 ticks               # counts; position = ticks * encoder_resolution (0.5e-6 m on the MY100)
uint8 status              # STATUS_*
bool amplifier_ready      # the amplifier can drive: its output stage is not held off by a
                          # fault or its reference watchdog (whatever the enable line says)
float64 current_monitor   # A, the motor current at the latch instant (the end of the period
                          # just passed)
int64 applied_step        # the step whose current reference drove that period: its answer,
                          # or (wall clock) an earlier one held when it came late; -1 before
                          # the servo's first answer
float64 acceleration      # m/s^2, the wagon's accelerometer: its mean inertial acceleration
                          # over the period just ended, with the sensor's offset and noise;
                          # NaN: the rig has none
