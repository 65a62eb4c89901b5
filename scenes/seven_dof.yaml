# The paper's figure 5: a 7-DoF arm with a prismatic lift and six revolute joints (P-R-R-R-R-R-R).
# It traces a line and an arc over a workbench with its tool pointing down, lifts on its column
# (the redundant prismatic joint) and returns home.
name: seven_dof
robots:
  - {name: arm, model: ../assets/robots/seven_dof.yaml, base: {xyz: [0, 0, 0]},
     initial: {lift: 0.45, shoulder_pitch: 0.3, elbow_pitch: 0.9, wrist_pitch: 0.37}}
objects:
  - {name: bench, box: [0.5, 0.9, 0.35], mass: 0, pose: {xyz: [0.85, 0, 0.175]}, color: [0.45, 0.5, 0.55, 1]}
program:
  - ptp: {robot: arm, to: {xyz: [0.75, -0.3, 0.45], rpy: [0, 3.14159, 0]}, speed: 0.5}
  - lin: {robot: arm, to: {xyz: [0.75, 0.3, 0.45], rpy: [0, 3.14159, 0]}, speed: 0.2}
  - circ: {robot: arm, via: {xyz: [0.6, 0.15, 0.45]}, to: {xyz: [0.75, 0.0, 0.45]}, speed: 0.15}
  - ptp: {robot: arm, to: {lift: 0.5}, speed: 0.6}
  - lin: {robot: arm, to: {xyz: [0.85, 0.0, 0.75], rpy: [0, 3.14159, 0]}, speed: 0.2}
  - ptp: {robot: arm, to: [0.45, 0, 0.3, 0.9, 0, 0.37, 0], speed: 0.5}
simulation: {dt: 0.001, controller: computed-torque, settle: 0.3}
camera: {position: [2.2, -1.6, 1.6], target: [0.55, 0, 0.75], fov: 40}
output: {video: true, fps: 30, size: [1280, 720], plots: true}
