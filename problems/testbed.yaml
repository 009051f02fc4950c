# The seed paper's single-wheel testbed (Pavlov & Johnson, ICRA 2019, Sec. III): the K10 mini wheel
# held at a fixed 15 mm sinkage in the paper's Table I sand and moved at 3 cm/s by a carriage, so no
# traction constraint. Target: a 12 mm deep, flat-bottomed trench 60 mm wide at the surface.
# Flat, not pointed: at 15 mm sinkage the soil-flow model makes a pointed bottom only with a locked
# wheel (s near -1) at |beta| below about 5 deg, and then 14-15 mm deep, so a 12 mm pointed trench is
# out of its reach; 12 mm flat bottoms come from moderate slip (s 0.1-0.3) at |beta| near 10 deg.
# The multi-start matters here: the best coarse-grid points lie at beta ~ +-85 deg (a 15 mm flat
# trench, 1.26 mm RMS error); starts spread over the slip-angle regimes find beta ~ 8 deg (~1.0 mm).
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
