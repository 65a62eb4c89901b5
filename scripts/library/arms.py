"""The arms of the catalogue: the makers' published data, one dict per arm (see generate.py).

Angles in degrees, speeds in deg/s (m and m/s for prismatic joints), torques in N m, lengths in
m, masses in kg. A figure we could not confirm in the maker's publication is named in the arm's
`estimated` text; everything else is as published.

DH arms (`convention`): rows as the maker's DH table. Offset arms: every link frame parallel to
the base frame at the zero pose (the maker's mechanical zero), `origin` the position of the
joint relative to the previous joint at that pose, `axis` the joint axis with the sign the
maker's controller uses.
"""
import math

PI = math.pi

UR_DH = "Universal Robots, 'DH parameters for calculations of kinematics and dynamics' (support article, 2022)"
UR_ROS = "Universal Robots, ur_description joint_limits.yaml (ROS 2 driver, 2023): effort and velocity limits"


def ur(name, model, year, d1, a2, a3, d4, d5, d6, masses, vel, effort, payload, reach, mass, rep, summary):
    rows = []
    names = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"]
    dh = [dict(d=d1, alpha="pi/2"), dict(a=a2), dict(a=a3), dict(d=d4, alpha="pi/2"), dict(d=d5, alpha="-pi/2"),
          dict(d=d6)]
    for i in range(6):
        r = dict(name=names[i], lower=-360, upper=360, vel=vel[i], effort=effort[i], mass=masses[i])
        r.update(dh[i])
        rows.append(r)
    return dict(
        name=name, maker="Universal Robots", model=model, type="collaborative", payload=payload, reach=reach,
        mass=mass, repeatability=rep, convention="standard", rows=rows, radius=[0.06 * (reach / 0.85), 0.045 * (reach / 0.85)],
        flange=0, summary=summary,
        sources=["Universal Robots, %s technical specifications (datasheet, %d)" % (model, year), UR_DH, UR_ROS],
        comment=["Standard DH (UR's table), joint zeros and directions as the UR controller shows them; link",
                 "masses as UR publishes them with the DH table. UR's reach is a nominal figure: measured as the",
                 "flange's largest distance from axis 1, the DH table gives more (README, The robot library)."],
        estimated="the link inertias and centres of mass (UR publishes them only as CAD data)")


ARMS = [
    ur("ur3e", "UR3e", 2021, 0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921,
       [1.98, 3.4445, 1.437, 0.871, 0.805, 0.261], [180, 180, 180, 360, 360, 360], [56, 56, 28, 12, 12, 12],
       3, 0.5, 11.2, 0.00003, "6-axis collaborative arm, 3 kg payload, 500 mm reach"),
    ur("ur5e", "UR5e", 2021, 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996,
       [3.761, 8.058, 2.846, 1.37, 1.3, 0.365], [180] * 6, [150, 150, 150, 28, 28, 28],
       5, 0.85, 20.6, 0.00003, "6-axis collaborative arm, 5 kg payload, 850 mm reach"),
    ur("ur10e", "UR10e", 2022, 0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655,
       [7.369, 13.051, 3.989, 2.1, 1.98, 0.615], [120, 120, 180, 180, 180, 180], [330, 330, 150, 56, 56, 56],
       12.5, 1.3, 33.5, 0.00005, "6-axis collaborative arm, 12.5 kg payload, 1300 mm reach"),
    ur("ur16e", "UR16e", 2021, 0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655,
       [7.369, 10.45, 4.321, 2.18, 2.033, 0.907], [120, 120, 180, 180, 180, 180], [330, 330, 150, 54, 54, 54],
       16, 0.9, 33.1, 0.00005, "6-axis collaborative arm, 16 kg payload, 900 mm reach"),
    ur("ur20", "UR20", 2023, 0.2363, -0.862, -0.7287, 0.201, 0.1593, 0.1543,
       [16.343, 29.632, 7.879, 3.054, 3.126, 0.846], [120, 120, 150, 210, 210, 210], [738, 738, 433, 107, 107, 107],
       20, 1.75, 64, 0.00005, "6-axis collaborative arm, 20 kg payload, 1750 mm reach"),
    ur("ur5", "UR5 (CB3)", 2016, 0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823,
       [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879], [180] * 6, [150, 150, 150, 28, 28, 28],
       5, 0.85, 18.4, 0.0001, "6-axis collaborative arm of the CB3 series, 5 kg payload, 850 mm reach"),
]

