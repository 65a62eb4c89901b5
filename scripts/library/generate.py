#!/usr/bin/env python3
"""Writes the arms of the library catalogue (assets/library/*.yaml) from the specs in arms.py.

Why a generator: the kinematic data, limits and masses of each arm are the maker's, but the mass
properties of the links are not published for most arms. They are estimated here by one rule for
all, so that the estimates are consistent across the catalogue and reproducible:

  * each link is a solid cylinder of the spec's radius along the segment from its joint to the
    next joint (or the flange); its mass is the published link mass where the maker gives one,
    else the published total mass split by fixed fractions (FRACTIONS below);
  * a link with no length (a wrist joint whose next joint meets it) is a solid sphere of the
    radius instead.

The grippers are written by hand (their mechanisms differ too much for one rule).
Usage: python3 scripts/library/generate.py   (from the checkout; rewrites the arm files)
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
import arms  # noqa: E402

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "library")

# Fractions of the total mass per moving link when the maker publishes only the total (the
# base keeps the rest). Chosen once from the arms that publish link masses (UR e-series: the
# shoulder and upper arm hold about 60 % of the moving mass, the wrist links 5-8 % each).
FRACTIONS = {
    3: [0.30, 0.25, 0.10],
    4: [0.30, 0.25, 0.08, 0.05],
    6: [0.18, 0.22, 0.12, 0.06, 0.04, 0.02],
    7: [0.12, 0.14, 0.11, 0.10, 0.06, 0.04, 0.02],
}


def fmt(x):
    if abs(x) < 5e-13:
        return "0"
    s = "%.6g" % x
    return s


def vec(v):
    return "[" + ", ".join(fmt(x) for x in v) + "]"


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def matvec(m, v):
    return [sum(m[i][k] * v[k] for k in range(3)) for i in range(3)]


def cylinder_inertia(mass, radius, seg):
    """(com, [ixx iyy izz ixy ixz iyz]) of a solid cylinder along seg from the origin."""
    length = math.sqrt(sum(x * x for x in seg))
    if length < 1e-9:
        i = 0.4 * mass * radius * radius
        return [0, 0, 0], [i, i, i, 0, 0, 0]
    u = [x / length for x in seg]
    ia = 0.5 * mass * radius * radius
    it = mass * (3 * radius * radius + length * length) / 12
    t = [[it * ((1 if i == j else 0) - u[i] * u[j]) + ia * u[i] * u[j] for j in range(3)] for i in range(3)]
    com = [x / 2 for x in seg]
    return com, [t[0][0], t[1][1], t[2][2], t[0][1], t[0][2], t[1][2]]


def deg(x):
    return x * math.pi / 180


def val(x):
    """A number, or a DH entry written as an expression of pi ("pi/2", "-pi/2", "pi")."""
    if isinstance(x, str):
        return eval(x, {"pi": math.pi})
    return x


def angle(d):
    """An angle given in degrees as the file writes it: whole or tenth degrees as D*pi/180 (as the
    datasheets give them), others (published in radians) as radians."""
    if abs(d * 10 - round(d * 10)) < 1e-9:
        return "%s*pi/180" % ("%g" % d)
    return "%.10g" % deg(d)


def limits_text(r, prismatic=False):
    parts = []
    if r.get("lower") is not None:
        parts.append("lower: " + (fmt(r["lower"]) if prismatic else angle(r["lower"])))
        parts.append("upper: " + (fmt(r["upper"]) if prismatic else angle(r["upper"])))
    if r.get("vel") is not None:
        parts.append("velocity: " + (fmt(r["vel"]) if prismatic else angle(r["vel"])))
    if r.get("acc") is not None:
        parts.append("acceleration: " + fmt(r["acc"]))
    if r.get("effort") is not None:
        parts.append("effort: " + fmt(r["effort"]))
    return "{" + ", ".join(parts) + "}"


def link_masses(spec):
    rows = spec["rows"]
    if all(r.get("mass") is not None for r in rows):
        return [r["mass"] for r in rows], False
    fr = FRACTIONS[len(rows)]
    return [spec["mass"] * f for f in fr], True


def datasheet_text(spec, estimated_masses):
    out = ["datasheet:"]
    out.append("  maker: " + spec["maker"])
    out.append("  model: " + spec["model"])
    out.append("  kind: arm")
    out.append("  type: " + spec["type"])
    for k in ("payload", "reach", "mass", "repeatability"):
        if spec.get(k) is not None:
            out.append("  %s: %s" % (k, fmt(spec[k])))
    if spec.get("reach_point"):
        out.append("  reach_point: " + spec["reach_point"])
    if spec.get("reach_from"):
        out.append("  reach_from: " + spec["reach_from"])
    out.append("  sources:")
    for s in spec["sources"]:
        out.append('    - "%s"' % s)
    notes = spec.get("notes", "")
    if estimated_masses:
        notes = (notes + " " if notes else "") + "Link masses estimated: the published total mass split by fixed fractions."
    notes = (notes + " " if notes else "") + "Link inertias estimated (solid cylinders, scripts/library/generate.py)."
    out.append('  notes: "%s"' % notes.replace('"', "'"))
    return out


def header(spec):
    lines = ["# %s %s: %s." % (spec["maker"], spec["model"], spec["summary"])]
    lines.append("# Written for klimt from the maker's published data (facts only):")
    for s in spec["sources"]:
        lines.append("#   - " + s)
    for c in spec.get("comment", []):
        lines.append("# " + c if c else "#")
    lines.append("# Estimated (not published): " + spec.get("estimated", "the link inertias") + ".")
    lines.append("# Generated by scripts/library/generate.py from scripts/library/arms.py; edit there.")
    return lines


def dh_arm(spec):
    rows = spec["rows"]
    masses, est = link_masses(spec)
    conv = spec["convention"]
    out = header(spec)
    out.append("name: " + spec["name"])
    out += datasheet_text(spec, est)
    out.append("dh_table:")
    out.append("  convention: " + conv)
    if spec.get("base_rpy"):
        # Kinova's table starts with a turn of pi about x (frame 0 points down).
        out.append("  base: {origin: {xyz: [0, 0, 0], rpy: [pi, 0, 0]}}")
    out.append("  rows:")
    n = len(rows)
    for i, r in enumerate(rows):
        # The link's extent in its own frame: standard DH, to (a, 0, d) of its own row;
        # modified DH, to the next row's origin (or the flange).
        if conv == "standard":
            seg = [r.get("a", 0), 0, r.get("d", 0)]
        else:
            if i + 1 < n:
                nx = rows[i + 1]
                seg = [nx.get("a", 0), 0, 0]
                dz = matvec(rot_x(val(nx.get("alpha", 0))), [0, 0, nx.get("d", 0)])
                seg = [seg[k] + dz[k] for k in range(3)]
            else:
                seg = [0, 0, spec["flange"]]
        radius = spec["radius"][1] if i >= n - 3 else spec["radius"][0]
        com, inertia = cylinder_inertia(masses[i], radius, seg)
        fields = ["name: " + r["name"]]
        for k in ("a", "alpha", "d", "theta"):
            if r.get(k):
                v = r[k]
                fields.append("%s: %s" % (k, v if isinstance(v, str) else fmt(v)))
        if r.get("type"):
            fields.append("type: " + r["type"])
        if r.get("value") is not None:
            fields.append("value: " + fmt(r["value"]))
        if r.get("lower") is not None or r.get("vel") is not None or r.get("effort") is not None:
            fields.append("limits: " + limits_text(r))
        fields.append("inertial: {mass: %s, com: %s, inertia: %s}" % (fmt(masses[i]), vec(com), vec(inertia)))
        out.append("    - {" + ", ".join(fields) + "}")
    ee = "  end_effector: {name: flange, kind: RTCP"
    if spec.get("flange"):
        ee += ", origin: {xyz: [0, 0, %s]}" % fmt(spec["flange"])
    out.append(ee + "}")
    return out


def offset_arm(spec):
    """Link-offset arms: all frames parallel to the base at zero, joint axes as the controller's."""
    rows = spec["rows"]
    masses, est = link_masses(spec)
    out = header(spec)
    out.append("name: " + spec["name"])
    out += datasheet_text(spec, est)
    out.append("links:")
    base_mass = spec["mass"] - sum(masses) if spec.get("mass") else 1.0
    first = rows[0]["origin"]
    com, inertia = cylinder_inertia(max(base_mass, 0.5), spec["radius"][0] * 1.3, first)
    out.append("  - name: base_link")
    out.append("    inertial: {mass: %s, com: %s, inertia: %s}" % (fmt(max(base_mass, 0.5)), vec(com), vec(inertia)))
    out.append("    successors:")
    out.append("      - {name: %s, origin: {xyz: %s}}" % (rows[0]["link"], vec(first)))
    n = len(rows)
    for i, r in enumerate(rows):
        nxt = rows[i + 1]["origin"] if i + 1 < n else spec["flange_origin"]
        radius = spec["radius"][1] if i >= n - 3 else spec["radius"][0]
        com, inertia = cylinder_inertia(masses[i], radius, nxt)
        prismatic = r.get("type") == "prismatic"
        out.append("  - name: " + r["link"])
        out.append("    joint: {type: %s, axis: %s, name: %s}" % (r.get("type", "revolute"), vec(r["axis"]), r["name"]))
        if r.get("value") is not None:
            out.append("    value: " + fmt(r["value"]))
        out.append("    limits: " + limits_text(r, prismatic))
        out.append("    inertial: {mass: %s, com: %s, inertia: %s}" % (fmt(masses[i]), vec(com), vec(inertia)))
        out.append("    successors:")
        if i + 1 < n:
            out.append("      - {name: %s, origin: {xyz: %s}}" % (rows[i + 1]["link"], vec(nxt)))
        else:
            rpy = spec.get("flange_rpy", [0, 0, 0])
            out.append("      - {name: flange, origin: {xyz: %s, rpy: %s}}" % (vec(nxt), "[" + ", ".join(
                x if isinstance(x, str) else fmt(x) for x in rpy) + "]"))
        for extra in r.get("extra_successors", []):
            out.append("      - " + extra)
    out.append("end_effectors:")
    out.append("  - {name: flange, kind: RTCP}")
    for extra in spec.get("extra_end_effectors", []):
        out.append("  - {name: %s, kind: VTCP}" % extra)
    out.append("bases:")
    out.append("  - {name: base_link, origin: {xyz: [0, 0, 0]}}")
    return out


def main():
    os.makedirs(OUT, exist_ok=True)
    for spec in arms.ARMS:
        lines = dh_arm(spec) if "convention" in spec else offset_arm(spec)
        with open(os.path.join(OUT, spec["name"] + ".yaml"), "w") as f:
            f.write("\n".join(lines) + "\n")
        print(spec["name"])


if __name__ == "__main__":
    main()
