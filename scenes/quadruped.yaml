# A legged robot on a floating base (issue 11): minitaur (Ghost Robotics' quadruped, the URDF of
# pybullet's examples, from ${KLIMT_SHARED_ROBOTS}), free, dropped from 0.1 m above its standing
# height onto the ground, stands under PD on its eight motors, crouches and stands up again.
# Run it with `build/klimt run scenes/quadruped.yaml`; outputs land in out/quadruped/.
# (scenes/dog.yaml is klimt's own quadruped, assets/robots/quadruped.yaml.)
#
# Each leg is a five-bar linkage: two motors on the chassis, each with an upper leg, and a lower
# leg on each upper leg's knee; the two lower legs meet at the toe. The URDF holds the tree only;
# `closures:` closes each toe. Transcribed from minitaur/loops.json in the shared robots (from
# bullet3's examples/pybullet/examples/minitaur.py, resetPose: a JOINT_POINT2POINT constraint
# between the child links of knee_*R_link and knee_*L_link, pivots [0, 0.005, 0.2] and
# [0, 0.01, 0.2] in the links' inertial frames). Minitaur's links have no <inertial> <origin>,
# so their inertial frames are their link frames, the frame klimt's pivots are given in.
#
# The knees are passive: they have no motors, and the controller knows nothing of the loops, so
# a knee gain would pull the knee to its planned value (the start's, the plan moves only motors)
# against the linkage. kp 0 and kd 0 make them passive under PD: they follow the toes' closures.
# The plan and its checks still carry them at their start values (the plan's picture of a knee
# is wrong while the motors move; the simulation's is the linkage's); report.json marks them
# "passive" and leaves them out of the worst tracking error.
#
# `initial:` is loops.json's initial pose, at which the loops close (to 1e-5 m): motors at
# motorDir * pi/2, knees at -motorDir * 2.1834 (motorDir -1 on the left, +1 on the right).
name: quadruped
robots:
  - name: minitaur
    model: "${KLIMT_SHARED_ROBOTS}/minitaur/quadruped/minitaur.urdf"
    floating: true
    base: {xyz: [0, 0, 0.269]}
    initial: {motor_front_leftL_joint: -1.5708, motor_front_leftR_joint: -1.5708,
              motor_back_leftL_joint: -1.5708, motor_back_leftR_joint: -1.5708,
              motor_front_rightL_joint: 1.5708, motor_front_rightR_joint: 1.5708,
              motor_back_rightL_joint: 1.5708, motor_back_rightR_joint: 1.5708,
              knee_front_leftL_link: 2.1834, knee_front_leftR_link: 2.1834,
              knee_back_leftL_link: 2.1834, knee_back_leftR_link: 2.1834,
              knee_front_rightL_link: -2.1834, knee_front_rightR_link: -2.1834,
              knee_back_rightL_link: -2.1834, knee_back_rightR_link: -2.1834}
    closures:
      - {a: lower_leg_front_leftR_link, a_pivot: [0, 0.005, 0.2], b: lower_leg_front_leftL_link, b_pivot: [0, 0.01, 0.2]}
      - {a: lower_leg_back_leftR_link, a_pivot: [0, 0.005, 0.2], b: lower_leg_back_leftL_link, b_pivot: [0, 0.01, 0.2]}
      - {a: lower_leg_front_rightR_link, a_pivot: [0, 0.005, 0.2], b: lower_leg_front_rightL_link, b_pivot: [0, 0.01, 0.2]}
      - {a: lower_leg_back_rightR_link, a_pivot: [0, 0.005, 0.2], b: lower_leg_back_rightL_link, b_pivot: [0, 0.01, 0.2]}
# Stand for 2 s after the drop, crouch (each leg's two motors turn 0.4 rad apart: the toe comes
# up about 4 cm) and stand up again. Only the motors are commanded.
program:
  - wait: 2.0
  - ptp: {robot: minitaur, to: {motor_front_leftL_joint: -1.1708, motor_front_leftR_joint: -1.1708,
                               motor_back_leftL_joint: -1.1708, motor_back_leftR_joint: -1.1708,
                               motor_front_rightL_joint: 1.1708, motor_front_rightR_joint: 1.1708,
                               motor_back_rightL_joint: 1.1708, motor_back_rightR_joint: 1.1708}, speed: 0.005}
  - wait: 0.5
  - ptp: {robot: minitaur, to: {motor_front_leftL_joint: -1.5708, motor_front_leftR_joint: -1.5708,
                               motor_back_leftL_joint: -1.5708, motor_back_leftR_joint: -1.5708,
                               motor_front_rightL_joint: 1.5708, motor_front_rightR_joint: 1.5708,
                               motor_back_rightL_joint: 1.5708, motor_back_rightR_joint: 1.5708}, speed: 0.005}
simulation:
  dt: 0.001
  controller: pd
  # The motors: every link of minitaur's URDF has an inertia of 1 kg m^2 (0.05 to 3 kg of mass), so
  # a motor drives 3.0 kg m^2 (diag M at the start). kp 100 holds the weight with 0.0064 rad of give
  # (the base 2 mm low); kd 30 damps it (zeta 0.87; kd 2 rang at 0.9 Hz, zeta 0.06, for seconds).
  gains:
    - {joint: motor_front_leftL_joint, kp: 100, kd: 30}
    - {joint: motor_front_leftR_joint, kp: 100, kd: 30}
    - {joint: motor_back_leftL_joint, kp: 100, kd: 30}
    - {joint: motor_back_leftR_joint, kp: 100, kd: 30}
    - {joint: motor_front_rightL_joint, kp: 100, kd: 30}
    - {joint: motor_front_rightR_joint, kp: 100, kd: 30}
    - {joint: motor_back_rightL_joint, kp: 100, kd: 30}
    - {joint: motor_back_rightR_joint, kp: 100, kd: 30}
    - {joint: knee_front_leftL_link, kp: 0, kd: 0}
    - {joint: knee_front_leftR_link, kp: 0, kd: 0}
    - {joint: knee_back_leftL_link, kp: 0, kd: 0}
    - {joint: knee_back_leftR_link, kp: 0, kd: 0}
    - {joint: knee_front_rightL_link, kp: 0, kd: 0}
    - {joint: knee_front_rightR_link, kp: 0, kd: 0}
    - {joint: knee_back_rightL_link, kp: 0, kd: 0}
    - {joint: knee_back_rightR_link, kp: 0, kd: 0}
  settle: 1.0
camera: {position: [0.65, -0.65, 0.35], target: [0, 0, 0.12], fov: 40}
output: {video: true, fps: 30, size: [960, 540], plots: true}
