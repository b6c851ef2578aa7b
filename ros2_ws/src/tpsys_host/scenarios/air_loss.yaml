# Thesis Sec. 8.2: the air supply fails during a fast move.  On air_y the servo detects the
# falling pressure (air_pressure_min) and stops the wagon before the pads touch down.
name: air_loss
start_time: 0.1
moves:
  - {by: 0.8, hold: 0.3}
faults:
  - {at: 0.3, fault: air_pressure_loss}   # s after step 0, at full speed
# s of records after the servo's fault: to past the pads' touch-down (0.41 s after the cut)
observe: 0.35
