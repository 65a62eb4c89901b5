name: nan_value
links:
  - {name: a, joint: {type: revolute}, value: .nan}
bases: [{name: a}]
