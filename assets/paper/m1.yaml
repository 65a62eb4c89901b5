# Manipulator M1 of the paper (section 3.3, figure 2): a two-finger gripper.
# Three bases (right, VTCP, left), two links; "left" depends on "right" by d_fct(x) = -x,
# so the fingers move synchronously in and out. The paper gives j_value 28.5 (mm); klimt is SI.
# Both fingers slide along the gripper's y axis from its centre line: right at +value, left at
# -value, so the jaw opening is 2 * right.
name: m1
links:
  - name: right
    joint: {type: prismatic, axis: [0, 1, 0]}
    value: 0.0285
    limits: {lower: 0, upper: 0.04, velocity: 0.1, acceleration: 1.0, effort: 40}
    inertial: {mass: 0.05, com: [0, 0, 0.02], inertia: [1e-5, 1e-5, 1e-5, 0, 0, 0]}
    visual: [{box: [0.01, 0.02, 0.05], origin: {xyz: [0, 0, 0.025]}, color: [0.8, 0.8, 0.82, 1]}]
    collision: [{box: [0.01, 0.02, 0.05], origin: {xyz: [0, 0, 0.025]}}]
  - name: left
    joint: {type: prismatic, axis: [0, 1, 0]}
    value: -0.0285
    depends: {on: [right], fn: "-x"}
    limits: {lower: -0.04, upper: 0, velocity: 0.1, acceleration: 1.0, effort: 40}
    inertial: {mass: 0.05, com: [0, 0, 0.02], inertia: [1e-5, 1e-5, 1e-5, 0, 0, 0]}
    visual: [{box: [0.01, 0.02, 0.05], origin: {xyz: [0, 0, 0.025]}, color: [0.8, 0.8, 0.82, 1]}]
    collision: [{box: [0.01, 0.02, 0.05], origin: {xyz: [0, 0, 0.025]}}]
end_effectors:
  - {name: VTCP, kind: VTCP}
bases:
  - {name: right, origin: {xyz: [0, 0, 0.05]}}
  - {name: VTCP, origin: {xyz: [0, 0, 0.12]}}
  - {name: left, origin: {xyz: [0, 0, 0.05]}}