FRANKA_DH = "Franka Emika, 'Robot and interface specifications' (Franka Control Interface documentation, 2023): modified DH, limits"


def franka(name, model, lims, vels, accs, mass, year, sources, summary):
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    al = [None, "-pi/2", "pi/2", "pi/2", "-pi/2", "pi/2", "pi/2"]
    eff = [87, 87, 87, 87, 12, 12, 12]
    rows = []
    for i in range(7):
        r = dict(name="joint%d" % (i + 1), a=a[i], d=d[i], lower=lims[i][0], upper=lims[i][1], vel=vels[i],
                 acc=accs[i], effort=eff[i])
        if al[i]:
            r["alpha"] = al[i]
        lo, hi = lims[i]
        if not (lo <= 0 <= hi):
            r["value"] = math.radians((lo + hi) / 2)
        rows.append(r)
    return dict(name=name, maker="Franka Robotics", model=model, type="collaborative", payload=3, reach=0.855,
                mass=mass, repeatability=0.0001, convention="modified", rows=rows, radius=[0.06, 0.045],
                flange=0.107, summary=summary, sources=sources,
                reach_point="flange", reach_from="joint2",
                comment=["Modified (Craig) DH, Franka's table; flange 0.107 m beyond frame 7. The reach is measured",
                         "from the shoulder (axis 2) to the flange."],
                estimated="the link masses and inertias (the published total mass split by fixed fractions)")


def deg_list(xs):
    return [math.degrees(x) for x in xs]


ARMS += [
    franka("panda", "Panda",
           [(-166, 166), (-101, 101), (-166, 166), (-176, -4), (-166, 166), (-1, 215), (-166, 166)],
           deg_list([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]), [15, 7.5, 10, 12.5, 15, 20, 20], 18, 2020,
           [FRANKA_DH, "Franka Emika, Panda datasheet (2020): payload 3 kg, reach 855 mm, mass ~18 kg"],
           "7-axis collaborative arm, 3 kg payload, 855 mm reach"),
    franka("fr3", "FR3",
           [tuple(math.degrees(v) for v in p) for p in
            [(-2.7437, 2.7437), (-1.7837, 1.7837), (-2.9007, 2.9007), (-3.0421, -0.1518), (-2.8065, 2.8065),
             (0.5445, 4.5169), (-3.0159, 3.0159)]],
           deg_list([2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26]), [10, 10, 10, 10, 10, 10, 10], 17.8, 2023,
           ["Franka Robotics, FR3 'Robot and interface specifications' (FCI documentation, 2023): modified DH, limits",
            "Franka Robotics, FR3 datasheet (2023): payload 3 kg, reach 855 mm, mass ~17.8 kg"],
           "7-axis collaborative arm (Franka Research 3), 3 kg payload, 855 mm reach"),
]
# Panda's published limits in rad (2.8973, 1.7628, ..): the degree values above are those rounded
# to whole degrees would lose precision, so they are replaced by the radian figures here.
for r, (lo, hi) in zip(ARMS[-2]["rows"], [(-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698),
                                          (-2.8973, 2.8973), (-0.0175, 3.7525), (-2.8973, 2.8973)]):
    r["lower"], r["upper"] = math.degrees(lo), math.degrees(hi)
    if not (lo <= 0 <= hi):
        r["value"] = (lo + hi) / 2

KUKA_IIWA = "KUKA, LBR iiwa 7 R800 / 14 R820 specification (Spez LBR iiwa, 2016): dimensions, axis data"


