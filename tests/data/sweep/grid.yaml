# 2 x 2: the box's mass and the controller's omega.
scene: lift.yaml
vary:
  - {path: "objects[name=box].mass", values: [0.1, 0.3]}
  - {path: simulation.omega, values: [40, 60]}
metrics: [grasp_success, place_error, cycle_time, max_tracking_error, peak_torque_ratio, energy]
rank: {by: energy, where: "grasp_success"}
