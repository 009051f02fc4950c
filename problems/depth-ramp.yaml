# A depth ramp: the trench deepens from 6 mm to 12 mm between x = 0.2 m and x = 0.8 m, dug by the
# K10 mini's rear-right wheel on Toyoura sand under its own weight with net traction kept positive.
# The schedule has to change along the trench (slip ratio and angle within their rate limits).
name: depth-ramp
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 1.0, stations: 21, speed: 0.03}
target: {kind: depth-ramp, depth_start: 0.006, depth_end: 0.012, width: 0.05, bottom_width: 0.02, x_start: 0.2, x_end: 0.8}
constraints:
  traction_margin: 0.1
  rate_slip_ratio_t: 0.1
  rate_slip_angle_t_deg: 3.0
