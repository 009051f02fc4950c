# The truth soil of the replan example (problems/replan-ramp.yaml, docs/robust.md): Toyoura sand
# with k_phi, n and phi moved by about the half-range of the testbed calibration's leave-one-
# slip-angle-out fits of those three (k_phi 14.8-24.8 MN/m^(n+2), n 1.53-1.78, phi 25.1-29.1 deg).
friction_angle_deg: 39.2
cohesion: 800.0
sinkage_exponent: 1.12
k_c: 1370.0
k_phi: 1017500.0
shear_modulus_x: 0.01
shear_modulus_y: 0.01
weight_density: 14715.0
c1: 0.4
c2: 0.15
rebound_ratio: 0.0
slip_sinkage: 0.0
exponent_driving: 0.0
exponent_braking: 0.0
exponent_lateral: 0.0
modulus_lateral: 0.0
grouser_thrust_fraction: 0.0
side_crossing: false
shear_resultant: false
sideways_contact: false
name: toyoura-truth
source: Toyoura sand (Ishigami et al. 2007) with k_phi +25 %, n +0.12, phi +2 deg