def iiwa(name, model, offsets, vel, effort, payload, reach, mass, summary):
    axes = [[0, 0, 1], [0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1]]
    lim = [170, 120, 170, 120, 170, 120, 175]
    rows = [dict(name="a%d" % (i + 1), link="link%d" % (i + 1), axis=axes[i], origin=[0, 0, offsets[i]],
                 lower=-lim[i], upper=lim[i], vel=vel[i], effort=effort[i]) for i in range(7)]
    return dict(name=name, maker="KUKA", model=model, type="collaborative", payload=payload, reach=reach, mass=mass,
                repeatability=0.0001, rows=rows, flange_origin=[0, 0, offsets[7]], radius=[0.07, 0.05],
                reach_point="link6", reach_from="link2", summary=summary,
                sources=[KUKA_IIWA, "KUKA, LBR iiwa datasheet (2019): payload, reach, mass"],
                comment=["Link offsets along the upright arm (all axes at zero: the candle pose); axis heights",
                         "as in KUKA's dimension drawing. KUKA's reach is the distance from axis 2 to the wrist",
                         "point (axis 6)."],
                estimated="the split of the column between axes 1-2, 3-4, 5-6 (only axis heights matter), the link masses and inertias")


ARMS += [
    iiwa("iiwa7", "LBR iiwa 7 R800", [0.15, 0.19, 0.21, 0.19, 0.21, 0.19, 0.081, 0.045],
         [98, 98, 100, 130, 140, 180, 180], [176, 176, 110, 110, 110, 40, 40], 7, 0.8, 23.9,
         "7-axis collaborative arm, 7 kg payload, 800 mm reach"),
    iiwa("iiwa14", "LBR iiwa 14 R820", [0.1575, 0.2025, 0.2045, 0.2155, 0.1845, 0.2155, 0.081, 0.045],
         [85, 85, 100, 75, 130, 135, 135], [320, 320, 176, 176, 110, 40, 40], 14, 0.82, 29.9,
         "7-axis collaborative arm, 14 kg payload, 820 mm reach"),
]


def six_axis(name, maker, model, typ, origins, flange, axes, lims, vel, payload, reach, mass, rep, sources, summary,
             comment, estimated, effort=None, reach_point="link5", reach_from=None, radius=(0.08, 0.05), flange_rpy=None,
             names=None):
    names = names or ["a1", "a2", "a3", "a4", "a5", "a6"]
    rows = []
    for i in range(6):
        r = dict(name=names[i], link="link%d" % (i + 1), axis=axes[i], origin=origins[i], lower=lims[i][0],
                 upper=lims[i][1], vel=vel[i] if vel else None)
        if effort:
            r["effort"] = effort[i]
        rows.append(r)
    spec = dict(name=name, maker=maker, model=model, type=typ, payload=payload, reach=reach, mass=mass,
                repeatability=rep, rows=rows, flange_origin=flange, radius=list(radius), reach_point=reach_point,
                summary=summary, sources=sources, comment=comment, estimated=estimated,
                flange_rpy=flange_rpy or [0, "pi/2", 0])
    if reach_from:
        spec["reach_from"] = reach_from
    return spec


KUKA_AXES = [[0, 0, -1], [0, 1, 0], [0, 1, 0], [-1, 0, 0], [0, 1, 0], [-1, 0, 0]]
KUKA_LIMS = [(-170, 170), (-190, 45), (-120, 156), (-185, 185), (-120, 120), (-350, 350)]
KUKA_COMMENT = ["KUKA's zero: upper arm and forearm stretched forward (A2 = 0 horizontal); A1 and A4, A6",
                "turn the other way round from their axis as KUKA's controller counts them. The reach is KUKA's:",
                "the wrist point's (axis 5) largest horizontal distance from axis 1."]
ABB_AXES = [[0, 0, 1], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]]
ABB_COMMENT = ["ABB's calibration pose at zero: upper arm vertical, forearm horizontal. The reach is ABB's:",
               "the wrist centre's (axis 5) largest horizontal distance from axis 1."]

