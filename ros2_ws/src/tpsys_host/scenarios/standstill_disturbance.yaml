# Thesis Table 6.2: the wagon holds its position while the rig is moved by hand about
# 100 um back and forth (the frame and scale displaced as a 3 Hz sine, from rest).  A
# 0.1 mm step first, so that the hold is a move's window: its standstill error is the
# table's figure.  About 0.4 s.
name: standstill_disturbance
start_time: 0.05
moves:
  - {by: 0.0001, hold: 0.3}
plant:
  frame_motion_amplitudes: [100.0e-6]   # m
  frame_motion_frequencies: [3.0]       # Hz
  frame_motion_phases: [1.5707963267948966]   # rad: the frame starts at rest
