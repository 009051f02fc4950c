# Infeasible on purpose: the K10 mini's rear-right wheel pressed to a fixed 25 mm sinkage (deeper than
# its own 10 N load sinks it) on lunar simulant, while the three other wheels must pull the rover
# forward. At that depth the trenching and bulldozing resistance exceeds what the driving wheels can
# pull at any slip, so no schedule keeps net traction positive: the solver must say so (status
# infeasible, the traction group, by how much), not return a schedule. The driving wheels keep their
# static loads here, which flatters them (pressing one wheel down unloads the others).
name: infeasible
soil: lunar
rover: k10-mini
trenching_wheel: rear-right
trench: {length: 0.5, stations: 11, speed: 0.03}
target: {kind: depth-width, depth: 0.025, width: 0.07, bottom_width: 0.02}
constraints:
  traction_margin: 0.0
sinkage: {mode: fixed, value: 0.025}