ARMS += [
    six_axis("kr6_r900", "KUKA", "KR 6 R900-2 (KR AGILUS)", "industrial",
             [[0, 0, 0], [0.025, 0, 0.4], [0.455, 0, 0], [0, 0, 0.035], [0.42, 0, 0], [0, 0, 0]], [0.08, 0, 0],
             KUKA_AXES, KUKA_LIMS, [360, 300, 360, 381, 388, 615], 6, 0.901, 52, 0.00002,
             ["KUKA, KR AGILUS KR 6 R900-2 specification (2021): dimensions, axis data",
              "KUKA, KR AGILUS datasheet (2021): payload 6 kg, reach 901 mm, mass approx. 52 kg"],
             "6-axis industrial arm, 6 kg payload, 901 mm reach", KUKA_COMMENT,
             "the axis speeds (from memory of the datasheet, not re-checked), the link masses and inertias"),
    six_axis("kr10_r1100", "KUKA", "KR 10 R1100-2 (KR AGILUS)", "industrial",
             [[0, 0, 0], [0.025, 0, 0.4], [0.56, 0, 0], [0, 0, 0.035], [0.515, 0, 0], [0, 0, 0]], [0.08, 0, 0],
             KUKA_AXES, KUKA_LIMS, [220, 210, 270, 381, 311, 492], 10, 1.101, 55, 0.00002,
             ["KUKA, KR AGILUS KR 10 R1100-2 specification (2021): dimensions, axis data",
              "KUKA, KR AGILUS datasheet (2021): payload 10 kg, reach 1101 mm, mass approx. 55 kg"],
             "6-axis industrial arm, 10 kg payload, 1101 mm reach", KUKA_COMMENT,
             "the axis speeds, the mass (approx. 55 kg), the link masses and inertias"),
    six_axis("irb120", "ABB", "IRB 120-3/0.6", "industrial",
             [[0, 0, 0], [0, 0, 0.29], [0, 0, 0.27], [0, 0, 0.07], [0.302, 0, 0], [0, 0, 0]], [0.072, 0, 0],
             ABB_AXES, [(-165, 165), (-110, 110), (-110, 70), (-160, 160), (-120, 120), (-400, 400)],
             [250, 250, 250, 320, 320, 420], 3, 0.58, 25, 0.00001,
             ["ABB, IRB 120 product specification (3HAC035960-001, 2019): dimensions, axis data",
              "ABB, IRB 120 datasheet (2019): payload 3 kg, reach 580 mm, mass 25 kg"],
             "6-axis industrial arm, 3 kg payload, 580 mm reach", ABB_COMMENT, "the link masses and inertias",
             radius=(0.06, 0.04)),
    six_axis("irb1200", "ABB", "IRB 1200-5/0.9", "industrial",
             [[0, 0, 0], [0, 0, 0.399], [0, 0, 0.448], [0, 0, 0.042], [0.451, 0, 0], [0, 0, 0]], [0.082, 0, 0],
             ABB_AXES, [(-170, 170), (-100, 135), (-200, 70), (-270, 270), (-130, 130), (-400, 400)],
             [288, 240, 297, 400, 405, 600], 5, 0.901, 54, 0.000025,
             ["ABB, IRB 1200 product specification (3HAC046982-001, 2020): dimensions, axis data",
              "ABB, IRB 1200 datasheet (2020): payload 5 kg, reach 901 mm, mass 54 kg"],
             "6-axis industrial arm, 5 kg payload, 901 mm reach", ABB_COMMENT,
             "the axis speeds, the link masses and inertias"),
    six_axis("irb4600", "ABB", "IRB 4600-60/2.05", "industrial",
             [[0, 0, 0], [0.175, 0, 0.495], [0, 0, 0.9], [0, 0, 0.175], [0.96, 0, 0], [0, 0, 0]], [0.135, 0, 0],
             ABB_AXES, [(-180, 180), (-90, 150), (-180, 75), (-400, 400), (-125, 120), (-400, 400)],
             [175, 175, 175, 250, 250, 360], 60, 2.05, 435, 0.00006,
             ["ABB, IRB 4600 product specification (3HAC032885-001, 2019): dimensions, axis data",
              "ABB, IRB 4600 datasheet (2019): payload 60 kg, reach 2.05 m, mass 435 kg"],
             "6-axis industrial arm, 60 kg payload, 2.05 m reach", ABB_COMMENT,
             "the link masses and inertias", radius=(0.2, 0.12)),
    six_axis("lrmate200id", "FANUC", "LR Mate 200iD", "industrial",
             [[0, 0, 0], [0.05, 0, 0.33], [0, 0, 0.33], [0, 0, 0.035], [0.335, 0, 0], [0, 0, 0]], [0.08, 0, 0],
             [[0, 0, 1], [0, 1, 0], [0, -1, 0], [-1, 0, 0], [0, -1, 0], [-1, 0, 0]],
             [(-170, 170), (-100, 145), (-70, 190), (-190, 190), (-125, 125), (-360, 360)],
             [450, 380, 520, 550, 545, 1000], 7, 0.717, 25, 0.00001,
             ["FANUC, LR Mate 200iD datasheet (2020): dimensions, axis ranges and speeds, payload 7 kg, reach 717 mm, mass 25 kg"],
             "6-axis industrial arm, 7 kg payload, 717 mm reach",
             ["FANUC's zero: upper arm vertical, forearm horizontal. FANUC's controller shows J3 relative to the",
              "horizon (J3 + J2 here); this file's J3 is the relative joint angle (as ROS-Industrial's driver",
              "converts it). The reach is the wrist centre's (J5) largest horizontal distance from J1."],
             "the split of the J2/J3 ranges, the link masses and inertias", names=["j1", "j2", "j3", "j4", "j5", "j6"],
             radius=(0.06, 0.04)),
    six_axis("crx10ia", "FANUC", "CRX-10iA", "collaborative",
             [[0, 0, 0], [0, 0, 0.245], [0, 0, 0.54], [0, 0, 0], [0.54, 0, 0], [0, -0.15, 0]], [0.16, 0, 0],
             [[0, 0, 1], [0, 1, 0], [0, -1, 0], [-1, 0, 0], [0, -1, 0], [-1, 0, 0]],
             [(-180, 180), (-180, 180), (-270, 270), (-190, 190), (-180, 180), (-190, 190)],
             [120, 120, 180, 180, 180, 180], 10, 1.249, 39, 0.00004,
             ["FANUC, CRX-10iA datasheet (2021): payload 10 kg, reach 1249 mm, mass 39 kg, axis speeds",
              "FANUC, CRX series brochure (2021): upper arm and forearm 540 mm, wrist offsets 150/160 mm"],
             "6-axis collaborative arm, 10 kg payload, 1249 mm reach",
             ["Upper arm vertical and forearm horizontal at zero. The reach is the flange's largest horizontal",
              "distance from J1 (540 + 540 + 160 mm along, 150 mm across)."],
             "the base height (0.245 m), the wrist's joint layout, the axis ranges, the link masses and inertias",
             reach_point="flange", names=["j1", "j2", "j3", "j4", "j5", "j6"], radius=(0.07, 0.05)),
    six_axis("tx2_60", "Staubli", "TX2-60", "industrial",
             [[0, 0, 0], [0, 0, 0.375], [0, 0.02, 0.29], [0, 0, 0], [0, 0, 0.31], [0, 0, 0]], [0, 0, 0.07],
             [[0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1]],
             [(-180, 180), (-127.5, 127.5), (-142.5, 142.5), (-270, 270), (-121, 132.5), (-270, 270)],
             [435, 410, 540, 995, 1065, 1445], 3.5, 0.67, 51.4, 0.00002,
             ["Staubli, TX2-60 family datasheet (2020): dimensions, axis ranges, payload 3.5 kg nominal, reach 670 mm, mass 51.4 kg"],
             "6-axis industrial arm, 3.5 kg nominal payload, 670 mm reach",
             ["Staubli's zero: the arm upright (upper arm, forearm and flange on one vertical line). The reach is",
              "the flange's largest horizontal distance from axis 1 (290 + 310 + 70 mm)."],
             "the axis speeds, the link masses and inertias", reach_point="flange", flange_rpy=[0, 0, 0],
             names=["j1", "j2", "j3", "j4", "j5", "j6"], radius=(0.07, 0.045)),
    six_axis("tx2_90", "Staubli", "TX2-90", "industrial",
             [[0, 0, 0], [0.05, 0, 0.478], [0, 0.05, 0.425], [0, 0, 0], [0, 0, 0.425], [0, 0, 0]], [0, 0, 0.1],
             [[0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1]],
             [(-180, 180), (-130, 147.5), (-145, 145), (-270, 270), (-115, 140), (-270, 270)],
             [400, 400, 430, 540, 475, 760], 7, 1.0, 114, 0.00003,
             ["Staubli, TX2-90 family datasheet (2020): dimensions, axis ranges, payload 7 kg nominal, reach 1000 mm, mass 114 kg"],
             "6-axis industrial arm, 7 kg nominal payload, 1000 mm reach",
             ["Staubli's zero: the arm upright. The reach is the flange's largest horizontal distance from axis 1",
              "(50 + 425 + 425 + 100 mm)."],
             "the axis ranges of J2, J3, J5 and the speeds, the link masses and inertias", reach_point="flange",
             flange_rpy=[0, 0, 0], names=["j1", "j2", "j3", "j4", "j5", "j6"], radius=(0.1, 0.06)),
    six_axis("gp7", "Yaskawa", "Motoman GP7", "industrial",
             [[0, 0, 0], [0.04, 0, 0.33], [0, 0, 0.445], [0, 0, 0.04], [0.44, 0, 0], [0, 0, 0]], [0.08, 0, 0],
             [[0, 0, 1], [0, 1, 0], [0, -1, 0], [-1, 0, 0], [0, -1, 0], [-1, 0, 0]],
             [(-170, 170), (-65, 145), (-70, 190), (-190, 190), (-135, 135), (-360, 360)],
             [375, 315, 410, 550, 550, 1000], 7, 0.927, 34, 0.00001,
             ["Yaskawa, Motoman GP7 datasheet (2019): dimensions, axis ranges and speeds, payload 7 kg, reach 927 mm, mass 34 kg"],
             "6-axis industrial arm, 7 kg payload, 927 mm reach",
             ["Yaskawa's zero: upper arm vertical, forearm horizontal (axes S, L, U, R, B, T). The reach is the",
              "wrist centre's (B axis) largest horizontal distance from S."],
             "the link masses and inertias", names=["s", "l", "u", "r", "b", "t"], radius=(0.07, 0.045)),
    six_axis("hc10", "Yaskawa", "Motoman HC10", "collaborative",
             [[0, 0, 0], [0, 0, 0.275], [0, 0, 0.7], [0.5, 0, 0], [0, -0.1625, 0], [0, 0, -0.17]], [0, -0.13, 0],
             [[0, 0, 1], [0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 0, -1], [0, -1, 0]],
             [(-210, 210), (-210, 210), (-360, 360), (-210, 210), (-210, 210), (-210, 210)],
             [130, 130, 180, 180, 250, 250], 10, 1.2, 47, 0.0001,
             ["Yaskawa, Motoman HC10 datasheet (2018): payload 10 kg, reach 1200 mm, mass 47 kg, axis speeds"],
             "6-axis collaborative arm, 10 kg payload, 1200 mm reach",
             ["Upper arm vertical and forearm horizontal at zero; a UR-like offset wrist. The reach is measured",
              "from the shoulder (L axis) to the wrist's first axis (R): upper arm 700 + forearm 500 mm."],
             "the wrist offsets (162.5, 170, 130 mm), the axis ranges, the link masses and inertias",
             reach_point="link4", reach_from="link2", flange_rpy=["pi/2", 0, 0], names=["s", "l", "u", "r", "b", "t"],
             radius=(0.07, 0.05)),
    six_axis("m1013", "Doosan Robotics", "M1013", "collaborative",
             [[0, 0, 0], [0, 0, 0.1525], [0, 0, 0.62], [0, 0, 0], [0, 0, 0.559], [0, 0, 0]], [0, 0, 0.121],
             [[0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1]],
             [(-360, 360), (-360, 360), (-160, 160), (-360, 360), (-360, 360), (-360, 360)],
             [120, 120, 180, 225, 225, 225], 10, 1.3, 33, 0.0001,
             ["Doosan Robotics, M1013 datasheet (2020): payload 10 kg, reach 1300 mm, mass 33 kg, axis ranges and speeds"],
             "6-axis collaborative arm, 10 kg payload, 1300 mm reach",
             ["Doosan's zero: the arm upright. The reach is measured from the shoulder (J2) to the flange:",
              "620 + 559 + 121 mm."],
             "the shoulder's lateral offsets (left out), the link masses and inertias", reach_point="flange",
             reach_from="link2", flange_rpy=[0, 0, 0], names=["j1", "j2", "j3", "j4", "j5", "j6"],
             effort=[346, 346, 163, 50, 50, 50], radius=(0.07, 0.05)),
]

