# A K10 mini digging with its front-right wheel under its own weight (10 N per wheel) on Toyoura sand,
# net traction along travel above 5 % of the rover's weight; the same rover, soil and 10 mm flat
# target as k10-rear.yaml, to compare the rocker moment of the trenching rocker (traction.png,
# result.json "rocker_moment", nose-down positive; seed paper Sec. IV, "Selection of trenching
# wheel"). See k10-rear.yaml for what the comparison shows in this model: a moment M moves
# M / wheelbase of load onto the front wheel, so with M > 0 a trenching front wheel is pressed deeper
# (the paper's entrapment argument) and with M < 0 it is unloaded.
name: k10-front
soil: toyoura
rover: k10-mini
trenching_wheel: front-right
trench: {length: 1.0, stations: 21, speed: 0.03}
target: {kind: depth-width, depth: 0.010, width: 0.05, bottom_width: 0.015}
constraints:
  traction_margin_fraction: 0.05
  rate_slip_ratio_t: 0.05       # per second of travel
  rate_slip_angle_t_deg: 3.0
  max_torque: 1.0               # N m per wheel
