# A work cell (issue 11): two industrial arms on the ground face each other across a 1.6 m cell.
# The left arm picks a part from its table with a suction tool (attach) on one side, lifts it to
# the middle, the right arm takes it by the opposite side, the left lets go, and the right puts
# it down on its own table (the part at the tables' edges: the wrists pass beside them). Each
# Cartesian target moves its own robot's TCP; the motions follow one another, except those of a
# `parallel:` block, which start together (one per robot).
# Run it with `build/klimt run scenes/two_arms.yaml`; outputs land in out/two_arms/.
name: two_arms
robots:
  # Both start turned away from the middle (at q = 0 their stretched arms would overlap there, and
  # the robots of a cell collide with each other).
  - {name: left, model: ../assets/robots/industrial6.yaml, base: {xyz: [0, 0, 0]}, initial: {a1: -0.6}}
  - {name: right, model: ../assets/robots/industrial6.yaml, base: {xyz: [1.6, 0, 0], rpy: [0, 0, 3.14159265]},
     initial: {a1: -0.6}}
objects:
  - {name: pick_table, box: [0.4, 0.4, 0.4], mass: 0, pose: {xyz: [0.7, -0.5, 0.2]}, color: [0.55, 0.42, 0.3, 1]}
  - {name: place_table, box: [0.36, 0.4, 0.4], mass: 0, pose: {xyz: [0.76, 0.5, 0.2]}, color: [0.45, 0.5, 0.35, 1]}
  - {name: part, box: [0.06, 0.06, 0.06], mass: 0.3, friction: 0.8, pose: {xyz: [0.53, -0.5, 0.43]},
     color: [0.85, 0.2, 0.15, 1], place: [0.9, 0.5, 0.43]}
program:
  # The left arm's suction tool points along +x onto the part's -x face (at x 0.50); the part
  # stands flush with its table's edge, so that the wrist passes beside the table.
  - ptp: {robot: left, to: {xyz: [0.43, -0.5, 0.43], rpy: [0, 1.5707963, 0]}, speed: 0.5}
  - lin: {robot: left, to: {xyz: [0.4995, -0.5, 0.43], rpy: [0, 1.5707963, 0]}, speed: 0.1}
  - attach: {object: part, to: left}
  - lin: {robot: left, to: {xyz: [0.4995, -0.5, 0.8], rpy: [0, 1.5707963, 0]}, speed: 0.3}
  - lin: {robot: left, to: {xyz: [0.77, 0, 0.8], rpy: [0, 1.5707963, 0]}, speed: 0.3}
  # The part, its centre now at (0.8, 0, 0.8), is taken by the right arm's tool along -x on its
  # +x face (at x 0.83): the two wrists stay 0.3 m apart.
  - ptp: {robot: right, to: {xyz: [0.95, 0, 0.8], rpy: [0, -1.5707963, 0]}, speed: 0.5}
  - lin: {robot: right, to: {xyz: [0.8305, 0, 0.8], rpy: [0, -1.5707963, 0]}, speed: 0.1}
  - detach: part
  - attach: {object: part, to: right}
  # The left arm backs off while the right one carries the part over: together.
  - parallel:
      - lin: {robot: left, to: {xyz: [0.6, 0, 0.8], rpy: [0, 1.5707963, 0]}, speed: 0.2}
      - lin: {robot: right, to: {xyz: [0.93, 0.5, 0.6], rpy: [0, -1.5707963, 0]}, speed: 0.3}
  - lin: {robot: right, to: {xyz: [0.93, 0.5, 0.4305], rpy: [0, -1.5707963, 0]}, speed: 0.1}
  - detach: part
  - lin: {robot: right, to: {xyz: [1.05, 0.5, 0.4305], rpy: [0, -1.5707963, 0]}, speed: 0.2}
  - parallel:
      - ptp: {robot: left, to: [-0.6, 0, 0, 0, 0, 0], speed: 0.5}
      - ptp: {robot: right, to: [-0.6, 0, 0, 0, 0, 0], speed: 0.5}
simulation: {dt: 0.001, controller: computed-torque, settle: 0.5}
camera: {position: [0.8, -2.7, 1.7], target: [0.8, 0, 0.55], fov: 45}
output: {video: true, fps: 30, size: [960, 540], plots: true}
