# A shared real robot: the UR5 (Universal Robots' URDF) with the Robotiq 2F-85 on its tool0 frame
# (a URDF has no end effectors: a link named in `at:` stands for an RTCP there). The gripper's
# five mimic joints follow finger_joint. Models come from ${KLIMT_SHARED_ROBOTS} (set it, or keep
# the shared/robots folder beside the checkout).
#
# A pick and place through contact and friction (no attach): the arm comes down over a 5 cm cube
# on a table, which stands 5 mm off the TCP along the closing direction (world x), the gripper
# closes on it (one pad touches first and pushes the cube to the middle, then both squeeze 8 to
# 19 N), the arm lifts it, carries it 22 cm and puts it down, the gripper opens. `effort: 2` is the squeeze
# of finger_joint, 2 N m, about 19 N a pad (the 2F-85 grips with 20 to 235 N).
name: ur5_robotiq
robots:
  - {name: ur5, model: "${KLIMT_SHARED_ROBOTS}/ur5/ur_description/urdf/ur5.urdf", base: {xyz: [0, 0, 0]},
     initial: [0, -1.3, 1.4, -1.67, -1.5708, 0]}
  - {name: gripper, model: "${KLIMT_SHARED_ROBOTS}/robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf",
     mount: {on: ur5, at: tool0}, tcp: {name: grasp, link: robotiq_arg2f_base_link, xyz: [0, 0, 0.14]}}
objects:
  - {name: table, box: [0.4, 0.6, 0.1], mass: 0, pose: {xyz: [0.45, 0, 0.05]}, color: [0.55, 0.42, 0.3, 1]}
  - {name: cube, box: [0.05, 0.05, 0.05], mass: 0.1, friction: 1.0, pose: {xyz: [0.455, 0.11, 0.125]},
     color: [0.85, 0.2, 0.15, 1], place: [0.45, -0.11, 0.125]}
program:
  - ptp: {robot: ur5, to: {xyz: [0.45, 0.11, 0.25], rpy: [3.14159, 0, 1.5708]}, speed: 0.5}
  - lin: {robot: ur5, to: {xyz: [0.45, 0.11, 0.125], rpy: [3.14159, 0, 1.5708]}, speed: 0.1}
  - grip: {robot: gripper, close: 0.7, effort: 2, speed: 0.5}
  - wait: 0.3
  - lin: {robot: ur5, to: {xyz: [0.45, 0.11, 0.25], rpy: [3.14159, 0, 1.5708]}, speed: 0.15}
  - lin: {robot: ur5, to: {xyz: [0.45, -0.11, 0.25], rpy: [3.14159, 0, 1.5708]}, speed: 0.15}
  - lin: {robot: ur5, to: {xyz: [0.45, -0.11, 0.126], rpy: [3.14159, 0, 1.5708]}, speed: 0.1}
  - grip: {robot: gripper, open: true, effort: 2, speed: 0.5}
  - lin: {robot: ur5, to: {xyz: [0.45, -0.11, 0.25], rpy: [3.14159, 0, 1.5708]}, speed: 0.15}
simulation:
  dt: 0.001
  controller: computed-torque
  settle: 0.5
camera: {position: [1.1, -0.9, 0.7], target: [0.35, 0, 0.15], fov: 40}
output: {video: true, fps: 30, size: [1280, 720], plots: true}
