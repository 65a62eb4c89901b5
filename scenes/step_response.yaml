# Dynamic response testing: the industrial arm holds a 5 kg payload on its flange (suction, so
# the controller's model does not know it), its reference steps by 0.1 rad on axes 2 and 3, and
# then the payload drops. The controller is computed torque tuned soft and underdamped
# (omega 20 rad/s, zeta 0.6: 9.5 % overshoot in theory), so the report's rise time, overshoot,
# settling time and steady-state error per joint have something to show.
name: step_response
robots:
  - {name: arm, model: ../assets/robots/industrial6.yaml, base: {xyz: [0, 0, 0]},
     initial: [0, 0.3, 0.4, 0, 0.9, 0]}
objects:
  - {name: payload, box: [0.12, 0.12, 0.12], mass: 5, pose: {xyz: [0, 0, 0.061], relative_to: arm},
     color: [0.3, 0.6, 0.3, 1]}
program:
  - attach: {object: payload, to: arm}
  - wait: 1.0
  - step: {robot: arm, to: {a2: 0.4, a3: 0.3}, hold: 1.5}
  - detach: payload
  - wait: 1.5
simulation: {dt: 0.001, controller: computed-torque, omega: 20, zeta: 0.6, settle: 0, record_rate: 0}
camera: {position: [2.4, -1.8, 1.6], target: [0.6, 0, 0.7], fov: 40}
output: {video: true, fps: 30, size: [1280, 720], plots: true}
