# A sweep: the K10 mini's rear-right wheel (problems/k10-rear.yaml with static loads and 9 stations)
# on Toyoura sand of four internal friction angles, each asked for flat trenches of four depths:
# 16 problems, 4 solver structures (the soil shapes the NLP; the target is a parameter of it).
# trenchplan batch problems/sweeps/toyoura-depths.yaml --out out/toyoura-depths
sweep:
  name: toyoura-depths
  base: ../k10-rear.yaml
  set:
    loads: static
    trench.stations: 9
  grid:
    soil.friction_angle_deg: [30, 33, 36, 39]
    target.depth: [0.006, 0.008, 0.010, 0.012]
