# A short piece of the demo for the sweep tests: the arm with the four-finger hand grips the box
# and lifts it (about 4 s simulated).
name: lift
robots:
  - {name: arm, model: ../../../assets/robots/industrial6.yaml, base: {xyz: [0, 0, 0]}}
  - {name: hand, model: ../../../assets/grippers/four_finger.yaml, mount: {on: arm, at: RTCP}}
objects:
  - {name: table, box: [0.5, 1.2, 0.4], mass: 0, friction: 0.8, pose: {xyz: [0.75, 0, 0.2]}}
  - {name: box, box: [0.05, 0.05, 0.05], mass: 0.2, friction: 0.8, pose: {xyz: [0.7, -0.35, 0.425]}}
program:
  - ptp: {robot: arm, to: {xyz: [0.7, -0.35, 0.5], rpy: [3.14159, 0, 0]}, speed: 0.8}
  - lin: {robot: arm, to: {xyz: [0.7, -0.35, 0.445], rpy: [3.14159, 0, 0]}, speed: 0.2}
  - grip: {robot: hand, close: 0.3, speed: 0.6}
  - lin: {robot: arm, to: {xyz: [0.7, -0.35, 0.5], rpy: [3.14159, 0, 0]}, speed: 0.2}
simulation:
  dt: 0.001
  gains:
    - {robot: hand, joint: f1_proximal, kp: 100000, kd: 630}
  settle: 0.2
output: {video: false, plots: false, size: [320, 240], fps: 10}
