# A ramp of piled soil: a 0.5 m x 50 mm footprint rising at 10 % to 18 mm and then level, built by the
# K10 mini's rear-right wheel on Toyoura sand from borrow passes on both sides of it, each throwing its
# spoil into the footprint (the schedule optimiser turns the wheel toward it), until the surface is
# within 5.5 mm RMS of the target. The trench model's piles are ridges about 20 mm high (each pass moves
# a fixed ~7 cm^2 of cross-section at the sinkage its load gives), so the tolerance is a few mm; one
# pass from each side reaches it (measured: 5.5 then 5.3 mm; more passes would undermine the ramp).
name: ramp
task: ramp
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
site: {x_range: [-1.2, 2.2], y_range: [-0.8, 0.9], spacing: 0.01}
start: {x: -0.6, y: 0.3, heading_deg: 0}
ramp:
  footprint: [[0.3, 0.035], [0.8, 0.035], [0.8, 0.085], [0.3, 0.085]]
  axis: [[0.3, 0.06], [0.8, 0.06]]
  target_height: 0.018
  slope: 0.1
  tolerance: 0.0055
limits: {passes: 8}
constraints: {traction_margin: 0.1}
routes: {max_checks: 300000}
