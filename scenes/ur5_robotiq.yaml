# A shared real robot: the UR5 (Universal Robots' URDF) with the Robotiq 2F-85 on its tool0 frame
# (a URDF has no end effectors: a link named in `at:` stands for an RTCP there). The gripper's
# five mimic joints follow finger_joint. Models come from ${KLIMT_SHARED_ROBOTS} (set it, or keep
# the shared/robots folder beside the checkout). The arm goes down to a pick pose, the gripper
# closes, the arm carries, the gripper opens: the motions of a pick and place, in the air (the
# Robotiq's mesh colliders do not grasp reliably yet).
name: ur5_robotiq
robots:
  - {name: ur5, model: "${KLIMT_SHARED_ROBOTS}/ur5/ur_description/urdf/ur5.urdf", base: {xyz: [0, 0, 0]},
     initial: [0, -1.3, 1.4, -1.67, -1.5708, 0]}
  - {name: gripper, model: "${KLIMT_SHARED_ROBOTS}/robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf",
     mount: {on: ur5, at: tool0}, tcp: {name: grasp, link: robotiq_arg2f_base_link, xyz: [0, 0, 0.14]}}
program:
  - ptp: {robot: ur5, to: {xyz: [0.45, 0.11, 0.2], rpy: [3.14159, 0, 1.5708]}, speed: 0.5}
  - lin: {robot: ur5, to: {xyz: [0.45, 0.11, 0.035], rpy: [3.14159, 0, 1.5708]}, speed: 0.1}
  - grip: {robot: gripper, close: 0.7, speed: 0.5}
  - wait: 0.3
  - lin: {robot: ur5, to: {xyz: [0.45, 0.11, 0.15], rpy: [3.14159, 0, 1.5708]}, speed: 0.15}
  - lin: {robot: ur5, to: {xyz: [0.45, -0.11, 0.15], rpy: [3.14159, 0, 1.5708]}, speed: 0.15}
  - lin: {robot: ur5, to: {xyz: [0.45, -0.11, 0.036], rpy: [3.14159, 0, 1.5708]}, speed: 0.1}
  - grip: {robot: gripper, open: true, speed: 0.5}
  - lin: {robot: ur5, to: {xyz: [0.45, -0.11, 0.2], rpy: [3.14159, 0, 1.5708]}, speed: 0.15}
simulation:
  dt: 0.001
  controller: computed-torque
  settle: 0.5
camera: {position: [1.1, -0.9, 0.7], target: [0.35, 0, 0.15], fov: 40}
output: {video: true, fps: 30, size: [1280, 720], plots: true}
