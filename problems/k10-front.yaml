# A K10 mini digging with its front-right wheel under its own weight (10 N per wheel static) on Toyoura
# sand, net traction along travel above 5 % of the rover's weight (2.0 N); the same rover, soil and
# 10 mm flat target as k10-rear.yaml, with free rocker pivots (loads: free-pivot): the trenching
# rocker's moment M (result.json "rocker_moment", nose-down positive; seed paper Sec. IV, "Selection of
# trenching wheel") moves M / wheelbase onto its front wheel. Measured: M -0.567 N m (nose-up), so
# the trenching front wheel carries 8.11 N (-1.89 N), sinks 11.6 mm and digs 9.76 mm (RMS profile
# error 0.66 mm, s_t 0.272, beta_t +1.1 deg, s_d 0.567, net traction 3.26 N), against 12.14 N, 15.3 mm,
# 10.04 mm and 0.95 mm for the rear wheel (k10-rear.yaml, which lists all numbers). While traction holds,
# a trenching front wheel is lifted, not pressed deeper as the paper argues (that needs a nose-down
# moment, i.e. lost traction); with static loads (loads: static) both specs give the same schedule.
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
loads: free-pivot
