# A small quadruped written for klimt's floating-base tests and scenes: a 0.5 x 0.3 x 0.1 m torso
# of 8 kg and four legs of two joints each, hip and knee pitching about y, 0.2 m thighs and shanks
# with a spherical foot (r 0.025 m). Not a model of any real robot: round numbers chosen here.
# Mass properties are those of the primitives drawn (box and cylinders of uniform density, foot
# sphere 0.05 kg on the shank); com and inertia about the com in link axes, computed by hand:
#   torso   box m 8:        Ixx = m (0.3^2 + 0.1^2)/12 = 0.06667, Iyy = 0.17333, Izz = 0.22667
#   thigh   cyl r 0.025 L 0.2, m 0.6 at z -0.1: Ixx = Iyy = m (3 r^2 + L^2)/12 = 0.0020938,
#           Izz = m r^2 / 2 = 0.0001875
#   shank   cyl r 0.02 L 0.2, m 0.25 at z -0.1 + sphere m 0.05 at z -0.2: m 0.3, com z -0.116667,
#           Ixx = Iyy = 0.0012875, Izz = 0.0000625
# Standing pose (the j_values): hips 0.6 rad, knees -1.2 rad, each foot under its hip, 0.33 m
# below it; the torso's centre then stands 0.405 m above the feet's contact plane.
# Use it free: `klimt simulate assets/robots/quadruped.yaml --floating-base --base-xyz 0,0,0.42 --ground`.
name: quadruped
links:
  - name: torso
    inertial: {mass: 8, inertia: [0.066667, 0.173333, 0.226667, 0, 0, 0]}
    visual:
      - {box: [0.5, 0.3, 0.1], color: [0.3, 0.35, 0.45, 1]}
    collision:
      - {box: [0.5, 0.3, 0.1]}
    successors:
      - {name: fl_thigh, origin: {xyz: [0.2, 0.17, -0.05]}}
      - {name: fr_thigh, origin: {xyz: [0.2, -0.17, -0.05]}}
      - {name: hl_thigh, origin: {xyz: [-0.2, 0.17, -0.05]}}
      - {name: hr_thigh, origin: {xyz: [-0.2, -0.17, -0.05]}}
  - name: fl_thigh
    joint: {type: revolute, axis: [0, 1, 0], name: fl_hip}
    value: 0.6
    limits: {lower: -1.6, upper: 1.6, velocity: 20, effort: 40}
    inertial: {mass: 0.6, com: [0, 0, -0.1], inertia: [0.0020938, 0.0020938, 0.0001875, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.025, length: 0.2}, origin: {xyz: [0, 0, -0.1]}, color: [0.85, 0.55, 0.15, 1]}
    collision:
      - {cylinder: {radius: 0.025, length: 0.2}, origin: {xyz: [0, 0, -0.1]}}
    successors:
      - {name: fl_shank, origin: {xyz: [0, 0, -0.2]}}
  - name: fl_shank
    joint: {type: revolute, axis: [0, 1, 0], name: fl_knee}
    value: -1.2
    limits: {lower: -2.6, upper: 0, velocity: 20, effort: 40}
    inertial: {mass: 0.3, com: [0, 0, -0.116667], inertia: [0.0012875, 0.0012875, 0.0000625, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.02, length: 0.2}, origin: {xyz: [0, 0, -0.1]}, color: [0.2, 0.2, 0.22, 1]}
      - {sphere: {radius: 0.025}, origin: {xyz: [0, 0, -0.2]}, color: [0.1, 0.1, 0.1, 1]}
    collision:
      - {sphere: {radius: 0.025}, origin: {xyz: [0, 0, -0.2]}}
  - name: fr_thigh
    joint: {type: revolute, axis: [0, 1, 0], name: fr_hip}
    value: 0.6
    limits: {lower: -1.6, upper: 1.6, velocity: 20, effort: 40}
    inertial: {mass: 0.6, com: [0, 0, -0.1], inertia: [0.0020938, 0.0020938, 0.0001875, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.025, length: 0.2}, origin: {xyz: [0, 0, -0.1]}, color: [0.85, 0.55, 0.15, 1]}
    collision:
      - {cylinder: {radius: 0.025, length: 0.2}, origin: {xyz: [0, 0, -0.1]}}
    successors:
      - {name: fr_shank, origin: {xyz: [0, 0, -0.2]}}
  - name: fr_shank
    joint: {type: revolute, axis: [0, 1, 0], name: fr_knee}
    value: -1.2
    limits: {lower: -2.6, upper: 0, velocity: 20, effort: 40}
    inertial: {mass: 0.3, com: [0, 0, -0.116667], inertia: [0.0012875, 0.0012875, 0.0000625, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.02, length: 0.2}, origin: {xyz: [0, 0, -0.1]}, color: [0.2, 0.2, 0.22, 1]}
      - {sphere: {radius: 0.025}, origin: {xyz: [0, 0, -0.2]}, color: [0.1, 0.1, 0.1, 1]}
    collision:
      - {sphere: {radius: 0.025}, origin: {xyz: [0, 0, -0.2]}}
  - name: hl_thigh
    joint: {type: revolute, axis: [0, 1, 0], name: hl_hip}
    value: 0.6
    limits: {lower: -1.6, upper: 1.6, velocity: 20, effort: 40}
    inertial: {mass: 0.6, com: [0, 0, -0.1], inertia: [0.0020938, 0.0020938, 0.0001875, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.025, length: 0.2}, origin: {xyz: [0, 0, -0.1]}, color: [0.85, 0.55, 0.15, 1]}
    collision:
      - {cylinder: {radius: 0.025, length: 0.2}, origin: {xyz: [0, 0, -0.1]}}
    successors:
      - {name: hl_shank, origin: {xyz: [0, 0, -0.2]}}
  - name: hl_shank
    joint: {type: revolute, axis: [0, 1, 0], name: hl_knee}
    value: -1.2
    limits: {lower: -2.6, upper: 0, velocity: 20, effort: 40}
    inertial: {mass: 0.3, com: [0, 0, -0.116667], inertia: [0.0012875, 0.0012875, 0.0000625, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.02, length: 0.2}, origin: {xyz: [0, 0, -0.1]}, color: [0.2, 0.2, 0.22, 1]}
      - {sphere: {radius: 0.025}, origin: {xyz: [0, 0, -0.2]}, color: [0.1, 0.1, 0.1, 1]}
    collision:
      - {sphere: {radius: 0.025}, origin: {xyz: [0, 0, -0.2]}}
  - name: hr_thigh
    joint: {type: revolute, axis: [0, 1, 0], name: hr_hip}
    value: 0.6
    limits: {lower: -1.6, upper: 1.6, velocity: 20, effort: 40}
    inertial: {mass: 0.6, com: [0, 0, -0.1], inertia: [0.0020938, 0.0020938, 0.0001875, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.025, length: 0.2}, origin: {xyz: [0, 0, -0.1]}, color: [0.85, 0.55, 0.15, 1]}
    collision:
      - {cylinder: {radius: 0.025, length: 0.2}, origin: {xyz: [0, 0, -0.1]}}
    successors:
      - {name: hr_shank, origin: {xyz: [0, 0, -0.2]}}
  - name: hr_shank
    joint: {type: revolute, axis: [0, 1, 0], name: hr_knee}
    value: -1.2
    limits: {lower: -2.6, upper: 0, velocity: 20, effort: 40}
    inertial: {mass: 0.3, com: [0, 0, -0.116667], inertia: [0.0012875, 0.0012875, 0.0000625, 0, 0, 0]}
    visual:
      - {cylinder: {radius: 0.02, length: 0.2}, origin: {xyz: [0, 0, -0.1]}, color: [0.2, 0.2, 0.22, 1]}
      - {sphere: {radius: 0.025}, origin: {xyz: [0, 0, -0.2]}, color: [0.1, 0.1, 0.1, 1]}
    collision:
      - {sphere: {radius: 0.025}, origin: {xyz: [0, 0, -0.2]}}
end_effectors: []
bases: [{name: torso}]