ARMS += [
    dict(name="tm5_900", maker="Techman Robot", model="TM5-900", type="collaborative", payload=4, reach=0.9,
         mass=22.6, repeatability=0.00005, convention="standard",
         rows=[dict(name="j1", d=0.1452, alpha="-pi/2", lower=-270, upper=270, vel=180, effort=157),
               dict(name="j2", a=0.429, theta="-pi/2", lower=-180, upper=180, vel=180, effort=157),
               dict(name="j3", a=0.4115, lower=-155, upper=155, vel=180, effort=157),
               dict(name="j4", d=-0.1223, alpha="pi/2", theta="pi/2", lower=-180, upper=180, vel=225, effort=43),
               dict(name="j5", d=0.106, alpha="pi/2", lower=-180, upper=180, vel=225, effort=43),
               dict(name="j6", d=0.11315, lower=-270, upper=270, vel=225, effort=43)],
         radius=[0.06, 0.045], flange=0, reach_point="flange", reach_from="j2",
         summary="6-axis collaborative arm with a wrist camera, 4 kg payload, 900 mm reach",
         sources=["Techman Robot, TM5-900 hardware installation manual (2019): DH table, axis ranges and speeds",
                  "Techman Robot, TM5 series datasheet (2019): payload 4 kg, reach 900 mm, mass 22.6 kg"],
         comment=["Standard DH. The datasheet's reach is nominal: measured from the shoulder (J2) to the flange,",
                  "the DH table gives more (README, The robot library)."],
         estimated="the joint torques, the link masses and inertias"),
    dict(name="xarm6", maker="UFACTORY", model="xArm 6", type="collaborative", payload=5, reach=0.7, mass=12.2,
         repeatability=0.0001, convention="modified",
         rows=[dict(name="joint1", d=0.267, lower=-360, upper=360, vel=180, effort=50),
               dict(name="joint2", alpha="-pi/2", theta=-1.3849179, lower=-118, upper=120, vel=180, effort=50),
               dict(name="joint3", a=0.28948866, theta=1.3849179, lower=-225, upper=11, vel=180, effort=32),
               dict(name="joint4", a=0.0775, alpha="-pi/2", d=0.3425, lower=-360, upper=360, vel=180, effort=32),
               dict(name="joint5", alpha="pi/2", lower=-97, upper=180, vel=180, effort=32),
               dict(name="joint6", a=0.076, alpha="-pi/2", d=0.097, lower=-360, upper=360, vel=180, effort=20)],
         radius=[0.05, 0.04], flange=0, reach_point="flange", reach_from="joint2",
         summary="6-axis collaborative arm, 5 kg payload, 700 mm reach",
         sources=["UFACTORY, xArm 6 kinematic and dynamic parameters (developer manual, 2021): modified DH",
                  "UFACTORY, xArm 6 datasheet (2021): payload 5 kg, reach 700 mm, mass 12.2 kg, joint ranges, 180 deg/s"],
         comment=["Modified DH with UFACTORY's theta offsets (joint 2 -1.3849 rad, joint 3 +1.3849 rad). The",
                  "datasheet's reach is nominal: from joint 2 to the flange the table gives more (README)."],
         estimated="the joint torques, the link masses and inertias"),
    dict(name="gen3", maker="Kinova", model="Gen3 (7 DoF)", type="collaborative", payload=4, reach=0.902, mass=8.2,
         repeatability=0.0001, convention="standard", base=None,
         rows=[dict(name="joint1", type="continuous", alpha="pi/2", d=-0.2848, vel=79.64, effort=39, mass=1.377),
               dict(name="joint2", alpha="pi/2", d=-0.0118, theta="pi", lower=-128.9, upper=128.9, vel=79.64, effort=39, mass=1.163),
               dict(name="joint3", type="continuous", alpha="pi/2", d=-0.4208, theta="pi", vel=79.64, effort=39, mass=1.163),
               dict(name="joint4", alpha="pi/2", d=-0.0128, theta="pi", lower=-147.8, upper=147.8, vel=79.64, effort=39, mass=0.93),
               dict(name="joint5", type="continuous", alpha="pi/2", d=-0.3143, theta="pi", vel=69.9, effort=9, mass=0.678),
               dict(name="joint6", alpha="pi/2", theta="pi", lower=-120.3, upper=120.3, vel=69.9, effort=9, mass=0.678),
               dict(name="joint7", type="continuous", alpha="pi", d=-0.1674, theta="pi", vel=69.9, effort=9, mass=0.5)],
         radius=[0.05, 0.04], flange=0, reach_point="flange", reach_from="joint2", base_rpy=True,
         summary="7-axis ultra-lightweight arm, 4 kg payload (mid-range), 902 mm reach",
         sources=["Kinova, Gen3 user guide (2021): classic DH parameters, joint ranges, speeds and torques",
                  "Kinova, kortex_description URDF (2021): link masses",
                  "Kinova, Gen3 datasheet (2021): payload 4 kg mid-range / 2 kg full reach, reach 902 mm, mass 8.2 kg"],
         comment=["Kinova's classic DH with its base rotation (pi about x) and theta offsets of pi; joints 1, 3, 5",
                  "and 7 turn without limit. The reach is measured from the shoulder (joint 2) to the flange."],
         estimated="the link inertias and centres of mass"),
]

