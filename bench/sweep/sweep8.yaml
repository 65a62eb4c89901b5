# 8 CPU-bound variants of the sweep tests' short scene (no video, no plots): 2 x 2 x 2.
scene: ../../tests/data/sweep/lift.yaml
vary:
  - {path: "objects[name=box].mass", values: [0.1, 0.3]}
  - {path: simulation.omega, values: [40, 60]}
  - {path: simulation.zeta, values: [0.9, 1.0]}
metrics: [grasp_success, cycle_time, energy]
