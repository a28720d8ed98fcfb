#!/usr/bin/env python3
"""Writes the URDFs of the textbook's arms under robots/ (except two_link_planar, the lead's).

The URDFs are generated so that every number is traceable to its source here; run from the
repository root:  python3 tools/model/make_robots.py
Each arm's README says where its parameters come from and what we chose where the source is
silent. Frames: z up, gravity -z; revolute angles in rad, prismatic displacements in m.
"""
import math
import os

HDR = '<?xml version="1.0"?>\n'


def fmt(x):
    return "%.9g" % x


def v3(a):
    return " ".join(fmt(x) for x in a)


def inertial(m, c, I, rpy=(0, 0, 0)):
    """I = (ixx, iyy, izz, ixy, iyz, ixz) about the centre of mass."""
    ixx, iyy, izz, ixy, iyz, ixz = I
    return (f'    <inertial>\n      <origin xyz="{v3(c)}" rpy="{v3(rpy)}"/>\n'
            f'      <mass value="{fmt(m)}"/>\n'
            f'      <inertia ixx="{fmt(ixx)}" ixy="{fmt(ixy)}" ixz="{fmt(ixz)}" iyy="{fmt(iyy)}" '
            f'iyz="{fmt(iyz)}" izz="{fmt(izz)}"/>\n    </inertial>\n')


def link(name, inert=""):
    if not inert:
        return f'  <link name="{name}"/>\n'
    return f'  <link name="{name}">\n{inert}  </link>\n'


def joint(name, typ, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=(0, 0, 1), lim=None,
          damping=None, friction=None):
    s = (f'  <joint name="{name}" type="{typ}">\n    <parent link="{parent}"/>\n'
         f'    <child link="{child}"/>\n    <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>\n')
    if typ != "fixed":
        s += f'    <axis xyz="{v3(axis)}"/>\n'
    if lim:
        s += (f'    <limit lower="{fmt(lim[0])}" upper="{fmt(lim[1])}" effort="{fmt(lim[2])}" '
              f'velocity="{fmt(lim[3])}"/>\n')
    if damping is not None:
        s += f'    <dynamics damping="{fmt(damping)}" friction="{fmt(friction or 0)}"/>\n'
    return s + "  </joint>\n"


def write(name, comment, body):
    d = os.path.join("robots", name)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name + ".urdf"), "w") as f:
        f.write(HDR + "<!-- " + comment.strip() + " -->\n" + f'<robot name="{name}">\n' + body + "</robot>\n")


# ---------------------------------------------------------------------------------------------
# Two-link polar (RP) arm, Example 3.2-1: point mass m at distance r on a rotating arm
POLAR = dict(m=2.0, J=0.05, g=9.8)


def polar():
    p = POLAR
    body = link("base")
    body += joint("theta", "revolute", "base", "arm", axis=(0, -1, 0), lim=(-math.pi, math.pi, 100, 5))
    # the rotating arm: the book has none; ours has J about the joint axis, mass on the axis
    body += link("arm", inertial(0.5, (0, 0, 0), (p["J"], p["J"], p["J"], 0, 0, 0)))
    body += joint("r", "prismatic", "arm", "mass", axis=(1, 0, 0), lim=(0.1, 1.0, 200, 2))
    body += link("mass", inertial(p["m"], (0, 0, 0), (0, 0, 0, 0, 0, 0)))
    write("two_link_polar", f"""
Two-link polar (RP) arm, Lewis-Dawson-Abdallah Example 3.2-1 (Fig. 3.2.3): joint 1 turns the arm
in the vertical x-z plane (theta from the horizontal +x, axis 0 -1 0), joint 2 slides the point
mass m = {p['m']} kg out to radius r in [0.1, 1] m. The book's arm has no other inertia; ours adds
J = {p['J']} kg m^2 about the joint-1 axis (mass 0.5 kg on the axis), so M = diag(J + m r^2, m)
stays positive definite at r = 0; the closed form used in tests adds J to m11 of (11).""", body)


# ---------------------------------------------------------------------------------------------
# Three-link cylindrical arm, Exercise 3.2-3
CYL = dict(J=0.2, m1=3.0, m2=2.0)


