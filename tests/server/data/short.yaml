# A short scene for the server tests (tests/server): the UR5 (kinematics-only DH model) moves its
# shoulder and elbow a little and a box rests on the ground beside it. Half a second simulated.
name: server_short
robots:
  - {name: arm, model: ../../../assets/robots/ur5_dh.yaml, base: {xyz: [0, 0, 0]}, initial: [0, -1.2, 1.2, 0, 0, 0]}
objects:
  - {name: box, box: [0.1, 0.1, 0.1], mass: 0.5, pose: {xyz: [0.5, 0.4, 0.05]}, color: [0.8, 0.3, 0.2, 1]}
program:
  - ptp: {robot: arm, to: [0.3, -1.0, 1.0, 0, 0, 0], speed: 1.0}
simulation: {dt: 0.001, controller: computed-torque, settle: 0.1}
output: {video: false, fps: 30, size: [320, 240], plots: false, keyframes: false, replay: false}
