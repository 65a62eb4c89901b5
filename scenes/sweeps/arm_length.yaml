# The demo's arm with a shorter and a longer upper arm: link2's successor (the elbow) moved along
# the upper arm in the robot file (assets/robots/industrial6.yaml, 0.6 m as built). Each variant
# writes its edited robot file beside its scene (out/arm_length/variants/NNN.arm.yaml).
scene: ../demo.yaml
vary:
  - {robot: arm, path: "links[name=link2].successors[0].origin.xyz[2]", values: [0.5, 0.6, 0.7]}
metrics: [grasp_success, place_error, cycle_time, peak_torque_ratio, energy, "overall.joints[name=a2].max_torque"]
rank: {by: peak_torque_ratio, where: "grasp_success and place_error < 0.01"}
