name: bad_expression
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}]}
  - {name: b, joint: {type: revolute}, depends: {on: [a], fn: "2*x +* 3"}}
bases: [{name: a}]
