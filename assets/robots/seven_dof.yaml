# 7-DoF arm of the paper's figure 5, mixing a prismatic and revolute joints (P-R-R-R-R-R-R): a
# carriage lifts along a vertical column (lift), then shoulder yaw, shoulder pitch, elbow pitch and
# a roll-pitch-roll wrist. The lift and the pitch joints make it redundant for 6-D tool poses.
# Original design for klimt; dimensions, limits and masses are round numbers.
#
# Frames: all link frames are parallel to the world at q = 0 (z up, x forward); the arm then
# points horizontally along +x. Joint axes: lift z (metres), shoulder_yaw z, shoulder_pitch,
# elbow_pitch and wrist_pitch y, wrist_roll and tool_roll x. At q = 0: shoulder_yaw at
# (0.2, 0, 0.46), shoulder_pitch at (0.2, 0, 0.6), elbow at (0.6, 0, 0.6), wrist_pitch at
# (0.99, 0, 0.6), tool0 at (1.07, 0, 0.6) with its z axis along +x. The lift adds 0 .. 0.6 m in z.
# Inertial data: uniform density over each link's visual primitives (com, inertia about the com,
# link frame). Collision shapes include capsules (length = the cylindrical part between the two
# cap centres, along the shape's z axis); note that URDF has no capsule, so this file does not
# convert to URDF as it is.
name: seven_dof
links:
  - name: column
    inertial: {mass: 45, com: [0, 0, 0.4343], inertia: [6.463, 6.463, 0.5216, 0, 0, 0]}
    visual:
      - {box: [0.45, 0.45, 0.04], origin: {xyz: [0, 0, 0.02]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.14, 0.14, 1.1], origin: {xyz: [0, 0, 0.59]}, color: [0.88, 0.88, 0.9, 1]}
    collision:
      - {box: [0.45, 0.45, 0.04], origin: {xyz: [0, 0, 0.02]}}
      - {box: [0.14, 0.14, 1.1], origin: {xyz: [0, 0, 0.59]}}
    successors:
      - {name: carriage, origin: {xyz: [0, 0, 0.35]}}
  - name: carriage
    joint: {type: prismatic, axis: [0, 0, 1], name: lift}
    limits: {lower: 0, upper: 0.6, velocity: 0.25, acceleration: 1.0, effort: 800}
    inertial: {mass: 10, com: [0.15, 0, 0], inertia: [0.08067, 0.06167, 0.06167, 0, 0, 0]}
    visual:
      - {box: [0.16, 0.22, 0.22], origin: {xyz: [0.15, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
    collision:
      - {box: [0.16, 0.22, 0.22], origin: {xyz: [0.15, 0, 0]}}
    successors:
      - {name: shoulder, origin: {xyz: [0.2, 0, 0.11]}}
  - name: shoulder
    joint: {type: revolute, axis: [0, 0, 1], name: shoulder_yaw}
    limits: {lower: -170*pi/180, upper: 170*pi/180, velocity: 120*pi/180, acceleration: 6, effort: 150}
    inertial: {mass: 3.5, com: [0, 0, 0.05], inertia: [0.007204, 0.007204, 0.008575, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.07, length: 0.1}, origin: {xyz: [0, 0, 0.05]}, color: [0.2, 0.4, 0.8, 1]}
    collision:
      - {cylinder: {radius: 0.07, length: 0.1}, origin: {xyz: [0, 0, 0.05]}}
    successors:
      - {name: upper_arm, origin: {xyz: [0, 0, 0.14]}}
  - name: upper_arm
    joint: {type: revolute, axis: [0, 1, 0], name: shoulder_pitch}
    limits: {lower: -120*pi/180, upper: 120*pi/180, velocity: 120*pi/180, acceleration: 6, effort: 120}
    inertial: {mass: 4, com: [0.1763, 0, 0], inertia: [0.006816, 0.1053, 0.1063, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.06, length: 0.14}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.4, 0.08, 0.09], origin: {xyz: [0.2, 0, 0]}, color: [0.2, 0.4, 0.8, 1]}
      - {cylinder: {radius: 0.05, length: 0.12}, origin: {xyz: [0.4, 0, 0], rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
    collision:
      - {capsule: {radius: 0.065, length: 0.4}, origin: {xyz: [0.2, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: forearm, origin: {xyz: [0.4, 0, 0]}}
  - name: forearm
    joint: {type: revolute, axis: [0, 1, 0], name: elbow_pitch}
    limits: {lower: -150*pi/180, upper: 150*pi/180, velocity: 150*pi/180, acceleration: 8, effort: 60}
    inertial: {mass: 2.2, com: [0.16, 0, 0], inertia: [0.00176, 0.01525, 0.01525, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.04, length: 0.28}, origin: {xyz: [0.16, 0, 0], rpy: [0, pi/2, 0]}, color: [0.2, 0.4, 0.8, 1]}
    collision:
      - {capsule: {radius: 0.045, length: 0.28}, origin: {xyz: [0.16, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: wrist1, origin: {xyz: [0.32, 0, 0]}}
  - name: wrist1
    joint: {type: revolute, axis: [1, 0, 0], name: wrist_roll}
    limits: {lower: -180*pi/180, upper: 180*pi/180, velocity: 200*pi/180, acceleration: 10, effort: 20}
    inertial: {mass: 0.8, com: [0.025, 0, 0], inertia: [0.00064, 0.0004867, 0.0004867, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.04, length: 0.05}, origin: {xyz: [0.025, 0, 0], rpy: [0, pi/2, 0]}, color: [0.3, 0.3, 0.32, 1]}
    collision:
      - {cylinder: {radius: 0.04, length: 0.05}, origin: {xyz: [0.025, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: wrist2, origin: {xyz: [0.07, 0, 0]}}
  - name: wrist2
    joint: {type: revolute, axis: [0, 1, 0], name: wrist_pitch}
    limits: {lower: -120*pi/180, upper: 120*pi/180, velocity: 200*pi/180, acceleration: 10, effort: 20}
    inertial: {mass: 0.6, com: [0.00806, 0, 0], inertia: [0.000441, 0.0004326, 0.0005323, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.035, length: 0.08}, origin: {rpy: [pi/2, 0, 0]}, color: [0.2, 0.4, 0.8, 1]}
      - {cylinder: {radius: 0.03, length: 0.04}, origin: {xyz: [0.03, 0, 0], rpy: [0, pi/2, 0]}, color: [0.2, 0.4, 0.8, 1]}
    collision:
      - {sphere: {radius: 0.045}}
    successors:
      - {name: wrist3, origin: {xyz: [0.06, 0, 0]}}
  - name: wrist3
    joint: {type: revolute, axis: [1, 0, 0], name: tool_roll}
    limits: {lower: -350*pi/180, upper: 350*pi/180, velocity: 300*pi/180, acceleration: 15, effort: 10}
    inertial: {mass: 0.2, com: [0.01, 0, 0], inertia: [9e-5, 5.167e-5, 5.167e-5, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.03, length: 0.02}, origin: {xyz: [0.01, 0, 0], rpy: [0, pi/2, 0]}, color: [0.7, 0.7, 0.72, 1]}
    collision:
      - {cylinder: {radius: 0.03, length: 0.02}, origin: {xyz: [0.01, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: tool0, origin: {xyz: [0.02, 0, 0], rpy: [0, pi/2, 0]}}
end_effectors:
  - {name: tool0, kind: RTCP}
bases:
  - {name: column, origin: {xyz: [0, 0, 0]}}
