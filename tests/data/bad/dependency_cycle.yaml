name: dependency_cycle
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}, {name: c}]}
  - {name: b, joint: {type: revolute}, depends: {on: [c], fn: "x"}}
  - {name: c, joint: {type: revolute}, depends: {on: [b], fn: "-x"}}
bases: [{name: a}]
