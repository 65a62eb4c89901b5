name: negative_mass
links:
  - {name: a, joint: {type: revolute}, inertial: {mass: -2, inertia: [1, 1, 1, 0, 0, 0]}}
bases: [{name: a}]