def cylindrical():
    p = CYL
    body = link("base")
    body += joint("theta", "revolute", "base", "column", axis=(0, 0, 1), lim=(-math.pi, math.pi, 100, 3))
    body += link("column", inertial(5.0, (0, 0, 0.5), (p["J"], p["J"], p["J"], 0, 0, 0)))
    body += joint("h", "prismatic", "column", "carriage", axis=(0, 0, 1), lim=(0.1, 1.0, 200, 1))
    body += link("carriage", inertial(p["m1"], (0, 0, 0), (0, 0, 0, 0, 0, 0)))
    body += joint("r", "prismatic", "carriage", "hand", axis=(1, 0, 0), lim=(0.1, 0.8, 200, 1))
    body += link("hand", inertial(p["m2"], (0, 0, 0), (0, 0, 0, 0, 0, 0)))
    write("three_link_cylindrical", f"""
Three-link cylindrical arm, Lewis-Dawson-Abdallah Exercise 3.2-3 (Fig. 3.2.5), q = [theta h r]:
a column turning about the vertical (inertia J = {p['J']} kg m^2 about its axis, 5 kg on the axis),
a carriage sliding up it (point mass m1 = {p['m1']} kg on the axis) and a hand sliding out radially
(point mass m2 = {p['m2']} kg at radius r). (2): M = diag(J + m2 r^2, m1 + m2, m2).""", body)


# ---------------------------------------------------------------------------------------------
# SCARA, Appendix C.1 (AdeptOne-like numbers: our choice, the book gives symbols only)
SCARA = dict(L1=0.425, L2=0.375, d0=0.877, m1=12.0, m2=8.0, m3=2.0, m4=1.0,
             I1=0.25, I2=0.12, I3=0.008, I4=0.004)


def scara():
    p = SCARA
    rod = lambda m, L, Iz: (0.02 * Iz, Iz, Iz, 0, 0, 0)
    body = link("base")
    body += joint("q1", "revolute", "base", "link1", xyz=(0, 0, p["d0"]), lim=(-2.6, 2.6, 200, 3))
    body += link("link1", inertial(p["m1"], (p["L1"] / 2, 0, 0), rod(p["m1"], p["L1"], p["I1"])))
    body += joint("q2", "revolute", "link1", "link2", xyz=(p["L1"], 0, 0), lim=(-2.6, 2.6, 100, 3))
    body += link("link2", inertial(p["m2"], (p["L2"] / 2, 0, 0), rod(p["m2"], p["L2"], p["I2"])))
    body += joint("q3", "prismatic", "link2", "quill", xyz=(p["L2"], 0, 0), lim=(-0.2, 0.0, 300, 1))
    body += link("quill", inertial(p["m3"], (0, 0, 0), (p["I3"], p["I3"], p["I3"], 0, 0, 0)))
    body += joint("q4", "revolute", "quill", "tool", lim=(-2.6, 2.6, 20, 6))
    body += link("tool", inertial(p["m4"], (0, 0, 0), (p["I4"], p["I4"], p["I4"], 0, 0, 0)))
    write("scara", f"""
SCARA arm, Lewis-Dawson-Abdallah Appendix C.1 (AdeptOne/AdeptTwo layout), q = [q1 q2 q3 q4]:
two revolute joints about vertical axes (links L1 = {p['L1']} m, L2 = {p['L2']} m, centres of mass at
mid-link), a prismatic quill q3 (positive up, so n3 = (m3 + m4) g) and the tool roll q4, all axes
parallel to +z. The book gives symbols only; masses m = {p['m1']}, {p['m2']}, {p['m3']}, {p['m4']} kg and
Izz = {p['I1']}, {p['I2']}, {p['I3']}, {p['I4']} kg m^2 (about each centre of mass) are our choice.""", body)


