# A K10 mini digging with its rear-right wheel under its own weight (10 N per wheel static) on Toyoura
# sand, where the three driving wheels can out-pull the trenching wheel's resistance; net traction along
# travel must stay above 5 % of the rover's weight (2.0 N). Target: a 10 mm deep, flat-bottomed trench.
# Compare k10-front.yaml (same rover and target, the front-right wheel digs). Free pivots (loads:
# free-pivot): each rocker balances its moment about its pivot, so the trenching rocker's moment M
# (result.json "rocker_moment", nose-down positive; seed paper Sec. IV) moves M / wheelbase from its
# rear wheel onto its front wheel, solved with the sinkages. Measured (every station alike):
#   rear  digs: s_t 0.693, beta_t 0 deg,    s_d 0.317; M -0.642 N m (nose-up) -> trenching wheel 12.14 N
#               (+2.14), sinkage 15.3 mm, depth 10.04 mm, RMS profile error 0.95 mm, net traction 2.00 N
#   front digs: s_t 0.272, beta_t +1.1 deg, s_d 0.567; M -0.567 N m (nose-up) -> trenching wheel 8.11 N
#               (-1.89), sinkage 11.6 mm, depth 9.76 mm, RMS profile error 0.66 mm, net traction 3.26 N
#   static loads (loads: static): both the same, s_t 0.581, s_d 0.348, 13.4 mm, depth 9.84 mm, RMS
#               0.69 mm, net traction 2.17 N, M -0.612 N m.
# With traction held the moment is nose-UP here, so the free pivot presses the REAR trenching wheel
# deeper and lifts the front one: the opposite of the paper's entrapment argument, which needs a
# nose-down moment (the rover losing traction, e.g. on the icra2019 soil). The margin binds when the
# rear wheel digs: the planner lowers s_d to pull less, which pitches the trenching rocker less nose-up.
name: k10-rear
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 1.0, stations: 21, speed: 0.03}
target: {kind: depth-width, depth: 0.010, width: 0.05, bottom_width: 0.015}
constraints:
  traction_margin_fraction: 0.05
  rate_slip_ratio_t: 0.05       # per second of travel
  rate_slip_angle_t_deg: 3.0
  max_torque: 1.0               # N m per wheel
loads: free-pivot
