# The demo (scenes/demo.yaml) over the box's mass and the computed-torque controller's omega:
# a grid of 3 x 2 = 6 variants, ranked by the actuators' energy among those that put the box
# where it belongs.
#   build/klimt sweep scenes/sweeps/box_and_gains.yaml --no-video      # out/box_and_gains/
scene: ../demo.yaml
vary:
  - {path: "objects[name=box].mass", values: [0.2, 0.6, 1.0]}
  - {path: simulation.omega, values: [40, 60]}
metrics: [grasp_success, place_error, cycle_time, max_tracking_error, peak_torque_ratio, energy]
rank: {by: energy, where: "grasp_success"}
