# The typical cases of thesis Sec. 2.5.2 on a Y rig, for the regression bags: a long
# point-to-point move over the whole axis, a short one (20-100 mm), constant speed, and
# constant speed at 20 mm/s (few encoder counts per period).  About 1.7 s.
name: typical
start_time: 0.05
moves:
  - {target: 1.3, hold: 0.1}                                              # 1.1 m
  - {by: -0.05, hold: 0.1}                                                # 50 mm
  - {by: -0.1, profile: constant_velocity, cruise_velocity: 0.5, hold: 0.1}
  - {by: -0.004, profile: constant_velocity, cruise_velocity: 0.02, hold: 0.1}
