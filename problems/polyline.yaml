# A polyline target: the seed paper's "stepped" trench (Fig. 2, centre-right), a narrow groove on the
# left and a broad shallow step beside it, drawn as a polyline and dug by the K10 mini's rear-right
# wheel under its own weight on lunar simulant (Nagaoka's Table 3.4 soil), where the rover can only
# just pull: net traction must stay at or above zero. The step comes from turning the wheel so that
# the soil its grousers carry round is laid back into the trench beside the wheel (Sec. II-B, Fig. 4g).
name: polyline
soil: lunar
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 0.5, stations: 11, speed: 0.03}
target:
  kind: polyline
  points: [[-0.044, 0.0], [-0.034, -0.006], [-0.028, -0.0035], [0.022, -0.0035], [0.028, 0.0]]
constraints:
  traction_margin: 0.0
