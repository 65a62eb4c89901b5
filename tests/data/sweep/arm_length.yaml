# The upper arm (link2 -> link3) 0.6 m as built and 0.7 m, in the robot file.
scene: lift.yaml
vary:
  - {robot: arm, path: "links[name=link2].successors[0].origin.xyz[2]", values: [0.6, 0.7]}
metrics: [grasp_success, cycle_time, peak_torque_ratio]
