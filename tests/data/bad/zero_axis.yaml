name: zero_axis
links:
  - {name: a, joint: {type: prismatic, axis: [0, 0, 0]}}
bases: [{name: a}]
