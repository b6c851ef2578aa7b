# The emulated rig's true state at a sample instant; what no real servo can see.
# Forces follow Eq. 4.9 of the thesis: m*a = motor_force - friction_force - cogging_force
# - disturbance_force (plus the coupling force of a flexible payload when modelled).

std_msgs/Header header          # stamp: the sample instant of step
uint64 step                     # servo period index k
float64 position                # m, wagon position along the axis
float64 velocity                # m/s
float64 acceleration            # m/s^2, mean over the period that ended at this instant
float64 current                 # A, actual motor current
float64 motor_force             # N
float64 friction_force          # N, bearing and cable-chain friction (opposes the velocity)
float64 cogging_force           # N
float64 disturbance_force       # N, external disturbance force
float64 payload_displacement    # m, second (flexible) mass relative to the wagon
float64 scale_displacement      # m, frame (scale) displacement from the reaction force
float64 encoder_offset          # m, read-head offset from bearing yaw, r_enc*sin(dphi)
bool stuck                      # the bearings are in static friction
bool reference_late             # wall clock: the period that ended here ran on the reference
                                # held from an earlier one (its answer came late)
