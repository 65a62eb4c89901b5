# Dynamic response testing: the industrial arm with the four-finger gripper on its flange holds a
# 6 kg steel block at the grasp centre (suction) in a working pose, under a PD loop. `klimt run`
# shows it holding still; `klimt response` tests its dynamics (see README, dynamic response
# testing), e.g. where the tool rings after a fast stop and where the resonances are:
#   klimt response scenes/response_industrial.yaml --modes
#   klimt response scenes/response_industrial.yaml --tcp grasp_center --direction z --excite step:0.005 --duration 1.5
#   klimt response scenes/response_industrial.yaml --tcp grasp_center --direction z --input force --excite chirp:1:60:20 --duration 16
# The response test carries the block as a payload of the hand (its mass, centre and inertia).
name: response_industrial
robots:
  - {name: arm, model: ../assets/robots/industrial6.yaml, base: {xyz: [0, 0, 0]},
     initial: [0, 0.5, 0.6, 0, 0.5, 0]}
  - {name: hand, model: ../assets/grippers/four_finger.yaml, mount: {on: arm, at: RTCP}}
objects:
  - {name: block, box: [0.06, 0.06, 0.06], mass: 6, pose: {xyz: [0, 0, 0], relative_to: hand},
     color: [0.55, 0.57, 0.6, 1]}
program:
  - attach: {object: block, to: hand}
  - wait: 0.6
simulation: {dt: 0.001, controller: pd, omega: 60, zeta: 0.5, settle: 0}
camera: {position: [2.2, -1.6, 1.5], target: [0.7, 0, 0.7], fov: 40}
output: {video: true, fps: 30, size: [1280, 720], plots: true}