# ---------------------------------------------------------------------------------------------
# Standard DH chains (Corke's conventions): frame i = frame i-1 Rz(theta) Tz(d) Tx(a) Rx(alpha)
def dh_chain(name, comment, dh, links, limits):
    """dh: list of (type, theta0, d, a, alpha); links: (m, r (com in DH frame i), I (ixx, iyy,
    izz, ixy, iyz, ixz) about the com in frame i). Body i frame = frame i-1 * Rz(theta)
    (revolute) or * Rz(theta0) Tz(d) (prismatic); the link's DH frame i is then
    Tz(d) Tx(a) Rx(alpha) (revolute) or Tx(a) Rx(alpha) (prismatic) away."""
    body = link("base")
    parent = "base"
    prev_xyz, prev_rpy = (0, 0, 0), (0, 0, 0)
    for i, ((typ, th0, d, a, al), (m, r, I), lim) in enumerate(zip(dh, links, limits)):
        child = "link%d" % (i + 1)
        jn = "joint%d" % (i + 1)
        if typ == "R":
            body += joint(jn, "revolute", parent, child, prev_xyz, prev_rpy, (0, 0, 1), lim)
            # DH frame i in body i: Tz(d) Tx(a) Rx(alpha); com and inertia in frame i
            to_frame = ((a, 0, d), al)
        else:
            # prismatic: the joint origin carries Rz(theta0), the body slides along z by q = d
            xyz, rpy = prev_xyz, prev_rpy
            body += joint(jn, "prismatic", parent, child, xyz, rpy_compose(rpy, th0), (0, 0, 1), lim)
            to_frame = ((a, 0, 0), al)
        (ax, ay, az), alpha = to_frame
        ca, sa = math.cos(alpha), math.sin(alpha)
        # com in body frame: t + Rx(alpha) r
        c = (ax + r[0], ay + ca * r[1] - sa * r[2], az + sa * r[1] + ca * r[2])
        body += link(child, inertial(m, c, I, (alpha, 0, 0)))
        prev_xyz, prev_rpy = (ax, ay, az), (alpha, 0, 0)
        parent = child
    body += joint("tool_joint", "fixed", parent, "tool", prev_xyz, prev_rpy)
    body += link("tool")
    write(name, comment, body)


def rpy_compose(rpy, yaw):
    """Rx(roll) then Rz(yaw) (intrinsic) as URDF rpy: only used with roll = 0 or yaw = 0 here."""
    if abs(yaw) < 1e-15:
        return rpy
    if abs(rpy[0]) < 1e-15:
        return (0, 0, yaw)
    # R = Rx(r) Rz(y): convert to fixed-axis rpy (R = Rz(Y) Ry(P) Rx(R))
    r = rpy[0]
    cr, sr, cy, sy = math.cos(r), math.sin(r), math.cos(yaw), math.sin(yaw)
    R = [[cy, -sy, 0], [cr * sy, cr * cy, -sr], [sr * sy, sr * cy, cr]]
    pitch = math.asin(-R[2][0])
    roll = math.atan2(R[2][1], R[2][2])
    yaw2 = math.atan2(R[1][0], R[0][0])
    return (roll, pitch, yaw2)


# PUMA 560: Armstrong, Khatib & Burdick (1986) parameters as tabulated in Corke's Robotics
# Toolbox (puma560.m, standard DH). Link 1: Armstrong give only Izz1 = 0.35 about the joint
# axis (frame-1 y); mass and the two other moments are irrelevant to the dynamics (the body
# turns about one fixed axis through its centre of mass) and are our choice.
PUMA_DH = [("R", 0, 0, 0, math.pi / 2), ("R", 0, 0, 0.4318, 0), ("R", 0, 0.15005, 0.0203, -math.pi / 2),
           ("R", 0, 0.4318, 0, math.pi / 2), ("R", 0, 0, 0, -math.pi / 2), ("R", 0, 0, 0, 0)]
PUMA_LINKS = [
    (10.0, (0, 0, 0), (0.2, 0.35, 0.2, 0, 0, 0)),
    (17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539, 0, 0, 0)),
    # Armstrong's Izz3 = 0.0125 violates the triangle inequality (Iyy3 = 0.086 > 0.066 + 0.0125):
    # no rigid body has these moments, and the model refuses them. We use 0.020, the smallest
    # physical value (Iyy3 = Ixx3 + Izz3: a flat plate).
    (4.8, (-0.0203, -0.0141, 0.070), (0.066, 0.086, 0.020, 0, 0, 0)),
    (0.82, (0, 0.019, 0), (1.8e-3, 1.3e-3, 1.8e-3, 0, 0, 0)),
    (0.34, (0, 0, 0), (0.3e-3, 0.4e-3, 0.3e-3, 0, 0, 0)),
    (0.09, (0, 0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3, 0, 0, 0)),
]
D = math.pi / 180
PUMA_LIM = [(-160 * D, 160 * D, 97.6, 8), (-225 * D, 45 * D, 186.4, 8), (-45 * D, 225 * D, 89.4, 8),
            (-110 * D, 170 * D, 24.2, 10), (-100 * D, 100 * D, 20.1, 10), (-266 * D, 266 * D, 21.3, 10)]


