# Franka Emika Panda arm, kinematics only, from Franka's published modified (Craig) DH table
# (Franka Control Interface documentation, "Robot and interface specifications"):
# a 0, 0, 0, 0.0825, -0.0825, 0, 0.088; d 0.333, 0, 0.316, 0, 0.384, 0, 0;
# alpha 0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2; flange d = 0.107.
# Joint position and velocity limits from the same page.
name: panda_dh
dh_table:
  convention: modified
  rows:
    - {name: panda_joint1, d: 0.333, limits: {lower: -2.8973, upper: 2.8973, velocity: 2.175, effort: 87}}
    - {name: panda_joint2, alpha: -pi/2, limits: {lower: -1.7628, upper: 1.7628, velocity: 2.175, effort: 87}}
    - {name: panda_joint3, alpha: pi/2, d: 0.316, limits: {lower: -2.8973, upper: 2.8973, velocity: 2.175, effort: 87}}
    - {name: panda_joint4, a: 0.0825, alpha: pi/2, value: -1.5708, limits: {lower: -3.0718, upper: -0.0698, velocity: 2.175, effort: 87}}
    - {name: panda_joint5, a: -0.0825, alpha: -pi/2, d: 0.384, limits: {lower: -2.8973, upper: 2.8973, velocity: 2.61, effort: 12}}
    - {name: panda_joint6, alpha: pi/2, limits: {lower: -0.0175, upper: 3.7525, velocity: 2.61, effort: 12}}
    - {name: panda_joint7, a: 0.088, alpha: pi/2, limits: {lower: -2.8973, upper: 2.8973, velocity: 2.61, effort: 12}}
  end_effector: {name: flange, kind: RTCP, origin: {xyz: [0, 0, 0.107]}}
