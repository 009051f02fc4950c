# The seed paper's single-wheel testbed (Pavlov & Johnson, ICRA 2019, Sec. III): the K10 mini wheel
# held at a fixed 15 mm sinkage in the paper's Table I sand and moved at 3 cm/s by a carriage, so no
# traction constraint. Target: a 12 mm deep, flat-bottomed trench 60 mm wide at the surface.
# Flat, not pointed: at 15 mm sinkage the soil-flow model (reference reading, the default) makes no
# pointed bottom at all (eqs. 5-7 as printed always exceed h0 there; the paper reading only with a
# locked wheel, 14-15 mm deep), so a 12 mm pointed trench is out of its reach. The planner finds
# s 0.33, beta 14 deg (the target is symmetric, so -14 deg scores the same, and the planner reports the
# non-negative sign whichever one rounding lets IPOPT reach): a 12.0 mm flat trench, 0.27 mm RMS error
# (paper reading: s 0.25, beta 10 deg, 11.8 mm, 0.68 mm RMS; its best coarse-grid points lie at
# beta ~ +-85 deg, a poorer local minimum).
name: testbed
soil: icra2019
rover: k10-mini            # only its wheel matters here: the carriage carries and drives it
trenching_wheel: front-right
trench: {length: 0.6, stations: 13, speed: 0.03}
target:
  kind: depth-width
  depth: 0.012
  width: 0.06
  bottom_width: 0.02
  grid: {half_width: 0.12, points: 81}   # wide enough for the whole pile at large slip angles
constraints:
  enforce_traction: false
sinkage: {mode: fixed, value: 0.015}
