# The paper's figure 6: a mobile manipulator drives to a table, picks a can with its suction tool
# (attach/detach: the tool holds the can rigidly), drives sideways with it and puts it down again.
name: mobile
robots:
  - {name: rover, model: ../assets/robots/mobile_manipulator.yaml, base: {xyz: [0, 0, 0]}}
objects:
  - {name: table, box: [0.6, 1.2, 0.4], mass: 0, pose: {xyz: [1.95, 0.2, 0.2]}, color: [0.55, 0.42, 0.3, 1]}
  - {name: can, cylinder: {radius: 0.03, length: 0.1}, mass: 0.3, friction: 0.8, pose: {xyz: [1.83, 0, 0.45]},
     color: [0.2, 0.45, 0.85, 1], place: [1.83, 0.4, 0.45]}
program:
  # Drive while the arm folds into a pose with the suction tool pointing down.
  - ptp: {robot: rover, to: {base_x: 1.2, arm_j2: 0.4, arm_j3: 0.4, arm_j5: 0.7708}, speed: 0.8}
  - lin: {robot: rover, to: {xyz: [1.83, 0, 0.62], rpy: [0, 3.14159, 0]}, speed: 0.2}
  - lin: {robot: rover, to: {xyz: [1.83, 0, 0.5005], rpy: [0, 3.14159, 0]}, speed: 0.1}
  - attach: {object: can, to: rover}
  - lin: {robot: rover, to: {xyz: [1.83, 0, 0.62], rpy: [0, 3.14159, 0]}, speed: 0.2}
  - ptp: {robot: rover, to: {base_y: 0.4}, speed: 0.6}
  - lin: {robot: rover, to: {xyz: [1.83, 0.4, 0.5015], rpy: [0, 3.14159, 0]}, speed: 0.1}
  - detach: can
  - lin: {robot: rover, to: {xyz: [1.83, 0.4, 0.62], rpy: [0, 3.14159, 0]}, speed: 0.2}
  - ptp: {robot: rover, to: [0, 0, 0, 0, 0, 0, 0, 0, 0], speed: 0.6}
simulation: {dt: 0.001, controller: computed-torque, settle: 0.5}
camera: {position: [3.4, -2.4, 2.0], target: [1.2, 0.1, 0.5], fov: 40}
output: {video: true, fps: 30, size: [1280, 720], plots: true}
