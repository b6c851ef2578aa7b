# Status of the servo (CMOT): published when anything below changes, when a command is
# answered, and at a low rate otherwise.

uint8 STATE_STANDSTILL = 0   # no move active; holding the last target (see in_position)
uint8 STATE_MOVING = 1       # following a reference trajectory
uint8 STATE_SETTLING = 2     # the reference has ended; waiting for in-position
uint8 STATE_FAULT = 3        # a fault is latched (see fault, fault_message): the output
                             # is off, except for FAULT_AIR_PRESSURE, where the servo
                             # stops the wagon under control and holds it; STOP clears it

uint8 COMMAND_NONE = 0       # no command answered yet
uint8 COMMAND_ACCEPTED = 1
uint8 COMMAND_REJECTED = 2

uint8 REASON_NONE = 0
uint8 REASON_NOT_FINITE = 1          # a field is NaN or infinite
uint8 REASON_INVALID_LIMIT = 2       # a limit is negative
uint8 REASON_OUT_OF_TRAVEL = 3       # target or window outside the travel limits
uint8 REASON_UNKNOWN_PROFILE = 4
uint8 REASON_INFEASIBLE = 5          # the profile cannot be built with these limits and distance
uint8 REASON_FAULT_ACTIVE = 6        # the servo is in fault
uint8 REASON_LIMIT_CAPPED = 7        # accepted, but a limit was capped at the rig's maximum
uint8 REASON_NOT_READY = 8           # no encoder sample yet: the servo is not running
uint8 REASON_DUPLICATE_ID = 9        # a move with this move_id is active or queued

uint8 FAULT_NONE = 0
uint8 FAULT_FOLLOWING_ERROR = 1      # position error above following_error_limit
uint8 FAULT_ENCODER = 2              # encoder signal lost, counter frozen, or no samples
uint8 FAULT_AIR_PRESSURE = 3         # air-bearing supply pressure below its limit
uint8 FAULT_AMPLIFIER = 4            # amplifier not ready, or its current not following

std_msgs/Header header
uint64 step                  # servo period index of this status
uint8 state                  # STATE_*
bool in_position             # |position error| inside the window for the in-position time
uint32 active_move_id        # the move being executed, or the last one executed
uint32 command_move_id       # the command the next three fields answer
uint8 command_result         # COMMAND_*
uint8 command_reason         # REASON_*
string command_message       # human-readable: why it was rejected, or what was capped
uint8 fault                  # FAULT_*
string fault_message         # human-readable: what happened and what the servo does
float64 position             # m, measured
float64 target_position      # m, target of the active (or last) move