def puma():
    dh_chain("puma560", """
PUMA 560, Lewis-Dawson-Abdallah Appendix C.3 [Armstrong, Khatib & Burdick 1986]. Kinematics
(standard DH, Paul & Zhang) and link masses, centres of mass and inertias of links 2-6 are
Armstrong's as tabulated in Corke's Robotics Toolbox (puma560.m), except Izz3: Armstrong's
0.0125 kg m^2 violates the triangle inequality (Iyy3 0.086 > Ixx3 0.066 + Izz3), which no rigid
body can, so the model refuses it; we use 0.020, the smallest physical value. Link 1: Armstrong give only
Izz1 = 0.35 kg m^2 about the joint axis; its mass (10 kg, on the axis) and its other two moments
(0.2 kg m^2) do not enter the dynamics and are our choice. Armstrong's effective motor
inertias (1.14, 4.71, 0.827, 0.2, 0.179, 0.193 kg m^2, joint side) are not in the URDF: they
belong to the controller config (gear ratio, rotor inertia); see README.md.""", PUMA_DH, PUMA_LINKS, PUMA_LIM)


# Lai, Ohkawa & Jin, Table 1: two-link vertical arm
LAI = dict(m1=3.0, m2=0.6, l1=0.35, l2=0.28, I1=0.262, I2=0.0313, fv=0.2)


def lai():
    p = LAI
    body = link("base")
    body += joint("joint1", "revolute", "base", "link1", axis=(0, -1, 0), lim=(-math.pi, math.pi, 50, 10),
                  damping=p["fv"], friction=0)
    I1 = (p["I1"] / 2 + 1e-3, p["I1"], p["I1"] / 2 + 1e-3, 0, 0, 0)
    body += link("link1", inertial(p["m1"], (p["l1"] / 2, 0, 0), I1))
    body += joint("joint2", "revolute", "link1", "link2", xyz=(p["l1"], 0, 0), axis=(0, -1, 0),
                  lim=(-math.pi, math.pi, 20, 10), damping=p["fv"], friction=0)
    I2 = (p["I2"] / 2 + 1e-4, p["I2"], p["I2"] / 2 + 1e-4, 0, 0, 0)
    body += link("link2", inertial(p["m2"], (p["l2"] / 2, 0, 0), I2))
    body += joint("tool_joint", "fixed", "link2", "tool", xyz=(p["l2"], 0, 0))
    body += link("tool")
    write("lai_two_link_vertical", f"""
Two-link vertical arm of Lai, Ohkawa & Jin, "A new discrete-time robot model and its validity
test", Table 1: m = {p['m1']}, {p['m2']} kg, l = {p['l1']}, {p['l2']} m, inertia {p['I1']}, {p['I2']} (the table says
"kg-m"; we read kg m^2, about each centre of mass and the joint axis), viscous friction
{p['fv']} N m s/rad per joint (URDF <dynamics damping>). The paper leaves out the centres of mass:
we put them at mid-link (lg = l/2) and say so. Angles from the horizontal +x in the vertical x-z
plane (axis 0 -1 0), as in the book's Example 3.2-2. The two inertia moments perpendicular to
the joint axis do not enter the planar dynamics; they are our choice (half of the axial one,
plus a little, so the tensor is physical).""", body)


# Stanford arm (Appendix C.2, [Bejczy 1974], [Paul 1981]): the parameters Paul tabulates as
# given in Corke's Robotics Toolbox (stanford.m), centres of mass converted to metres (Paul's
# table is in decimetres-like units for links 2, 3, 5, 6: see README).
STAN_DH = [("R", 0, 0.412, 0, -math.pi / 2), ("R", 0, 0.154, 0, math.pi / 2), ("P", -math.pi / 2, 0, 0.0203, 0),
           ("R", 0, 0, 0, -math.pi / 2), ("R", 0, 0, 0, math.pi / 2), ("R", 0, 0, 0, 0)]
