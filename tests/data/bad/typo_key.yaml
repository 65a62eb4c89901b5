name: typo
links:
  - name: a
    joint: {type: revolute, axis: [0, 0, 1]}
    limts: {lower: -1, upper: 1}
bases: [{name: a}]