ARMS += [
    dict(name="ls6_b602s", maker="Epson", model="LS6-B602S", type="scara", payload=6, reach=0.6, mass=17,
         repeatability=0.00002,
         rows=[dict(name="j1", link="link1", axis=[0, 0, 1], origin=[0, 0, 0.3995], lower=-132, upper=132, vel=420),
               dict(name="j2", link="link2", axis=[0, 0, 1], origin=[0.325, 0, 0], lower=-150, upper=150, vel=720),
               dict(name="j3", link="link3", type="prismatic", axis=[0, 0, -1], origin=[0.275, 0, 0], lower=0,
                    upper=0.2, vel=1.1),
               dict(name="j4", link="link4", axis=[0, 0, -1], origin=[0, 0, 0], lower=-360, upper=360, vel=2000)],
         flange_origin=[0, 0, -0.05], flange_rpy=["pi", 0, 0], radius=[0.06, 0.04], reach_point="flange",
         summary="4-axis SCARA, 6 kg maximum (2 kg rated) payload, 600 mm reach, 200 mm stroke",
         sources=["Epson, LS-B series SCARA datasheet (2020): LS6-B602S reach 600 mm, stroke 200 mm, joint ranges, payload, mass"],
         comment=["Arm 1 then arm 2 about vertical axes, the quill (j3) moves down, j4 turns the tool. The reach",
                  "is arm 1 + arm 2 from j1."],
         estimated="the split 325 + 275 mm of the 600 mm reach, the base height, the joint speeds, the link masses and inertias"),
    dict(name="gantry_xyz", maker="Festo", model="EXCH-60 gantry (strokes estimated)",
         type="gantry", payload=10, mass=60,
         rows=[dict(name="x", link="carriage_x", type="prismatic", axis=[1, 0, 0], origin=[0, 0, 1.2], lower=0,
                    upper=1.5, vel=3, acc=20),
               dict(name="y", link="carriage_y", type="prismatic", axis=[0, 1, 0], origin=[0, 0, 0], lower=0,
                    upper=1.0, vel=3, acc=20),
               dict(name="z", link="quill", type="prismatic", axis=[0, 0, -1], origin=[0, 0, 0], lower=0, upper=0.4,
                    vel=1.5, acc=10)],
         flange_origin=[0, 0, -0.1], flange_rpy=["pi", 0, 0], radius=[0.05, 0.04], reach_point="flange",
         summary="3-axis Cartesian gantry (x, y planar gantry with a vertical z axis)",
         sources=["Festo, EXCH planar surface gantry catalogue (2019): speeds up to 5 m/s, accelerations up to 50 m/s^2, strokes to order"],
         comment=["Three prismatic axes; the strokes (1.5 x 1.0 x 0.4 m) are one choice from the catalogue's",
                  "range, not a fixed product. No reach: gantries are specified by their strokes."],
         estimated="the strokes, speeds, payload and mass (typical values of the catalogue's range)"),
]
for spec in ARMS:
    if spec["name"] == "gantry_xyz":
        spec["reach"] = None
        for r in spec["rows"]:
            r["effort"] = 500
