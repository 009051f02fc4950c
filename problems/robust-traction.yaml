# One schedule for a soil known only within the spread of a calibration: the K10 mini's rear-right wheel
# digs a 10 mm trench on Toyoura sand while net traction stays above 5 % of the rover's weight, on the
# spec's soil and on six soils sampled around it (Latin hypercube: k_phi +-30 %, n +-0.1, phi +-2 deg).
name: robust-traction
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 1.0, stations: 11, speed: 0.03}
target: {kind: depth-width, depth: 0.010, width: 0.05, bottom_width: 0.015}
constraints:
  traction_margin_fraction: 0.05
  rate_slip_ratio_t: 0.05
  rate_slip_angle_t_deg: 3.0
  max_torque: 1.0
robust:
  perturb: {k_phi: 30%, sinkage_exponent: 0.1, friction_angle_deg: 2}
  samples: 6
  seed: 1
