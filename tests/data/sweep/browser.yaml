# Two variants with plots, for the report's browser test.
scene: lift.yaml
vary:
  - {path: "objects[name=box].mass", values: [0.1, 0.3]}
  - {path: output.plots, values: [true]}
rank: {by: energy, where: "grasp_success"}
