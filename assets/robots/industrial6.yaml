# Generic 6-axis industrial arm, about 10 kg payload and 1.38 m reach (axis 1 to the wrist centre),
# spherical wrist. Its proportions are those of the 10 kg / 1.4 m class (KUKA KR 10 R1420, ABB IRB
# 2600), but it is NOT a model of either: every dimension, limit and mass here is a round number
# chosen for klimt, not taken from a manufacturer's datasheet or CAD data.
#
# Frames: all link frames are parallel to the world at q = 0 (z up, x forward). Axis 1 turns about
# z, axes 2, 3 and 5 about y, axes 4 and 6 about x; axes 4, 5 and 6 meet at the wrist centre, the
# origin of link5. At q = 0 the upper arm is vertical and the forearm horizontal:
#   shoulder (a2) at (0.15, 0, 0.45), elbow (a3) at (0.15, 0, 1.05), wrist centre at (0.77, 0, 1.17),
#   flange at (0.86, 0, 1.17) with its z axis pointing along +x (out of the tool flange).
# Joints are named a1..a6 (links base_link, link1..link6).
# Inertial data: each link's mass is spread uniformly over its visual primitives; com and
# inertia (about the com, link frame) are computed from them, so they are physically consistent.
# Limits are typical of the class (velocity in rad/s written as deg/s * pi/180, acceleration rad/s^2,
# effort N m).
name: industrial6
links:
  - name: base_link
    inertial: {mass: 40, com: [0, 0, 0.09055], inertia: [0.423, 0.423, 0.5512, 0, 0, 0]}
    visual:
      - {box: [0.36, 0.36, 0.03], origin: {xyz: [0, 0, 0.015]}, color: [0.25, 0.25, 0.27, 1]}
      - {cylinder: {radius: 0.15, length: 0.17}, origin: {xyz: [0, 0, 0.115]}, color: [0.25, 0.25, 0.27, 1]}
    collision:
      - {box: [0.36, 0.36, 0.03], origin: {xyz: [0, 0, 0.015]}}
      - {cylinder: {radius: 0.15, length: 0.17}, origin: {xyz: [0, 0, 0.115]}}
    successors:
      - {name: link1, origin: {xyz: [0, 0, 0.2]}}
  - name: link1
    joint: {type: revolute, axis: [0, 0, 1], name: a1}
    limits: {lower: -170*pi/180, upper: 170*pi/180, velocity: 220*pi/180, acceleration: 10, effort: 600}
    inertial: {mass: 30, com: [0.07547, 0, 0.1532], inertia: [0.4371, 0.4926, 0.4893, 0, -0.0833, 0]}
    visual:
      - {cylinder: {radius: 0.16, length: 0.08}, origin: {xyz: [0, 0, 0.04]}, color: [0.95, 0.5, 0.1, 1]}
      - {box: [0.3, 0.3, 0.22], origin: {xyz: [0.1, 0, 0.19]}, color: [0.95, 0.5, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.16, length: 0.08}, origin: {xyz: [0, 0, 0.04]}}
      - {box: [0.3, 0.3, 0.22], origin: {xyz: [0.1, 0, 0.19]}}
    successors:
      - {name: link2, origin: {xyz: [0.15, 0, 0.25]}}
  - name: link2
    joint: {type: revolute, axis: [0, 1, 0], name: a2}
    limits: {lower: -110*pi/180, upper: 140*pi/180, velocity: 210*pi/180, acceleration: 10, effort: 900}
    inertial: {mass: 20, com: [0, 0, 0.2374], inertia: [1.315, 1.297, 0.1135, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.12, length: 0.24}, origin: {rpy: [pi/2, 0, 0]}, color: [0.15, 0.15, 0.16, 1]}
      - {box: [0.13, 0.15, 0.6], origin: {xyz: [0, 0, 0.3]}, color: [0.95, 0.5, 0.1, 1]}
      - {cylinder: {radius: 0.09, length: 0.2}, origin: {xyz: [0, 0, 0.6], rpy: [pi/2, 0, 0]}, color: [0.15, 0.15, 0.16, 1]}
    collision:
      - {cylinder: {radius: 0.12, length: 0.24}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.13, 0.15, 0.6], origin: {xyz: [0, 0, 0.3]}}
      - {cylinder: {radius: 0.09, length: 0.2}, origin: {xyz: [0, 0, 0.6], rpy: [pi/2, 0, 0]}}
    successors:
      - {name: link3, origin: {xyz: [0, 0, 0.6]}}
  - name: link3
    joint: {type: revolute, axis: [0, 1, 0], name: a3}
    limits: {lower: -160*pi/180, upper: 80*pi/180, velocity: 220*pi/180, acceleration: 12, effort: 350}
    inertial: {mass: 14, com: [0.02801, 0, 0.05392], inertia: [0.1203, 0.1569, 0.1236, 0, -0.01616, 0]}
    visual:
      - {cylinder: {radius: 0.1, length: 0.22}, origin: {rpy: [pi/2, 0, 0]}, color: [0.15, 0.15, 0.16, 1]}
      - {box: [0.26, 0.18, 0.24], origin: {xyz: [0.03, 0, 0.08]}, color: [0.95, 0.5, 0.1, 1]}
      - {cylinder: {radius: 0.08, length: 0.06}, origin: {xyz: [0.17, 0, 0.12], rpy: [0, pi/2, 0]}, color: [0.95, 0.5, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.1, length: 0.22}, origin: {rpy: [pi/2, 0, 0]}}
      - {box: [0.26, 0.18, 0.24], origin: {xyz: [0.03, 0, 0.08]}}
      - {cylinder: {radius: 0.08, length: 0.06}, origin: {xyz: [0.17, 0, 0.12], rpy: [0, pi/2, 0]}}
    successors:
      - {name: link4, origin: {xyz: [0.2, 0, 0.12]}}
  - name: link4
    joint: {type: revolute, axis: [1, 0, 0], name: a4}
    limits: {lower: -185*pi/180, upper: 185*pi/180, velocity: 330*pi/180, acceleration: 25, effort: 50}
    inertial: {mass: 8, com: [0.1874, 0, 0], inertia: [0.02079, 0.1092, 0.1111, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.07, length: 0.34}, origin: {xyz: [0.17, 0, 0], rpy: [0, pi/2, 0]}, color: [0.95, 0.5, 0.1, 1]}
      - {box: [0.1, 0.025, 0.09], origin: {xyz: [0.39, 0.06, 0]}, color: [0.95, 0.5, 0.1, 1]}
      - {box: [0.1, 0.025, 0.09], origin: {xyz: [0.39, -0.06, 0]}, color: [0.95, 0.5, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.07, length: 0.34}, origin: {xyz: [0.17, 0, 0], rpy: [0, pi/2, 0]}}
      - {box: [0.1, 0.025, 0.09], origin: {xyz: [0.39, 0.06, 0]}}
      - {box: [0.1, 0.025, 0.09], origin: {xyz: [0.39, -0.06, 0]}}
    successors:
      - {name: link5, origin: {xyz: [0.42, 0, 0]}}
  - name: link5
    joint: {type: revolute, axis: [0, 1, 0], name: a5}
    limits: {lower: -125*pi/180, upper: 125*pi/180, velocity: 360*pi/180, acceleration: 25, effort: 50}
    inertial: {mass: 3, com: [0.01692, 0, 0], inertia: [0.003761, 0.004979, 0.005231, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.05, length: 0.095}, origin: {rpy: [pi/2, 0, 0]}, color: [0.15, 0.15, 0.16, 1]}
      - {cylinder: {radius: 0.045, length: 0.06}, origin: {xyz: [0.05, 0, 0], rpy: [0, pi/2, 0]}, color: [0.95, 0.5, 0.1, 1]}
    collision:
      - {cylinder: {radius: 0.05, length: 0.095}, origin: {rpy: [pi/2, 0, 0]}}
      - {cylinder: {radius: 0.045, length: 0.06}, origin: {xyz: [0.05, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: link6, origin: {xyz: [0.08, 0, 0]}}
  - name: link6
    joint: {type: revolute, axis: [1, 0, 0], name: a6}
    limits: {lower: -350*pi/180, upper: 350*pi/180, velocity: 500*pi/180, acceleration: 35, effort: 25}
    inertial: {mass: 0.3, com: [0.005, 0, 0], inertia: [0.0001488, 7.692e-5, 7.692e-5, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.0315, length: 0.01}, origin: {xyz: [0.005, 0, 0], rpy: [0, pi/2, 0]}, color: [0.7, 0.7, 0.72, 1]}
    collision:
      - {cylinder: {radius: 0.0315, length: 0.01}, origin: {xyz: [0.005, 0, 0], rpy: [0, pi/2, 0]}}
    successors:
      - {name: flange, origin: {xyz: [0.01, 0, 0], rpy: [0, pi/2, 0]}}
end_effectors:
  - {name: flange, kind: RTCP}
bases:
  - {name: base_link, origin: {xyz: [0, 0, 0]}}
