# Section 3.3 of the paper (figure 2): the two-finger gripper M1 mounted on the RTCP of M2. M2
# turns its one link, M1's jaws close and open (its left jaw depends on the right, d_fct(x) = -x).
name: paper_m1_on_m2
robots:
  - {name: m2, model: ../assets/paper/m2.yaml, base: {xyz: [0, 0, 0]}}
  - {name: m1, model: ../assets/paper/m1.yaml, mount: {on: m2, at: RTCP}}
program:
  - ptp: {robot: m2, to: [1.5708], speed: 0.5}
  - grip: {robot: m1, close: 0.004, speed: 0.5}
  - wait: 0.3
  - ptp: {robot: m2, to: [-1.5708], speed: 0.6}
  - grip: {robot: m1, open: true, speed: 0.5}
  - wait: 0.3
  - grip: {robot: m1, to: 0.04, speed: 0.5}
  - ptp: {robot: m2, to: [0], speed: 0.5}
simulation: {dt: 0.001, controller: computed-torque, settle: 0.3}
camera: {position: [0.45, -0.35, 0.35], target: [0, 0, 0.12], fov: 40}
output: {video: true, fps: 30, size: [1280, 720], plots: true}
