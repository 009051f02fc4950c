# A trench that shallows from 12 mm to 6 mm between x = 0.2 m and x = 0.8 m, dug by the K10 mini's
# rear-right wheel on what the planner believes is Toyoura sand, held within 2 mm RMS of the target at
# every station. It is the replan example of docs/robust.md: the ground the rover digs is
# problems/soils/toyoura-truth.yaml (k_phi +25 %, n +0.12, phi +2 deg: about the testbed calibration's
# cross-validation spread), on which the plan for Toyoura misses the 2 mm; re-estimating the soil every
# 3 stations and re-planning meets it:
#   trenchplan replan problems/replan-ramp.yaml --truth-soil problems/soils/toyoura-truth.yaml --every 3 --out out/replan
name: replan-ramp
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 1.0, stations: 21, speed: 0.03}
target: {kind: depth-ramp, depth_start: 0.012, depth_end: 0.006, width: 0.05, bottom_width: 0.02, x_start: 0.2,
         x_end: 0.8, tolerance: 0.002}
constraints:
  traction_margin: 0.1
  rate_slip_ratio_t: 0.1
  rate_slip_angle_t_deg: 3.0
