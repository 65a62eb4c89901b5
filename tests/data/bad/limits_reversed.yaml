name: limits_reversed
links:
  - {name: a, joint: {type: revolute}, limits: {lower: 2, upper: 1}}
bases: [{name: a}]
