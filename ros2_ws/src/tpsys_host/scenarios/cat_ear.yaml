# The X-axis "cat ear" (thesis Sec. 2.5.1 req. 3c): fast, brake to 1.8 m/s over the
# camera (0.6-0.8 m), fast, stop.  For the x_axis rig, at 30 m/s^2: at 35 m/s^2 and
# 3.5 m/s the 20 kg wagon needs more than the motor's 738 N peak force ("as high as
# possible below 35 m/s^2", req. 3a).  About 0.5 s.
name: cat_ear
start_time: 0.05
moves:
  - {by: 1.1, profile: cat_ear, cruise_velocity: 1.8, window_start: 0.6, window_end: 0.8,
     max_acceleration: 30.0, hold: 0.1}
