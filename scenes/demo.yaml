# The main job (the paper's figure 4): a 6-axis industrial arm carries the four-finger gripper on
# its RTCP, picks a box from a table, carries it over and puts it down 0.7 m further on.
# Run it with `build/klimt run` (this is the default scene); outputs land in out/demo/.
name: demo
robots:
  - {name: arm, model: ../assets/robots/industrial6.yaml, base: {xyz: [0, 0, 0]}}
  - {name: hand, model: ../assets/grippers/four_finger.yaml, mount: {on: arm, at: RTCP}}
objects:
  - {name: table, box: [0.5, 1.2, 0.4], mass: 0, friction: 0.8, pose: {xyz: [0.75, 0, 0.2]}, color: [0.55, 0.42, 0.3, 1]}
  - {name: box, box: [0.05, 0.05, 0.05], mass: 0.2, friction: 0.8, pose: {xyz: [0.7, -0.35, 0.425]},
     color: [0.85, 0.2, 0.15, 1], place: [0.7, 0.35, 0.425]}
program:
  # Cartesian targets of the arm place the hand's grasp frame (grasp_center); tool pointing down.
  - ptp: {robot: arm, to: {xyz: [0.7, -0.35, 0.6], rpy: [3.14159, 0, 0]}, speed: 0.5}
  - lin: {robot: arm, to: {xyz: [0.7, -0.35, 0.445], rpy: [3.14159, 0, 0]}, speed: 0.15}
  # The fingertips touch the 5 cm box at about 0.11 rad; the target 0.3 makes them squeeze.
  - grip: {robot: hand, close: 0.3, speed: 0.4}
  - wait: 0.3
  - lin: {robot: arm, to: {xyz: [0.7, -0.35, 0.6], rpy: [3.14159, 0, 0]}, speed: 0.2}
  - lin: {robot: arm, to: {xyz: [0.7, 0.35, 0.6], rpy: [3.14159, 0, 0]}, speed: 0.35}
  - lin: {robot: arm, to: {xyz: [0.7, 0.35, 0.447], rpy: [3.14159, 0, 0]}, speed: 0.15}
  - grip: {robot: hand, open: true, speed: 0.4}
  - lin: {robot: arm, to: {xyz: [0.7, 0.35, 0.6], rpy: [3.14159, 0, 0]}, speed: 0.2}
  - ptp: {robot: arm, to: [0, 0, 0, 0, 0, 0], speed: 0.5}
simulation:
  dt: 0.001
  controller: computed-torque
  # The fingers squeeze: a stiff position loop on the gripper joint, so that its torque runs into
  # the 3 N m effort limit once the fingertips touch the box (a force-limited grasp).
  gains:
    - {robot: hand, joint: f1_proximal, kp: 100000, kd: 630}
  settle: 0.5
camera: {position: [1.6, -1.1, 1.2], target: [0.62, 0.0, 0.5], fov: 40}
# FXAA: anti-aliased edges; the demo still runs within real time on two free cores.
output: {video: true, fps: 30, size: [1280, 720], plots: true, antialias: fxaa}
