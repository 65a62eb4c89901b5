#!/usr/bin/env python3
"""Writes the delta robot of the catalogue (assets/library/irb360.yaml): a closed chain.

The mechanism: three arms on horizontal motor axes 120 deg apart, each carrying a parallelogram
(modelled as one rod with a universal joint at the elbow: a pitch and a yaw) down to a platform
that stays parallel to the base. In the file the platform hangs from leg 1 (through two joints
that undo leg 1's rotations, so it stays parallel); legs 2 and 3 close on it with point closures.

klimt's dependent joints are explicit functions q = f(inputs). The delta's forward kinematics
(three motor angles -> platform) has no compact closed form, its inverse per leg has one. So the
independent coordinates are motor 1 and leg 1's two elbow angles, which place the platform
directly; motors 2 and 3 follow from the platform position by the leg inverse kinematics (closed
form), and their elbow angles from the rod directions. Every loop then holds exactly in the
kinematics (test: library_test.cpp), and IK and motions work on the three coordinates.
Usage: python3 scripts/library/delta.py   (also checks the expressions numerically)
"""
import math
import os

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "library", "irb360.yaml")

# Estimated (ABB publishes the working range, not the arm lengths): chosen so that the platform
# covers the published 1130 mm diameter, 250 mm high working range.
R, r, LA, LB = 0.2, 0.05, 0.35, 0.85
PHI = [0.0, 2 * math.pi / 3, 4 * math.pi / 3]


def num(x):
    return "%.12g" % x


def pn(x):
    """A number inside an expression: muparser refuses a sign right after an operator (+-0.5)."""
    return "(%.12g)" % x if x < 0 else "%.12g" % x


def platform_expr():
    """P (platform centre, world) from upper_arm1, elbow1_a, rod1 as muparser strings."""
    t, a, b = "upper_arm1", "elbow1_a", "rod1"
    px = "(%s+%s*cos(%s)+%s*cos(%s+%s)*cos(%s))" % (pn(R - r), pn(LA), t, pn(LB), t, a, b)
    py = "(%s*sin(%s))" % (pn(LB), b)
    pz = "(-%s*sin(%s)-%s*sin(%s+%s)*cos(%s))" % (pn(LA), t, pn(LB), t, a, b)
    return px, py, pz


def leg_xyz(i):
    """X, Y, Z of the platform in leg i's frame, relative to its sphere centre's fixed part."""
    px, py, pz = platform_expr()
    c, s = math.cos(PHI[i]), math.sin(PHI[i])
    X = "(%s*%s+%s*%s-%s)" % (pn(c), px, pn(s), py, pn(R - r))
    Y = "(-%s*%s+%s*%s)" % (pn(s), px, pn(c), py)
    return X, Y, pz


def motor_expr(i):
    X, Y, Z = leg_xyz(i)
    K = "((%s^2+%s^2+%s^2+%s)/%s)" % (X, Y, Z, pn(LA * LA - LB * LB), pn(2 * LA))
    rho = "sqrt(%s^2+%s^2)" % (X, Z)
    # The elbow-out branch: theta = -acos(K / rho) - atan2(Z, X) (the other one folds the arm in).
    return "-acos(%s/%s)-atan2(%s,%s)" % (K, rho, Z, X)


def elbow_exprs(i, motor):
    X, Y, Z = leg_xyz(i)
    ux = "(%s-%s*cos(%s))" % (X, pn(LA), motor)
    uy = "(%s)" % Y
    uz = "(%s+%s*sin(%s))" % (Z, pn(LA), motor)
    pitch = "atan2(-%s,%s)-%s" % (uz, ux, motor)
    yaw = "asin(%s/%s)" % (uy, pn(LB))
    return pitch, yaw


def evaluate(expr, env):
    e = expr.replace("^", "**")
    return eval(e, {"sin": math.sin, "cos": math.cos, "acos": math.acos, "asin": math.asin, "atan2": math.atan2,
                    "sqrt": math.sqrt}, env)


