# Twelve random draws (a fixed seed: the same twelve every time) of how hard the hand squeezes
# (the gripper joint's target) and how stiff its position loop is, paired with the box's friction.
scene: ../demo.yaml
mode: random
samples: 12
seed: 7
vary:
  - {path: "program[2].grip.close", range: [0.15, 0.4]}
  - {path: "simulation.gains[0].kp", values: [20000, 50000, 100000]}
  - {path: "objects[name=box].friction", range: [0.3, 0.9]}
metrics: [grasp_success, place_error, max_tracking_error, peak_torque_ratio]
rank: {by: place_error, where: "grasp_success"}