# One reading of the table is forced by the book's own C.2 (tests/model/README.md):
#  - link 3's 2.51 kg m^2 is about the frame-3 origin, not the centre of mass: m22's constant
#    4.721 = Jm2 2.193 + Iyy2 0.018 + 2.51 exactly, with the parallel-axis m3 z3^2 already inside;
#    about the centre of mass that is 2.51 - 4.25 * 0.6447^2 = 0.7435;
STAN_I3_COM = 2.51 - 4.25 * 0.6447 ** 2
STAN_LINKS = [
    (9.29, (0, 0.0175, -0.1105), (0.276, 0.255, 0.071, 0, 0, 0)),
    (5.01, (0, -0.1054, 0), (0.108, 0.018, 0.100, 0, 0, 0)),
    (4.25, (0, 0, -0.6447), (STAN_I3_COM, STAN_I3_COM, 0.006, 0, 0, 0)),
    (1.08, (0, 0.092, -0.054), (0.002, 0.001, 0.001, 0, 0, 0)),
    (0.630, (0, 0.0566, 0.003), (0.003, 0.0004, 0.003, 0, 0, 0)),
    (0.51, (0, 0, 0.1554), (0.013, 0.013, 0.0003, 0, 0, 0)),
]
STAN_LIM = [(-170 * D, 170 * D, 100, 3), (-170 * D, 170 * D, 100, 3), (12 * 0.0254, 108 * 0.0254, 300, 1),
            (-170 * D, 170 * D, 20, 5), (-90 * D, 90 * D, 20, 5), (-170 * D, 170 * D, 20, 5)]


def stanford():
    dh_chain("stanford", """
Stanford manipulator, Lewis-Dawson-Abdallah Appendix C.2 [Bejczy 1974], [Paul 1981]: RRPRRR,
standard DH as in Corke's Robotics Toolbox (stanford.m), masses 9.29, 5.01, 4.25, 1.08, 0.63,
0.51 kg (links 3-6 sum to 6.47 kg: the 6.47 of the book's m12, m13, n3) and inertias from the same
table. The centres of mass of links 2, 3, 5, 6 are printed there as -1.054, -6.447, 0.566,
1.554 (not metres); we read them as decimetres (0.1054 m, 0.6447 m, ...): link 3's 0.6447 m
times 4.25 kg is the 2.74 kg m of the book's -5.47995 d3 = -2 (6.47) (0.4235) d3. Link 3's 2.51
kg m^2 is taken about the frame origin (0.7435 about the centre of mass), as C.2's m22 requires
(see tools/model/make_robots.py). Izz5 (printed 0) is
our 0.003 kg m^2 so the tensor is physical. Motor inertias (0.953, 2.193, 0.782, 0.106, 0.097,
0.020 kg m^2, direct drive) belong to the controller config.""", STAN_DH, STAN_LINKS, STAN_LIM)


# A 7-joint arm for the benchmark (KUKA LBR iiwa-like geometry, parameters our choice)
ARM7_DH = [("R", 0, 0.34, 0, -math.pi / 2), ("R", 0, 0, 0, math.pi / 2), ("R", 0, 0.40, 0, math.pi / 2),
           ("R", 0, 0, 0, -math.pi / 2), ("R", 0, 0.40, 0, -math.pi / 2), ("R", 0, 0, 0, math.pi / 2),
           ("R", 0, 0.126, 0, 0)]
ARM7_LINKS = [
    (4.0, (0, 0.03, 0.12), (0.10, 0.09, 0.02, 0, 0.01, 0)),
    (4.0, (0.0003, 0.059, 0.042), (0.05, 0.018, 0.044, 0, 0.002, 0)),
    (3.0, (0, 0.03, 0.13), (0.08, 0.075, 0.01, 0, 0.005, 0)),
    (2.7, (0, 0.067, 0.034), (0.03, 0.01, 0.029, 0, 0.002, 0)),
    (1.7, (0.0001, 0.021, 0.076), (0.02, 0.018, 0.005, 0, 0.001, 0)),
    (1.8, (0, 0.0006, 0.0004), (0.005, 0.0036, 0.0047, 0, 0, 0)),
    (0.3, (0, 0, 0.02), (0.001, 0.001, 0.001, 0, 0, 0)),
]
ARM7_LIM = [(-170 * D, 170 * D, 320, 1.5), (-120 * D, 120 * D, 320, 1.5), (-170 * D, 170 * D, 176, 1.7),
            (-120 * D, 120 * D, 176, 1.3), (-170 * D, 170 * D, 110, 2.2), (-120 * D, 120 * D, 40, 2.3),
            (-175 * D, 175 * D, 40, 2.3)]


def arm7():
    dh_chain("seven_dof_arm", """
A 7-joint arm for the dynamics benchmark and the property tests: KUKA LBR iiwa-like geometry
(standard DH, offsets 0.34, 0.40, 0.40, 0.126 m); masses, centres of mass and inertias are
plausible values of our choice, not a vendor's.""", ARM7_DH, ARM7_LINKS, ARM7_LIM)


if __name__ == "__main__":
    polar()
    cylindrical()
    scara()
    puma()
    lai()
    stanford()
    arm7()
