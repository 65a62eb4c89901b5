# Four-finger gripper of the paper's figure 4: a palm carries four fingers spaced 90 degrees around
# its axis, each with a proximal and a distal phalanx. Only f1_proximal is independent; the three
# other proximal joints follow it one to one (fn "x") and all four distal joints follow it with
# ratio 0.8 (fn "0.8*x"), as a tendon or linkage drive would couple them. So the gripper has 1
# independent dof and 7 dependent joints. Original design for klimt; dimensions are round numbers.
#
# Frames: the base is the palm link at the origin, z along the approach direction; mount it on an
# arm's RTCP. The palm is a disc of radius 0.055 m and height 0.04 m. Finger k's knuckle sits on the
# palm's top face at radius 0.045 m, at angle (k-1)*90 deg about z; its frame is turned by that angle,
# so its x axis points radially outward, and both joints turn about -y: positive values close the
# finger towards the palm axis, negative values open it. Proximal phalanx 0.05 m, distal 0.035 m
# plus a fingertip pad. The fingertips meet near q = 0.3 rad.
# grasp_center (VTCP) is on the palm axis, 0.1 m above the palm's base, between the fingers.
# Inertial data: uniform density over each link's visual primitives.
name: four_finger
links:
  - name: palm
    inertial: {mass: 0.4, com: [0, 0, 0.02], inertia: [0.0003558, 0.0003558, 0.000605, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.055, length: 0.04}, origin: {xyz: [0, 0, 0.02]}, color: [0.3, 0.3, 0.32, 1]}
    collision:
      - {cylinder: {radius: 0.055, length: 0.04}, origin: {xyz: [0, 0, 0.02]}}
    successors:
      - {name: f1_proximal, origin: {xyz: [0.045, 0, 0.04]}}
      - {name: f2_proximal, origin: {xyz: [0, 0.045, 0.04], rpy: [0, 0, pi/2]}}
      - {name: f3_proximal, origin: {xyz: [-0.045, 0, 0.04], rpy: [0, 0, pi]}}
      - {name: f4_proximal, origin: {xyz: [0, -0.045, 0.04], rpy: [0, 0, -pi/2]}}
      - {name: grasp_center, origin: {xyz: [0, 0, 0.1]}}
  - name: f1_proximal
    joint: {type: revolute, axis: [0, -1, 0]}
    limits: {lower: -0.35, upper: 0.35, velocity: 1.5, acceleration: 10, effort: 3}
    inertial: {mass: 0.03, com: [0, 0, 0.01897], inertia: [9.131e-6, 8.953e-6, 1.442e-6, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.009, length: 0.018}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.016, 0.018, 0.05], origin: {xyz: [0, 0, 0.025]}, color: [0.75, 0.76, 0.78, 1]}
    collision:
      - {cylinder: {radius: 0.009, length: 0.018}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.016, 0.018, 0.05], origin: {xyz: [0, 0, 0.025]}}
    successors:
      - {name: f1_distal, origin: {xyz: [0, 0, 0.05]}}
  - name: f1_distal
    joint: {type: revolute, axis: [0, -1, 0]}
    depends: {on: [f1_proximal], fn: "0.8*x"}
    limits: {lower: -0.28, upper: 0.28, velocity: 1.2, acceleration: 8, effort: 2}
    inertial: {mass: 0.02, com: [0, 0, 0.01608], inertia: [4.178e-6, 4.093e-6, 7.125e-7, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.008, length: 0.016}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.014, 0.016, 0.035], origin: {xyz: [0, 0, 0.0175]}, color: [0.75, 0.76, 0.78, 1]}
      - {sphere: {radius: 0.008}, origin: {xyz: [0, 0, 0.035]}, color: [0.1, 0.1, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.008, length: 0.016}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.014, 0.016, 0.035], origin: {xyz: [0, 0, 0.0175]}}
      - {sphere: {radius: 0.008}, origin: {xyz: [0, 0, 0.035]}}
  - name: f2_proximal
    joint: {type: revolute, axis: [0, -1, 0]}
    depends: {on: [f1_proximal], fn: "x"}
    limits: {lower: -0.35, upper: 0.35, velocity: 1.5, acceleration: 10, effort: 3}
    inertial: {mass: 0.03, com: [0, 0, 0.01897], inertia: [9.131e-6, 8.953e-6, 1.442e-6, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.009, length: 0.018}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.016, 0.018, 0.05], origin: {xyz: [0, 0, 0.025]}, color: [0.75, 0.76, 0.78, 1]}
    collision:
      - {cylinder: {radius: 0.009, length: 0.018}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.016, 0.018, 0.05], origin: {xyz: [0, 0, 0.025]}}
    successors:
      - {name: f2_distal, origin: {xyz: [0, 0, 0.05]}}
  - name: f2_distal
    joint: {type: revolute, axis: [0, -1, 0]}
    depends: {on: [f1_proximal], fn: "0.8*x"}
    limits: {lower: -0.28, upper: 0.28, velocity: 1.2, acceleration: 8, effort: 2}
    inertial: {mass: 0.02, com: [0, 0, 0.01608], inertia: [4.178e-6, 4.093e-6, 7.125e-7, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.008, length: 0.016}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.014, 0.016, 0.035], origin: {xyz: [0, 0, 0.0175]}, color: [0.75, 0.76, 0.78, 1]}
      - {sphere: {radius: 0.008}, origin: {xyz: [0, 0, 0.035]}, color: [0.1, 0.1, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.008, length: 0.016}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.014, 0.016, 0.035], origin: {xyz: [0, 0, 0.0175]}}
      - {sphere: {radius: 0.008}, origin: {xyz: [0, 0, 0.035]}}
  - name: f3_proximal
    joint: {type: revolute, axis: [0, -1, 0]}
    depends: {on: [f1_proximal], fn: "x"}
    limits: {lower: -0.35, upper: 0.35, velocity: 1.5, acceleration: 10, effort: 3}
    inertial: {mass: 0.03, com: [0, 0, 0.01897], inertia: [9.131e-6, 8.953e-6, 1.442e-6, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.009, length: 0.018}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.016, 0.018, 0.05], origin: {xyz: [0, 0, 0.025]}, color: [0.75, 0.76, 0.78, 1]}
    collision:
      - {cylinder: {radius: 0.009, length: 0.018}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.016, 0.018, 0.05], origin: {xyz: [0, 0, 0.025]}}
    successors:
      - {name: f3_distal, origin: {xyz: [0, 0, 0.05]}}
  - name: f3_distal
    joint: {type: revolute, axis: [0, -1, 0]}
    depends: {on: [f1_proximal], fn: "0.8*x"}
    limits: {lower: -0.28, upper: 0.28, velocity: 1.2, acceleration: 8, effort: 2}
    inertial: {mass: 0.02, com: [0, 0, 0.01608], inertia: [4.178e-6, 4.093e-6, 7.125e-7, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.008, length: 0.016}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.014, 0.016, 0.035], origin: {xyz: [0, 0, 0.0175]}, color: [0.75, 0.76, 0.78, 1]}
      - {sphere: {radius: 0.008}, origin: {xyz: [0, 0, 0.035]}, color: [0.1, 0.1, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.008, length: 0.016}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.014, 0.016, 0.035], origin: {xyz: [0, 0, 0.0175]}}
      - {sphere: {radius: 0.008}, origin: {xyz: [0, 0, 0.035]}}
  - name: f4_proximal
    joint: {type: revolute, axis: [0, -1, 0]}
    depends: {on: [f1_proximal], fn: "x"}
    limits: {lower: -0.35, upper: 0.35, velocity: 1.5, acceleration: 10, effort: 3}
    inertial: {mass: 0.03, com: [0, 0, 0.01897], inertia: [9.131e-6, 8.953e-6, 1.442e-6, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.009, length: 0.018}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.016, 0.018, 0.05], origin: {xyz: [0, 0, 0.025]}, color: [0.75, 0.76, 0.78, 1]}
    collision:
      - {cylinder: {radius: 0.009, length: 0.018}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.016, 0.018, 0.05], origin: {xyz: [0, 0, 0.025]}}
    successors:
      - {name: f4_distal, origin: {xyz: [0, 0, 0.05]}}
  - name: f4_distal
    joint: {type: revolute, axis: [0, -1, 0]}
    depends: {on: [f1_proximal], fn: "0.8*x"}
    limits: {lower: -0.28, upper: 0.28, velocity: 1.2, acceleration: 8, effort: 2}
    inertial: {mass: 0.02, com: [0, 0, 0.01608], inertia: [4.178e-6, 4.093e-6, 7.125e-7, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.008, length: 0.016}, origin: {rpy: [pi/2, 0, 0]}, color: [0.3, 0.3, 0.32, 1]}
      - {box: [0.014, 0.016, 0.035], origin: {xyz: [0, 0, 0.0175]}, color: [0.75, 0.76, 0.78, 1]}
      - {sphere: {radius: 0.008}, origin: {xyz: [0, 0, 0.035]}, color: [0.1, 0.1, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.008, length: 0.016}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.014, 0.016, 0.035], origin: {xyz: [0, 0, 0.0175]}}
      - {sphere: {radius: 0.008}, origin: {xyz: [0, 0, 0.035]}}
end_effectors:
  - {name: grasp_center, kind: VTCP}
bases:
  - {name: palm, origin: {xyz: [0, 0, 0]}}
