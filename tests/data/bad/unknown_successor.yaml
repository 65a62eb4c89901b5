name: unknown_successor
links:
  - {name: a, joint: {type: revolute}, successors: [{name: nowhere}]}
bases: [{name: a}]
