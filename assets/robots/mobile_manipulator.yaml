# Mobile manipulator of the paper's figure 6: a wheeled base with a 6-DoF arm on top.
# The base's planar motion is modelled as three joints: base_x (prismatic along world x), base_y
# (prismatic along world y), both on massless carrier links without geometry, then the chassis
# turning about z (base_yaw). So the base pose is (x, y, yaw) = (base_x, base_y, base_yaw) and the
# model has 3 + 6 = 9 independent dof. The wheels are fixed links (only geometry and mass; their
# rolling is not modelled). Original design for klimt; dimensions, limits and masses are round
# numbers.
#
# Frames: the chassis frame is on the floor under the chassis centre, z up, x forward. Chassis box
# 0.8 x 0.56 x 0.28 m with 0.08 m ground clearance, four wheels of radius 0.1 m. The arm's base sits
# on the chassis top at (0.2, 0, 0.36). The arm: axis 1 about z, axes 2, 3, 5 about y, axes 4, 6
# about x, spherical wrist; all its link frames are parallel to the chassis at q = 0, where the
# upper arm is vertical and the forearm points forward; the wrist centre is then at
# (0.56, 0, 0.93) and tool0 at (0.632, 0, 0.93) in the chassis frame, tool0's z axis along +x.
# Limits: base_x and base_y are bounded to +-10 m (a 20 m x 20 m floor) and base_yaw to +-2 pi so
# that every joint has finite bounds for sampling; widen them as needed. Velocity rad/s or m/s
# (arm velocities written as deg/s * pi/180), acceleration rad/s^2 or m/s^2, effort N m or N.
# Inertial data: uniform density over each link's visual primitives (com, inertia about the com,
# link frame).
name: mobile_manipulator
links:
  # massless carrier links: the explicit mass 0 keeps them massless in a URDF export
  - name: base_x
    joint: {type: prismatic, axis: [1, 0, 0]}
    limits: {lower: -10, upper: 10, velocity: 1.0, acceleration: 1.0, effort: 500}
    inertial: {mass: 0}
    successors:
      - {name: base_y, origin: {xyz: [0, 0, 0]}}
  - name: base_y
    joint: {type: prismatic, axis: [0, 1, 0]}
    limits: {lower: -10, upper: 10, velocity: 1.0, acceleration: 1.0, effort: 500}
    inertial: {mass: 0}
    successors:
      - {name: chassis, origin: {xyz: [0, 0, 0]}}
  - name: chassis
    joint: {type: revolute, axis: [0, 0, 1], name: base_yaw}
    limits: {lower: -2*pi, upper: 2*pi, velocity: 1.5, acceleration: 2.0, effort: 150}
    inertial: {mass: 90, com: [0.0007915, 0, 0.2204], inertia: [2.939, 5.405, 7.158, 0, -0.01208, 0]}
    visual:
      - {box: [0.8, 0.56, 0.28], origin: {xyz: [0, 0, 0.22]}, color: [0.95, 0.75, 0.1, 1]}
      - {cylinder: {radius: 0.04, length: 0.06}, origin: {xyz: [0.33, 0, 0.39]}, color: [0.08, 0.08, 0.08, 1]}
    collision:
      - {box: [0.8, 0.56, 0.28], origin: {xyz: [0, 0, 0.22]}}
      - {cylinder: {radius: 0.04, length: 0.06}, origin: {xyz: [0.33, 0, 0.39]}}
    successors:
      - {name: wheel_fl, origin: {xyz: [0.26, 0.31, 0.1]}}
      - {name: wheel_fr, origin: {xyz: [0.26, -0.31, 0.1]}}
      - {name: wheel_rl, origin: {xyz: [-0.26, 0.31, 0.1]}}
      - {name: wheel_rr, origin: {xyz: [-0.26, -0.31, 0.1]}}
      - {name: arm_base, origin: {xyz: [0.2, 0, 0.36]}}
  - name: wheel_fl
    inertial: {mass: 2.5, com: [0, 0, 0], inertia: [0.007, 0.0125, 0.007, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.1, length: 0.06}, origin: {rpy: [pi/2, 0, 0]}, color: [0.08, 0.08, 0.08, 1]}
    collision:
      - {cylinder: {radius: 0.1, length: 0.06}, origin: {rpy: [pi/2, 0, 0]}}
  - name: wheel_fr
    inertial: {mass: 2.5, com: [0, 0, 0], inertia: [0.007, 0.0125, 0.007, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.1, length: 0.06}, origin: {rpy: [pi/2, 0, 0]}, color: [0.08, 0.08, 0.08, 1]}
    collision:
      - {cylinder: {radius: 0.1, length: 0.06}, origin: {rpy: [pi/2, 0, 0]}}
  - name: wheel_rl
    inertial: {mass: 2.5, com: [0, 0, 0], inertia: [0.007, 0.0125, 0.007, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.1, length: 0.06}, origin: {rpy: [pi/2, 0, 0]}, color: [0.08, 0.08, 0.08, 1]}
    collision:
      - {cylinder: {radius: 0.1, length: 0.06}, origin: {rpy: [pi/2, 0, 0]}}
  - name: wheel_rr
    inertial: {mass: 2.5, com: [0, 0, 0], inertia: [0.007, 0.0125, 0.007, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.1, length: 0.06}, origin: {rpy: [pi/2, 0, 0]}, color: [0.08, 0.08, 0.08, 1]}
    collision:
      - {cylinder: {radius: 0.1, length: 0.06}, origin: {rpy: [pi/2, 0, 0]}}
  - name: arm_base
    inertial: {mass: 1.5, com: [0, 0, 0.03], inertia: [0.002559, 0.002559, 0.004219, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.075, length: 0.06}, origin: {xyz: [0, 0, 0.03]}, color: [0.3, 0.3, 0.32, 1]}
    collision:
      - {cylinder: {radius: 0.075, length: 0.06}, origin: {xyz: [0, 0, 0.03]}}
    successors:
      - {name: arm_link1, origin: {xyz: [0, 0, 0.06]}}
  - name: arm_link1
    joint: {type: revolute, axis: [0, 0, 1], name: arm_j1}
    limits: {lower: -180*pi/180, upper: 180*pi/180, velocity: 150*pi/180, acceleration: 8, effort: 60}
    inertial: {mass: 3, com: [0, 0, 0.06], inertia: [0.006769, 0.006769, 0.006338, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.065, length: 0.12}, origin: {xyz: [0, 0, 0.06]}, color: [0.95, 0.75, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.065, length: 0.12}, origin: {xyz: [0, 0, 0.06]}}
    successors:
      - {name: arm_link2, origin: {xyz: [0, 0, 0.12]}}
  - name: arm_link2
    joint: {type: revolute, axis: [0, 1, 0], name: arm_j2}
    limits: {lower: -120*pi/180, upper: 120*pi/180, velocity: 150*pi/180, acceleration: 8, effort: 80}
    inertial: {mass: 3.5, com: [0, 0, 0.1531], inertia: [0.07311, 0.07207, 0.00566, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.06, length: 0.13}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.08, 0.09, 0.35], origin: {xyz: [0, 0, 0.175]}, color: [0.95, 0.75, 0.1, 1]}
      - {cylinder: {radius: 0.05, length: 0.11}, origin: {xyz: [0, 0, 0.35], rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
    collision:
      - {cylinder: {radius: 0.06, length: 0.13}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.08, 0.09, 0.35], origin: {xyz: [0, 0, 0.175]}}
      - {cylinder: {radius: 0.05, length: 0.11}, origin: {xyz: [0, 0, 0.35], rpy: [pi/2, 0, 0]}}
    successors:
      - {name: arm_link3, origin: {xyz: [0, 0, 0.35]}}
  - name: arm_link3
    joint: {type: revolute, axis: [0, 1, 0], name: arm_j3}
    limits: {lower: -150*pi/180, upper: 150*pi/180, velocity: 150*pi/180, acceleration: 8, effort: 40}
    inertial: {mass: 1.8, com: [0.03, 0, 0.03], inertia: [0.00366, 0.0051, 0.00444, 0, 0, 0]}
    visual:
      - {box: [0.14, 0.1, 0.12], origin: {xyz: [0.03, 0, 0.03]}, color: [0.95, 0.75, 0.1, 1]}
    collision:
      - {box: [0.14, 0.1, 0.12], origin: {xyz: [0.03, 0, 0.03]}}
    successors:
      - {name: arm_link4, origin: {xyz: [0.09, 0, 0.04]}}
  - name: arm_link4
    joint: {type: revolute, axis: [1, 0, 0], name: arm_j4}
    limits: {lower: -180*pi/180, upper: 180*pi/180, velocity: 200*pi/180, acceleration: 12, effort: 12}
    inertial: {mass: 1.4, com: [0.12, 0, 0], inertia: [0.00112, 0.00728, 0.00728, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.04, length: 0.24}, origin: {xyz: [0.12, 0, 0], rpy: [0, pi/2, 0]}, color: [0.95, 0.75, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.04, length: 0.24}, origin: {xyz: [0.12, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: arm_link5, origin: {xyz: [0.27, 0, 0]}}
  - name: arm_link5
    joint: {type: revolute, axis: [0, 1, 0], name: arm_j5}
    limits: {lower: -120*pi/180, upper: 120*pi/180, velocity: 200*pi/180, acceleration: 12, effort: 12}
    inertial: {mass: 0.6, com: [0.008192, 0, 0], inertia: [0.0004011, 0.0004645, 0.0004933, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.037, length: 0.07}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {cylinder: {radius: 0.03, length: 0.04}, origin: {xyz: [0.03, 0, 0], rpy: [0, pi/2, 0]}, color: [0.95, 0.75, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.037, length: 0.07}, origin: {rpy: [pi/2, 0, 0]}}
      - {cylinder: {radius: 0.03, length: 0.04}, origin: {xyz: [0.03, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: arm_link6, origin: {xyz: [0.06, 0, 0]}}
  - name: arm_link6
    joint: {type: revolute, axis: [1, 0, 0], name: arm_j6}
    limits: {lower: -350*pi/180, upper: 350*pi/180, velocity: 250*pi/180, acceleration: 15, effort: 6}
    inertial: {mass: 0.1, com: [0.006, 0, 0], inertia: [3.125e-5, 1.683e-5, 1.683e-5, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.025, length: 0.012}, origin: {xyz: [0.006, 0, 0], rpy: [0, pi/2, 0]}, color: [0.7, 0.7, 0.72, 1]}
    collision:
      - {cylinder: {radius: 0.025, length: 0.012}, origin: {xyz: [0.006, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: tool0, origin: {xyz: [0.012, 0, 0], rpy: [0, pi/2, 0]}}
end_effectors:
  - {name: tool0, kind: RTCP}
bases:
  - {name: base_x, origin: {xyz: [0, 0, 0]}}
