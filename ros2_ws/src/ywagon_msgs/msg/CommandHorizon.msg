# The host's promise to the servo in sim mode: every move command it has not sent yet
# starts after step last_step, and it has sent commands_sent commands so far.  A servo
# with wait_for_host runs the control step of sample k only when k <= last_step and it
# has received that many commands, so the lockstep waits for a host that falls behind
# (a loaded machine) instead of running past a move's start: sim runs stay deterministic.

std_msgs/Header header   # stamp: when the host sent it (its system clock)
uint64 last_step         # the servo may run the control steps up to this one
uint32 commands_sent     # move commands the host has published so far
