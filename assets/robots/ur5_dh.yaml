# Universal Robots UR5, kinematics only, from UR's published standard DH parameters
# ("Universal Robots DH parameters for calculations of kinematics and dynamics", UR support
# article; d1 0.089159, a2 -0.425, a3 -0.39225, d4 0.10915, d5 0.09465, d6 0.0823).
# Joint limits +-2 pi and 180 deg/s (UR5 datasheet); shoulder/elbow torque 150 N m, wrist 28 N m.
name: ur5_dh
dh_table:
  convention: standard
  rows:
    - {name: shoulder_pan, d: 0.089159, alpha: pi/2, limits: {lower: -2*pi, upper: 2*pi, velocity: pi, effort: 150}}
    - {name: shoulder_lift, a: -0.425, limits: {lower: -2*pi, upper: 2*pi, velocity: pi, effort: 150}}
    - {name: elbow, a: -0.39225, limits: {lower: -2*pi, upper: 2*pi, velocity: pi, effort: 150}}
    - {name: wrist_1, d: 0.10915, alpha: pi/2, limits: {lower: -2*pi, upper: 2*pi, velocity: pi, effort: 28}}
    - {name: wrist_2, d: 0.09465, alpha: -pi/2, limits: {lower: -2*pi, upper: 2*pi, velocity: pi, effort: 28}}
    - {name: wrist_3, d: 0.0823, limits: {lower: -2*pi, upper: 2*pi, velocity: pi, effort: 28}}
  end_effector: {name: tool0, kind: RTCP}