def leg_ik(P, i):
    c, s = math.cos(PHI[i]), math.sin(PHI[i])
    X = c * P[0] + s * P[1] - (R - r)
    Y = -s * P[0] + c * P[1]
    Z = P[2]
    K = (X * X + Y * Y + Z * Z + LA * LA - LB * LB) / (2 * LA)
    th = -math.acos(K / math.hypot(X, Z)) - math.atan2(Z, X)
    ux, uy, uz = X - LA * math.cos(th), Y, Z + LA * math.sin(th)
    return th, math.atan2(-uz, ux) - th, math.asin(uy / LB)


def check():
    """The expressions against the geometry: for platform positions, leg 1's coordinates from
    the leg IK give back the position and the other legs' motor angles."""
    worst = 0
    for P in [(0, 0, -0.75), (0.3, -0.2, -0.8), (-0.45, 0.2, -0.7), (0.1, 0.5, -0.9)]:
        t1, a1, b1 = leg_ik(P, 0)
        env = {"upper_arm1": t1, "elbow1_a": a1, "rod1": b1}
        px, py, pz = (evaluate(e, env) for e in platform_expr())
        worst = max(worst, abs(px - P[0]), abs(py - P[1]), abs(pz - P[2]))
        for i in (1, 2):
            th, pa, ya = leg_ik(P, i)
            m = evaluate(motor_expr(i), env)
            env2 = dict(env, **{"upper_arm%d" % (i + 1): m})
            pe, ye = elbow_exprs(i, "upper_arm%d" % (i + 1))
            worst = max(worst, abs(m - th), abs(evaluate(pe, env2) - pa), abs(evaluate(ye, env2) - ya))
    assert worst < 1e-12, worst
    return worst


