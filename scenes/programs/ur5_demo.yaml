# A UR5 program (../shared/robots/ur5): PTP to a ready pose, a line down, a wait, an arc back up,
# a blended PTP home. Plan it with
#   build/klimt plan ../shared/robots/ur5/ur_description/urdf/ur5.urdf scenes/programs/ur5_demo.yaml --frame tool0 --json
- ptp: {to: [0, -1.3, 1.4, -1.7, -1.57, 0], speed: 0.5}
- lin: {to: {xyz: [0.45, 0.11, 0.3], rpy: [3.14159, 0, 1.5708]}, speed: 0.2, accel: 0.8}
- wait: 0.3
- circ: {via: {xyz: [0.4, 0.2, 0.35]}, to: {xyz: [0.35, 0.11, 0.3]}, speed: 0.15}
- ptp: {to: [0, -1.3, 1.4, -1.7, -1.57, 0], speed: 0.5, blend: 0.05}
- ptp: {to: [0, -1.5708, 0, -1.5708, 0, 0], speed: 0.5}
