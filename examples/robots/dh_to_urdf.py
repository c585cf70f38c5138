#!/usr/bin/env python3
"""Writes the example arms' URDF files from their published kinematic tables.

    python3 examples/robots/dh_to_urdf.py examples/robots

Each arm is a list of joints (theta offset, d, a, alpha) in standard DH
(T_i = Rz(theta_i + offset) Tz(d) Tx(a) Rx(alpha)) or modified DH (Craig:
T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)), their limits and a
collision radius per link. The URDFs put the same product into joint
origins, so their forward kinematics is the DH product exactly (the tests
check it); each link's collision shape is a cylinder over the segment to the
next joint, plus a sphere at the joint (link 1's starts above the base; in
modified DH the column up to joint 1 is the base's). Sources are in README.md.
"""

import math
import os
import sys

PI = math.pi


def deg(x):
    return x * PI / 180.0


# name, convention, joints [(offset, d, a, alpha)], flange (d, a, alpha) after
# the last joint (modified DH only), limits [(lower, upper)], velocities
# (rad/s), link radii (m)
ARMS = {
    "ur3e": dict(
        convention="standard",
        joints=[(0, 0.15185, 0, PI / 2), (0, 0, -0.24355, 0), (0, 0, -0.2132, 0),
                (0, 0.13105, 0, PI / 2), (0, 0.08535, 0, -PI / 2), (0, 0.0921, 0, 0)],
        limits=[(-2 * PI, 2 * PI)] * 2 + [(-PI, PI)] + [(-2 * PI, 2 * PI)] * 3,
        velocities=[deg(180)] * 3 + [deg(360)] * 3,
        radii=[0.045, 0.045, 0.04, 0.035, 0.035, 0.032],
    ),
    "abb_irb120": dict(
        convention="standard",
        joints=[(0, 0.290, 0, -PI / 2), (-PI / 2, 0, 0.270, 0), (0, 0, 0.070, -PI / 2),
                (0, 0.302, 0, PI / 2), (0, 0, 0, -PI / 2), (PI, 0.072, 0, 0)],
        limits=[(deg(-165), deg(165)), (deg(-110), deg(110)), (deg(-90), deg(70)),
                (deg(-160), deg(160)), (deg(-120), deg(120)), (deg(-400), deg(400))],
        velocities=[deg(250), deg(250), deg(250), deg(320), deg(320), deg(420)],
        radii=[0.07, 0.055, 0.05, 0.045, 0.035, 0.03],
    ),
    "franka_panda": dict(
        convention="modified",
        joints=[(0, 0.333, 0, 0), (0, 0, 0, -PI / 2), (0, 0.316, 0, PI / 2), (0, 0, 0.0825, PI / 2),
                (0, 0.384, -0.0825, -PI / 2), (0, 0, 0, PI / 2), (0, 0, 0.088, PI / 2)],
        flange=(0.107, 0, 0),
        limits=[(-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698),
                (-2.8973, 2.8973), (-0.0175, 3.7525), (-2.8973, 2.8973)],
        velocities=[2.1750] * 4 + [2.6100] * 3,
        radii=[0.06, 0.06, 0.06, 0.055, 0.055, 0.05, 0.045],
    ),
}


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def rot_x(t):
    c, s = math.cos(t), math.sin(t)
    return [[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]]


def rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]


def trans(x, y, z):
    return [[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]]


def identity():
    return trans(0, 0, 0)


