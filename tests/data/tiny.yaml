# The smallest solvable spec of the tests (3 stations, the testbed's fixed 15 mm sinkage, no traction
# constraint: a solve takes about a second). tests/data/result_tiny.json is its `trenchplan solve`.
name: tiny
soil: icra2019
rover: k10-mini
trenching_wheel: front-right
trench: {length: 0.1, stations: 3, speed: 0.03}
target: {kind: depth-width, depth: 0.012, width: 0.06, bottom_width: 0.02}
constraints: {enforce_traction: false}
sinkage: {mode: fixed, value: 0.015}
