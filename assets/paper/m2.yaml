# Manipulator M2 of the paper (section 3.3, figure 2): one base, one link "bottom" and an
# RTCP on which another chain (M1) can be mounted.
name: m2
links:
  - name: bottom
    joint: {type: revolute, axis: [0, 0, 1]}
    value: 0
    limits: {lower: -3.14159, upper: 3.14159, velocity: 2.0, acceleration: 10.0, effort: 20}
    inertial: {mass: 1.0, com: [0, 0, 0.05], inertia: [0.002, 0.002, 0.001, 0, 0, 0]}
    visual: [{cylinder: {radius: 0.05, length: 0.1}, origin: {xyz: [0, 0, 0.05]}, color: [0.9, 0.45, 0.1, 1]}]
    collision: [{cylinder: {radius: 0.05, length: 0.1}, origin: {xyz: [0, 0, 0.05]}}]
    successors:
      - {name: RTCP, origin: {xyz: [0, 0, 0.1]}}
end_effectors:
  - {name: RTCP, kind: RTCP}
bases:
  - {name: bottom, origin: {xyz: [0, 0, 0]}}