def origin(t):
    """URDF origin xyz, rpy of a transform (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    r = t
    pitch = math.asin(max(-1.0, min(1.0, -r[2][0])))
    if abs(math.cos(pitch)) > 1e-12:
        roll = math.atan2(r[2][1], r[2][2])
        yaw = math.atan2(r[1][0], r[0][0])
    else:  # gimbal lock: yaw absorbs it
        roll = 0.0
        yaw = math.atan2(-r[0][1], r[1][1])
    fmt = lambda v: "%.17g" % (0.0 if abs(v) < 1e-15 else v)
    return ('xyz="%s %s %s" rpy="%s %s %s"' % (fmt(t[0][3]), fmt(t[1][3]), fmt(t[2][3]),
                                               fmt(roll), fmt(pitch), fmt(yaw)))


def cylinder_between(p, radius, skip=0.0):
    """A cylinder from the origin (or `skip` along the way) to p (URDF
    cylinders are centred, along z)."""
    full = math.sqrt(sum(c * c for c in p))
    if full - skip < 1e-9:
        return ""
    z = [c / full for c in p]
    length = full - skip
    p = [c * (skip + length / 2) * 2 / full for c in p]  # so that p/2 is the centre
    # rotation taking z to the segment's direction: about axis z x d
    axis = (-z[1], z[0], 0.0)
    s = math.sqrt(axis[0] ** 2 + axis[1] ** 2)
    angle = math.atan2(s, z[2])
    if s < 1e-12:
        r = identity() if z[2] > 0 else rot_x(PI)
    else:
        k = [a / s for a in axis]
        c, sn, v = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
        r = [[c + k[0] * k[0] * v, k[0] * k[1] * v - k[2] * sn, k[0] * k[2] * v + k[1] * sn, 0],
             [k[1] * k[0] * v + k[2] * sn, c + k[1] * k[1] * v, k[1] * k[2] * v - k[0] * sn, 0],
             [k[2] * k[0] * v - k[1] * sn, k[2] * k[1] * v + k[0] * sn, c + k[2] * k[2] * v, 0],
             [0, 0, 0, 1]]
    t = matmul(trans(p[0] / 2, p[1] / 2, p[2] / 2), r)
    return ('    <collision><origin %s/><geometry><cylinder radius="%.6g" length="%.9g"/></geometry></collision>\n'
            % (origin(t), radius, length))


def write(name, arm, out_dir):
    n = len(arm["joints"])
    lines = ['<?xml version="1.0"?>\n',
             '<!-- Written by examples/robots/dh_to_urdf.py from the published kinematic table (README.md). -->\n',
             '<robot name="%s">\n' % name,
             '  <link name="base_link">\n'
             '    <collision><origin xyz="0 0 0.02" rpy="0 0 0"/><geometry><cylinder radius="%.6g" length="0.04"/>'
             '</geometry></collision>\n' % (arm["radii"][0] + 0.01)]
    # Per joint i: its origin in the previous joint's frame, and the segment
    # its link spans to the next joint (in its own frame).
    origins, segments = [], []
    if arm["convention"] == "standard":
        fixed_prev = identity()
        for (offset, d, a, alpha) in arm["joints"]:
            origins.append(matmul(fixed_prev, rot_z(offset)))
            fixed_prev = matmul(matmul(trans(0, 0, d), trans(a, 0, 0)), rot_x(alpha))
            segments.append(fixed_prev)
        tip = fixed_prev
    else:
        table = arm["joints"]
        for i, (offset, d, a, alpha) in enumerate(table):
            origins.append(matmul(matmul(matmul(rot_x(alpha), trans(a, 0, 0)), trans(0, 0, d)), rot_z(offset)))
        fd, fa, falpha = arm["flange"]
        tip = matmul(matmul(rot_x(falpha), trans(fa, 0, 0)), trans(0, 0, fd))
        segments = origins[1:] + [tip]
        # Joint 1 sits d1 above the base: the column up to it is the base's
        # (it does not turn), from the top of the base plate.
        first = origins[0]
        lines.append(cylinder_between((first[0][3], first[1][3], first[2][3]), arm["radii"][0], 0.04))
    lines.append('  </link>\n')
    for i in range(n):
        lo, hi = arm["limits"][i]
        parent = "base_link" if i == 0 else "link%d" % i
        seg = segments[i]
        lines.append('  <joint name="joint%d" type="revolute">\n'
                     '    <parent link="%s"/><child link="link%d"/>\n'
                     '    <origin %s/>\n    <axis xyz="0 0 1"/>\n'
                     '    <limit lower="%.17g" upper="%.17g" velocity="%.17g" effort="100"/>\n  </joint>\n'
                     % (i + 1, parent, i + 1, origin(origins[i]), lo, hi, arm["velocities"][i]))
        lines.append('  <link name="link%d">\n' % (i + 1))
        # Link 1 stands on the base: its body starts above the base's top, so
        # that it keeps clear of the table the base is bolted to.
        if i > 0:
            lines.append('    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="%.6g"/></geometry>'
                         '</collision>\n' % arm["radii"][i])
        lines.append(cylinder_between((seg[0][3], seg[1][3], seg[2][3]), arm["radii"][i],
                                      arm["radii"][i] + 0.01 if i == 0 else 0.0))
        lines.append('  </link>\n')
    lines.append('  <joint name="flange_joint" type="fixed">\n    <parent link="link%d"/><child link="flange"/>\n'
                 '    <origin %s/>\n  </joint>\n  <link name="flange"/>\n</robot>\n' % (n, origin(tip)))
    with open(os.path.join(out_dir, name + ".urdf"), "w") as out:
        out.write("".join(lines))


if __name__ == "__main__":
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    for name, arm in ARMS.items():
        write(name, arm, out_dir)
