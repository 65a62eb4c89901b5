# The second variant's first target is out of reach: it fails, the others run.
scene: lift.yaml
vary:
  - {path: "program[0].ptp.to.xyz", values: [[0.7, -0.35, 0.5], [3.0, 0, 0.5], [0.7, -0.35, 0.52]]}
metrics: [grasp_success, cycle_time]
