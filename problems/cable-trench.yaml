# A cable trench: an 8 mm deep, 40 mm wide trench with all the displaced soil on the left, the right
# side left clean (a pile there is penalised), dug by the K10 mini's rear-right wheel on Toyoura sand
# under its own weight with net traction kept positive. A slip angle turns the wheel so that the soil
# it rotates is carried to one side (seed paper Sec. II-B, Fig. 4).
name: cable-trench
soil: toyoura
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 1.0, stations: 21, speed: 0.03}
target: {kind: one-side, depth: 0.013, width: 0.064, bottom_width: 0.028, center_y: 0.002, pile_side: left}
constraints:
  traction_margin: 0.1
