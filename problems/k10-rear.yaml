# A K10 mini digging with its rear-right wheel under its own weight (10 N per wheel) on Toyoura sand,
# where the three driving wheels can out-pull the trenching wheel's resistance; net traction along
# travel must stay above 5 % of the rover's weight. Target: a 10 mm deep, flat-bottomed trench.
# Compare k10-front.yaml (same rover and target, the front-right wheel digs): the rocker moment of the
# trenching rocker (traction.png, result.json "rocker_moment", nose-down positive) is the quantity of
# the seed paper's front-versus-rear argument (Sec. IV). In this rover model the static loads are
# equal front and rear (centre of gravity at mid-wheelbase) and every wheel meets undisturbed soil, so
# both specs get the same schedule and the same moment; what differs is where it moves load: a
# moment M shifts M / wheelbase from the rear wheel onto the front one, pressing a trenching front
# wheel deeper when M > 0 (nose-down) and a trenching rear wheel deeper when M < 0.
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
