# A legged robot on a floating base (issue 11): the quadruped of assets/robots, freed from its
# base and dropped from 1.5 cm onto the ground, stands under PD, crouches and stands up again.
# Run it with `build/klimt run scenes/dog.yaml`; outputs land in out/dog/. (scenes/quadruped.yaml
# is minitaur, a real legged robot with closed-loop legs.)
name: dog
robots:
  - {name: dog, model: ../assets/robots/quadruped.yaml, base: {xyz: [0, 0, 0.42]}, floating: true}
program:
  - wait: 1.0
  - ptp: {robot: dog, to: {fl_hip: 0.9, fr_hip: 0.9, hl_hip: 0.9, hr_hip: 0.9,
                          fl_knee: -1.8, fr_knee: -1.8, hl_knee: -1.8, hr_knee: -1.8}, speed: 0.15}
  - wait: 0.5
  - ptp: {robot: dog, to: {fl_hip: 0.6, fr_hip: 0.6, hl_hip: 0.6, hr_hip: 0.6,
                          fl_knee: -1.2, fr_knee: -1.2, hl_knee: -1.2, hr_knee: -1.2}, speed: 0.15}
simulation:
  dt: 0.001
  controller: pd
  # Stiff joints: the legs carry 11.6 kg.
  gains:
    - {robot: dog, joint: fl_hip, kp: 300, kd: 6}
    - {robot: dog, joint: fr_hip, kp: 300, kd: 6}
    - {robot: dog, joint: hl_hip, kp: 300, kd: 6}
    - {robot: dog, joint: hr_hip, kp: 300, kd: 6}
    - {robot: dog, joint: fl_knee, kp: 300, kd: 6}
    - {robot: dog, joint: fr_knee, kp: 300, kd: 6}
    - {robot: dog, joint: hl_knee, kp: 300, kd: 6}
    - {robot: dog, joint: hr_knee, kp: 300, kd: 6}
  settle: 1.0
camera: {position: [1.3, -1.3, 0.8], target: [0, 0, 0.25], fov: 40}
output: {video: true, fps: 30, size: [960, 540], plots: true}