def main():
    worst = check()
    P0 = (0.0, 0.0, -0.75)
    t1, a1, b1 = leg_ik(P0, 0)
    src = ["ABB, IRB 360 FlexPicker product specification (3HAC030005-001, 2019): IRB 360-1/1130 working range 1130 mm diameter x 250 mm, payload 1 kg, mass 120 kg"]
    L = []
    L.append("# ABB IRB 360-1/1130 FlexPicker: delta robot (closed chain), 1 kg payload, working range 1130 x 250 mm.")
    L.append("# Written for klimt from the maker's published data (facts only):")
    L += ["#   - " + s for s in src]
    L += ["# " + x if x else "#" for x in __doc__.strip().split("Usage:")[0].strip().splitlines()[2:]]
    L.append("# Frames: base at the centre of the three motor axes (1.2 m above the floor), z up; the platform stays parallel to it;")
    L.append("# the tcp 0.05 m below the platform centre. Upper arms turn downwards for positive angles.")
    L.append("# Estimated (not published): base radius %g, platform radius %g, upper arm %g, rod %g m;" % (R, r, LA, LB))
    L.append("# the joint ranges, the masses and inertias. The fourth (rotary) axis is left out.")
    L.append("# Generated by scripts/library/delta.py (expressions checked there to %.1e rad); edit there." % max(worst, 1e-16))
    L.append("name: irb360")
    L.append("datasheet:")
    L.append("  maker: ABB")
    L.append("  model: IRB 360-1/1130 FlexPicker")
    L.append("  kind: arm")
    L.append("  type: delta")
    L.append("  payload: 1")
    L.append("  mass: 120")
    L.append("  repeatability: 0.0001")
    L.append("  reach_point: tcp")
    L.append("  sources:")
    L += ['    - "%s"' % s for s in src]
    L.append('  notes: "Working range 1130 mm diameter x 250 mm (a cylinder, not one reach figure). Arm lengths, ranges and masses estimated. Independent coordinates: upper_arm1, elbow1_a, rod1 (see the header)."')
    L.append("links:")
    L.append("  - name: base")
    L.append("    inertial: {mass: 20, com: [0, 0, 0.05], inertia: [0.3, 0.3, 0.5, 0, 0, 0]}")
    L.append("    successors:")
    for i in range(3):
        c, s = math.cos(PHI[i]), math.sin(PHI[i])
        L.append("      - {name: upper_arm%d, origin: {xyz: [%s, %s, 0], rpy: [0, 0, %s]}}" % (
            i + 1, num(R * c), num(R * s), ["0", "2*pi/3", "4*pi/3"][i]))
    for i in range(3):
        n = i + 1
        L.append("  - name: upper_arm%d" % n)
        L.append("    joint: {type: revolute, axis: [0, 1, 0]}")
        if i == 0:
            L.append("    value: %s" % num(t1))
        else:
            L.append('    depends: {on: [upper_arm1, elbow1_a, rod1], fn: "%s"}' % motor_expr(i))
        L.append("    limits: {lower: -0.7, upper: 1.4, velocity: 10, effort: 200}")
        L.append("    inertial: {mass: 1.2, com: [%s, 0, 0], inertia: [0.0006, %s, %s, 0, 0, 0]}" % (
            num(LA / 2), num(1.2 * LA * LA / 12), num(1.2 * LA * LA / 12)))
        L.append("    successors:")
        L.append("      - {name: elbow%d_a, origin: {xyz: [%s, 0, 0]}}" % (n, num(LA)))
        L.append("  - name: elbow%d_a" % n)
        L.append("    joint: {type: revolute, axis: [0, 1, 0]}")
        if i == 0:
            L.append("    value: %s" % num(a1))
            L.append("    limits: {lower: -0.6, upper: 2.4}")
        else:
            pe, _ = elbow_exprs(i, "upper_arm%d" % n)
            L.append('    depends: {on: [upper_arm1, elbow1_a, rod1, upper_arm%d], fn: "%s"}' % (n, pe))
        L.append("    inertial: {mass: 0}")
        L.append("    successors:")
        L.append("      - {name: rod%d, origin: {xyz: [0, 0, 0]}}" % n)
        L.append("  - name: rod%d" % n)
        L.append("    joint: {type: revolute, axis: [0, 0, 1]}")
        if i == 0:
            L.append("    value: %s" % num(b1))
            L.append("    limits: {lower: -0.9, upper: 0.9}")
        else:
            _, ye = elbow_exprs(i, "upper_arm%d" % n)
            L.append('    depends: {on: [upper_arm1, elbow1_a, rod1, upper_arm%d], fn: "%s"}' % (n, ye))
        L.append("    inertial: {mass: 0.4, com: [%s, 0, 0], inertia: [0.0002, %s, %s, 0, 0, 0]}" % (
            num(LB / 2), num(0.4 * LB * LB / 12), num(0.4 * LB * LB / 12)))
        L.append("    successors:")
        if i == 0:
            L.append("      - {name: platform_yaw, origin: {xyz: [%s, 0, 0]}}" % num(LB))
        else:
            L.append("      - {name: platform_p%d, origin: {xyz: [%s, 0, 0]}, closure: point}" % (n, num(LB)))
    L.append("  - name: platform_yaw")
    L.append("    joint: {type: revolute, axis: [0, 0, 1]}")
    L.append("    depends: {on: rod1, multiplier: -1}")
    L.append("    inertial: {mass: 0}")
    L.append("    successors:")
    L.append("      - {name: platform, origin: {xyz: [0, 0, 0]}}")
    L.append("  - name: platform")
    L.append("    joint: {type: revolute, axis: [0, 1, 0]}")
    L.append('    depends: {on: [upper_arm1, elbow1_a], fn: "-(upper_arm1+elbow1_a)"}')
    L.append("    inertial: {mass: 0.5, com: [%s, 0, -0.02], inertia: [0.0004, 0.0004, 0.0007, 0, 0, 0]}" % num(-r))
    L.append("    successors:")
    for i in (1, 2):
        c, s = math.cos(PHI[i]), math.sin(PHI[i])
        L.append("      - {name: platform_p%d, origin: {xyz: [%s, %s, 0]}}" % (i + 1, num(r * (c - 1)), num(r * s)))
    L.append("      - {name: tcp, origin: {xyz: [%s, 0, -0.05], rpy: [pi, 0, 0]}}" % num(-r))
    for i in (2, 3):
        L.append("  - name: platform_p%d" % i)
        L.append("    inertial: {mass: 0}")
    L.append("end_effectors:")
    L.append("  - {name: tcp, kind: RTCP}")
    L.append("bases:")
    L.append("  - {name: base, origin: {xyz: [0, 0, 1.2]}}  # hung 1.2 m above the floor, as installed")
    with open(OUT, "w") as f:
        f.write("\n".join(L) + "\n")
    print("irb360: expressions checked to %.2e" % worst)


if __name__ == "__main__":
    main()
