# Unimation PUMA 560, from its published standard Denavit-Hartenberg table.
#
# Sources (facts and figures only; this file is original to klimt):
#   - P. I. Corke, "A Robotics Toolbox for MATLAB", IEEE Robotics & Automation Magazine 3(1),
#     1996: standard DH table, joint limits, and the dynamic parameters of
#   - B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial parameters
#     of the PUMA 560 arm", Proc. IEEE ICRA 1986, pp. 510-518 (masses, centres of mass, inertias).
#
#   i   a [m]    alpha   d [m]     theta   limits [deg]   mass [kg]
#   1   0        pi/2    0         q1      -160 .. 160     0
#   2   0.4318   0       0         q2       -45 .. 225    17.4
#   3   0.0203  -pi/2    0.15005   q3      -225 .. 45      4.8
#   4   0        pi/2    0.4318    q4      -110 .. 170     0.82
#   5   0       -pi/2    0         q5      -100 .. 100     0.34
#   6   0        0       0         q6      -266 .. 266     0.09
#
# Kinematics: standard DH, row i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i) after joint i. Frame 0
# (the world here) is at the shoulder, z up along joint 1. At q = 0 the DH frame 6 lies at
# (a2 + a3, -d3, d4) = (0.4521, -0.15005, 0.4318). tool0 is that frame (d6 = 0 in the table, so
# it is the wrist centre with z6 along joint 6); a real flange or tool offset along z6 can be
# added as end_effector origin {xyz: [0, 0, d]}.
#
# Inertial data. Corke tabulates each link's centre of mass r_i and inertia I_i (about the centre
# of mass) in DH frame i, the frame at the link's distal end. In klimt the inertial block of a
# standard-DH row is given in the row's link frame: the frame of joint i, i.e. DH frame i-1
# rotated by q_i, which is where the row's transform starts. DH frame i is reached from there by
# Tz(d_i) Tx(a_i) Rx(alpha_i), so each row below gives
#   com = (a_i, 0, d_i) + Rx(alpha_i) r_i,   rpy = [alpha_i, 0, 0],   inertia = I_i as published,
# which places the published tensor exactly (the rpy turns the inertia frame into DH frame i).
#   link 2: r = (-0.3638, 0.006, 0.2275)   -> com (0.068, 0.006, 0.2275)
#   link 3: r = (-0.0203, -0.0141, 0.070)  -> com (0, 0.070, 0.16415)
#   link 4: r = (0, 0.019, 0)              -> com (0, 0, 0.4508)
#   link 6: r = (0, 0, 0.032)              -> com (0, 0, 0.032)
# Two deliberate departures from the published values, both because klimt's checker rejects
# inertias that violate the triangle inequality (Ixx + Iyy >= Izz and permutations):
#   - link 1: mass 0 and only I_yy = 0.35 kg m^2 in DH frame 1 (= the inertia about joint 1's
#     axis) are published. The two other principal moments are set to 0.175 (a thin disc about
#     the axis). Link 1 only ever turns about the fixed joint-1 axis, so joint torques are
#     unchanged; only the (unpublished) bearing reaction moments would see these terms.
#   - link 3: the published (0.066, 0.086, 0.0125) has 0.066 + 0.0125 < 0.086. I_zz (about the
#     forearm axis, joint 4) is raised from 0.0125 to 0.020, the smallest change that makes the
#     tensor physical.
# Velocity, acceleration and effort limits are not given: no figures were found that could be
# cited. Visual and collision shapes are rough primitives, for display only.
name: puma560
dh_table:
  convention: standard
  rows:
    - name: link1
      a: 0
      alpha: pi/2
      d: 0
      limits: {lower: -160*pi/180, upper: 160*pi/180}
      inertial: {mass: 0, com: [0, 0, 0], rpy: [pi/2, 0, 0], inertia: [0.175, 0.35, 0.175, 0, 0, 0]}
      visual:
        - {cylinder: {radius: 0.09, length: 0.35}, origin: {xyz: [0, 0, -0.175]}, color: [0.85, 0.83, 0.78, 1]}
        - {cylinder: {radius: 0.1, length: 0.26}, origin: {xyz: [0, -0.1, 0], rpy: [pi/2, 0, 0]}, color: [0.85, 0.83, 0.78, 1]}
      collision:
        - {cylinder: {radius: 0.09, length: 0.35}, origin: {xyz: [0, 0, -0.175]}}
        - {cylinder: {radius: 0.1, length: 0.26}, origin: {xyz: [0, -0.1, 0], rpy: [pi/2, 0, 0]}}
    - name: link2
      a: 0.4318
      alpha: 0
      d: 0
      limits: {lower: -45*pi/180, upper: 225*pi/180}
      inertial: {mass: 17.4, com: [0.068, 0.006, 0.2275], rpy: [0, 0, 0], inertia: [0.13, 0.524, 0.539, 0, 0, 0]}
      visual:
        - {box: [0.56, 0.13, 0.1], origin: {xyz: [0.2, 0, 0.22]}, color: [0.85, 0.83, 0.78, 1]}
        - {cylinder: {radius: 0.07, length: 0.12}, origin: {xyz: [0.4318, 0, 0.2]}, color: [0.6, 0.6, 0.62, 1]}
      collision:
        - {box: [0.56, 0.13, 0.1], origin: {xyz: [0.2, 0, 0.22]}}
        - {cylinder: {radius: 0.07, length: 0.12}, origin: {xyz: [0.4318, 0, 0.2]}}
    - name: link3
      a: 0.0203
      alpha: -pi/2
      d: 0.15005
      limits: {lower: -225*pi/180, upper: 45*pi/180}
      inertial: {mass: 4.8, com: [0, 0.07, 0.16415], rpy: [-pi/2, 0, 0], inertia: [0.066, 0.086, 0.020, 0, 0, 0]}
      visual:
        - {box: [0.08, 0.5, 0.08], origin: {xyz: [0.0203, 0.18, 0.15005]}, color: [0.85, 0.83, 0.78, 1]}
      collision:
        - {box: [0.08, 0.5, 0.08], origin: {xyz: [0.0203, 0.18, 0.15005]}}
    - name: link4
      a: 0
      alpha: pi/2
      d: 0.4318
      limits: {lower: -110*pi/180, upper: 170*pi/180}
      inertial: {mass: 0.82, com: [0, 0, 0.4508], rpy: [pi/2, 0, 0], inertia: [1.8e-3, 1.3e-3, 1.8e-3, 0, 0, 0]}
      visual:
        - {cylinder: {radius: 0.04, length: 0.08}, origin: {xyz: [0, 0, 0.38]}, color: [0.6, 0.6, 0.62, 1]}
      collision:
        - {cylinder: {radius: 0.04, length: 0.08}, origin: {xyz: [0, 0, 0.38]}}
    - name: link5
      a: 0
      alpha: -pi/2
      d: 0
      limits: {lower: -100*pi/180, upper: 100*pi/180}
      inertial: {mass: 0.34, com: [0, 0, 0], rpy: [-pi/2, 0, 0], inertia: [0.3e-3, 0.4e-3, 0.3e-3, 0, 0, 0]}
      visual:
        - {cylinder: {radius: 0.035, length: 0.08}, color: [0.6, 0.6, 0.62, 1]}
      collision:
        - {cylinder: {radius: 0.035, length: 0.08}}
    - name: link6
      a: 0
      alpha: 0
      d: 0
      limits: {lower: -266*pi/180, upper: 266*pi/180}
      inertial: {mass: 0.09, com: [0, 0, 0.032], rpy: [0, 0, 0], inertia: [0.15e-3, 0.15e-3, 0.04e-3, 0, 0, 0]}
      visual:
        - {cylinder: {radius: 0.03, length: 0.05}, origin: {xyz: [0, 0, 0.025]}, color: [0.3, 0.3, 0.32, 1]}
      collision:
        - {cylinder: {radius: 0.03, length: 0.05}, origin: {xyz: [0, 0, 0.025]}}
  end_effector: {name: tool0, kind: RTCP}
