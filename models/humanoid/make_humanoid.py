#!/usr/bin/env python3
"""Generate ``humanoid.urdf``: a 19-actuator, torque-controlled primitive humanoid.

Run ``python models/humanoid/make_humanoid.py`` to rewrite ``humanoid.urdf`` next
to this file (the output is deterministic: running it twice gives the same bytes).
``--check`` only compares the generated text with the committed file.

The model is a standard URDF (boxes, cylinders and spheres; no meshes, no
``package://`` URIs) so that both Drake and pinocchio can load it. Drake-only
extensions live in the ``drake:`` XML namespace, which other parsers ignore:

* ``<drake:proximity_properties>`` on the sole contact spheres (friction),
* ``<drake:collision_filter_group>`` that filters every robot self-collision,
* ``<drake:rotor_inertia>`` / ``<drake:gear_ratio>`` inside each transmission's
  actuator (reflected rotor inertia = rotor_inertia * gear_ratio**2, which Drake
  adds to the diagonal of the mass matrix; pinocchio ignores it).

Conventions (x forward, y left, z up; every frame of the zero configuration is
aligned with the pelvis frame):

* Legs, six joints each, in this order: hip_yaw (z), hip_roll (x),
  hip_pitch (y), knee (y), ankle_pitch (y), ankle_roll (x). The three hip axes
  intersect at the hip point, and the two ankle axes at the ankle point.
* Every pitch joint turns about +y. Positive knee = flexion (the shank turns so
  that the foot goes backwards). A flat-footed bent-knee stance is
  hip_pitch = -a, knee = 2a, ankle_pitch = -a (thigh and shank have the same
  length, so the ankle is then straight under the hip). Negative hip_pitch
  swings the thigh forward, negative ankle_pitch lifts the toes.
* Positive hip_roll / ankle_roll / shoulder_roll turn about +x (for the left
  limb: away from the body). Negative elbow = flexion (hand moves forward),
  negative shoulder_pitch raises the arm forward.
* Each foot has a massless child link ``<side>_sole`` on a fixed joint: origin at
  the centre of the sole's bottom surface, z up, x forward. The ankle sits
  FOOT_ANKLE_BEHIND_CENTRE behind the sole centre, ANKLE_HEIGHT above it.
* Ground contact comes only from the four spheres at the sole corners (their
  lowest points lie exactly in the sole plane). The coarse boxes and spheres on
  pelvis, torso, head, thighs, shanks and hands are there only so that a fall
  (something other than a foot touching the ground) can be detected.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
URDF_PATH = HERE / "humanoid.urdf"

# ----------------------------------------------------------------------------
# Dimensions (metres)
# ----------------------------------------------------------------------------
HIP_Y = 0.095  # lateral offset of each hip from the pelvis centre
HIP_Z = -0.06  # hip point below the pelvis frame
THIGH = 0.44  # hip -> knee
SHANK = 0.44  # knee -> ankle
ANKLE_HEIGHT = 0.08  # ankle above the sole
FOOT_LENGTH = 0.22
FOOT_WIDTH = 0.10
FOOT_HEIGHT = 0.05  # visual foot box height
FOOT_ANKLE_BEHIND_CENTRE = 0.015  # ankle is this far behind the sole centre
CONTACT_SPHERE_RADIUS = 0.01
FOOT_FRICTION = 2.0  # per-geometry friction of the sole spheres; see robot_model.add_ground
OTHER_FRICTION = 1.0  # friction of the fall-detection geometry

WAIST_Z = 0.10  # waist joint above the pelvis frame
NECK_Z = 0.44  # neck above the waist joint
HEAD_RADIUS = 0.10
HEAD_CENTRE_Z = 0.12  # head centre above the neck
SHOULDER_Y = 0.21
SHOULDER_Z = 0.38  # above the waist joint
UPPER_ARM = 0.28  # shoulder -> elbow
FOREARM = 0.24
HAND_RADIUS = 0.045
HAND_Z = -0.29  # hand centre below the elbow

# ----------------------------------------------------------------------------
# Inertia of primitives (about their own centroid, in their own frame)
# ----------------------------------------------------------------------------


def box_inertia(mass: float, sx: float, sy: float, sz: float) -> np.ndarray:
    return (mass / 12.0) * np.diag([sy**2 + sz**2, sx**2 + sz**2, sx**2 + sy**2])


def cylinder_inertia(mass: float, radius: float, length: float, axis: str = "z") -> np.ndarray:
    """Solid cylinder whose symmetry axis is ``axis``."""
    axial = 0.5 * mass * radius**2
    transverse = mass * (3.0 * radius**2 + length**2) / 12.0
    diagonal = {"x": [axial, transverse, transverse],
                "y": [transverse, axial, transverse],
                "z": [transverse, transverse, axial]}[axis]
    return np.diag(diagonal)


def sphere_inertia(mass: float, radius: float) -> np.ndarray:
    return 0.4 * mass * radius**2 * np.eye(3)


@dataclass(frozen=True)
class MassPart:
    """A solid primitive of the link: mass, centroid (link frame), inertia about the centroid."""

    mass: float
    com: tuple[float, float, float]
    inertia: np.ndarray


def box_part(mass, size, com):
    return MassPart(mass, tuple(com), box_inertia(mass, *size))


def cylinder_part(mass, radius, length, com, axis="z"):
    return MassPart(mass, tuple(com), cylinder_inertia(mass, radius, length, axis))


def sphere_part(mass, radius, com):
    return MassPart(mass, tuple(com), sphere_inertia(mass, radius))


def combine(parts: list[MassPart]) -> tuple[float, np.ndarray, np.ndarray]:
    """Total mass, centre of mass and inertia about the centre of mass (parallel-axis theorem)."""
    mass = sum(p.mass for p in parts)
    com = sum(p.mass * np.asarray(p.com, dtype=float) for p in parts) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        d = np.asarray(p.com, dtype=float) - com
        inertia += p.inertia + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def check_inertia(name: str, mass: float, inertia: np.ndarray) -> None:
    """Positive mass, symmetric positive-definite inertia, triangle inequality on principal moments."""
    if not mass > 0.0:
        raise ValueError(f"{name}: mass must be > 0, got {mass}")
    if not np.allclose(inertia, inertia.T, atol=1e-15):
        raise ValueError(f"{name}: inertia not symmetric")
    moments = np.linalg.eigvalsh(inertia)
    if not moments.min() > 0.0:
        raise ValueError(f"{name}: inertia not positive definite: {moments}")
    a, b, c = moments
    if not (a + b >= c * (1 - 1e-12) and b + c >= a and a + c >= b):
        raise ValueError(f"{name}: principal moments break the triangle inequality: {moments}")


# ----------------------------------------------------------------------------
# Model description
# ----------------------------------------------------------------------------
MATERIALS = {
    "dark_grey": (0.25, 0.25, 0.28, 1.0),
    "light_grey": (0.75, 0.75, 0.78, 1.0),
    "blue": (0.20, 0.35, 0.75, 1.0),
    "orange": (0.95, 0.55, 0.15, 1.0),
    "skin": (0.90, 0.80, 0.70, 1.0),
    "black": (0.08, 0.08, 0.08, 1.0),
    "red": (0.85, 0.15, 0.15, 1.0),
    "green": (0.15, 0.70, 0.25, 1.0),
}


@dataclass(frozen=True)
class Shape:
    kind: str  # "box" | "cylinder" | "sphere"
    dims: tuple  # box: (sx, sy, sz); cylinder: (radius, length); sphere: (radius,)
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    material: str = "light_grey"
    name: str | None = None
    friction: float | None = None  # collision only: drake:proximity_properties


@dataclass
class Link:
    name: str
    parts: list[MassPart] = field(default_factory=list)  # empty: massless link
    visuals: list[Shape] = field(default_factory=list)
    collisions: list[Shape] = field(default_factory=list)


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str  # "revolute" | "fixed"
    parent: str
    child: str
    xyz: tuple = (0.0, 0.0, 0.0)
    axis: tuple | None = None
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0
    rotor_inertia: float = 0.0  # motor rotor inertia [kg m^2] (Drake extension)
    gear_ratio: float = 1.0  # reflected inertia = rotor_inertia * gear_ratio**2


X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
CYL_ALONG_X = (0.0, math.pi / 2, 0.0)
CYL_ALONG_Y = (math.pi / 2, 0.0, 0.0)

# Motor data: gear ratio and rotor inertia, chosen for reflected inertias of
# 0.05 kg m^2 (legs, waist) and 0.02 kg m^2 (arms): modest, typical of a
# geared electric humanoid.
LEG_GEAR, LEG_ROTOR = 50.0, 2.0e-5
ARM_GEAR, ARM_ROTOR = 50.0, 8.0e-6

# Joint limits per side: (lower, upper, effort [N m], velocity [rad/s]). Values for
# the left side; the right side mirrors roll and yaw ranges.
LEG_LIMITS = {
    "hip_yaw": (-0.5, 0.9, 150.0, 8.0),
    "hip_roll": (-0.5, 0.8, 250.0, 8.0),
    "hip_pitch": (-2.2, 0.6, 250.0, 10.0),
    "knee": (0.0, 2.4, 300.0, 10.0),
    "ankle_pitch": (-1.0, 0.8, 150.0, 10.0),
    "ankle_roll": (-0.5, 0.5, 100.0, 8.0),
}
ARM_LIMITS = {
    "shoulder_pitch": (-3.0, 1.0, 80.0, 10.0),
    "shoulder_roll": (-0.2, 2.6, 80.0, 10.0),
    "elbow": (-2.4, 0.0, 50.0, 12.0),
}
WAIST_LIMITS = (-1.0, 1.0, 100.0, 6.0)
MIRRORED = {"hip_yaw", "hip_roll", "shoulder_roll"}


def side_limits(table: dict, joint: str, sign: float):
    lower, upper, effort, velocity = table[joint]
    if sign < 0 and joint in MIRRORED:
        lower, upper = -upper, -lower
    return lower, upper, effort, velocity


def build_model() -> tuple[list[Link], list[Joint]]:
    links: list[Link] = []
    joints: list[Joint] = []

    # --- pelvis (floating base) ------------------------------------------------
    pelvis_size = (0.18, 0.30, 0.16)
    links.append(Link(
        "pelvis",
        parts=[box_part(10.0, pelvis_size, (0.0, 0.0, 0.0))],
        visuals=[Shape("box", pelvis_size, material="dark_grey")],
        collisions=[Shape("box", pelvis_size, name="pelvis_box", friction=OTHER_FRICTION)],
    ))

    for prefix, sign in (("l_", 1.0), ("r_", -1.0)):
        colour = "green" if sign > 0 else "red"
        # --- leg ---------------------------------------------------------------
        links.append(Link(
            f"{prefix}hip_yaw_link",
            parts=[cylinder_part(1.0, 0.05, 0.06, (0.0, 0.0, 0.03))],
            visuals=[Shape("cylinder", (0.05, 0.06), (0.0, 0.0, 0.03), material="dark_grey")],
        ))
        joints.append(Joint(f"{prefix}hip_yaw", "revolute", "pelvis", f"{prefix}hip_yaw_link",
                            (0.0, sign * HIP_Y, HIP_Z), Z,
                            *side_limits(LEG_LIMITS, "hip_yaw", sign),
                            rotor_inertia=LEG_ROTOR, gear_ratio=LEG_GEAR))
        links.append(Link(
            f"{prefix}hip_roll_link",
            parts=[cylinder_part(1.5, 0.05, 0.10, (0.0, 0.0, 0.0), axis="x")],
            visuals=[Shape("cylinder", (0.05, 0.10), rpy=CYL_ALONG_X, material="dark_grey")],
        ))
        joints.append(Joint(f"{prefix}hip_roll", "revolute", f"{prefix}hip_yaw_link",
                            f"{prefix}hip_roll_link", (0.0, 0.0, 0.0), X,
                            *side_limits(LEG_LIMITS, "hip_roll", sign),
                            rotor_inertia=LEG_ROTOR, gear_ratio=LEG_GEAR))
        thigh_size = (0.12, 0.12, 0.32)
        thigh_centre = (0.0, 0.0, -0.18)
        links.append(Link(
            f"{prefix}thigh",
            parts=[box_part(7.0, thigh_size, thigh_centre)],
            visuals=[Shape("box", thigh_size, thigh_centre, material=colour),
                     Shape("cylinder", (0.055, 0.12), rpy=CYL_ALONG_Y, material="dark_grey")],
            collisions=[Shape("box", thigh_size, thigh_centre, name=f"{prefix}thigh_box",
                              friction=OTHER_FRICTION)],
        ))
        joints.append(Joint(f"{prefix}hip_pitch", "revolute", f"{prefix}hip_roll_link",
                            f"{prefix}thigh", (0.0, 0.0, 0.0), Y,
                            *side_limits(LEG_LIMITS, "hip_pitch", sign),
                            rotor_inertia=LEG_ROTOR, gear_ratio=LEG_GEAR))
        shank_size = (0.09, 0.09, 0.32)
        shank_centre = (0.0, 0.0, -0.18)
        links.append(Link(
            f"{prefix}shank",
            parts=[box_part(3.5, shank_size, shank_centre)],
            visuals=[Shape("box", shank_size, shank_centre, material="light_grey"),
                     Shape("cylinder", (0.05, 0.11), rpy=CYL_ALONG_Y, material="dark_grey")],
            collisions=[Shape("box", shank_size, shank_centre, name=f"{prefix}shank_box",
                              friction=OTHER_FRICTION)],
        ))
        joints.append(Joint(f"{prefix}knee", "revolute", f"{prefix}thigh", f"{prefix}shank",
                            (0.0, 0.0, -THIGH), Y, *side_limits(LEG_LIMITS, "knee", sign),
                            rotor_inertia=LEG_ROTOR, gear_ratio=LEG_GEAR))
        links.append(Link(
            f"{prefix}ankle_link",
            parts=[cylinder_part(0.5, 0.035, 0.08, (0.0, 0.0, 0.0), axis="y")],
            visuals=[Shape("cylinder", (0.035, 0.08), rpy=CYL_ALONG_Y, material="dark_grey")],
        ))
        joints.append(Joint(f"{prefix}ankle_pitch", "revolute", f"{prefix}shank",
                            f"{prefix}ankle_link", (0.0, 0.0, -SHANK), Y,
                            *side_limits(LEG_LIMITS, "ankle_pitch", sign),
                            rotor_inertia=LEG_ROTOR, gear_ratio=LEG_GEAR))
        sole_xyz = (FOOT_ANKLE_BEHIND_CENTRE, 0.0, -ANKLE_HEIGHT)
        foot_size = (FOOT_LENGTH, FOOT_WIDTH, FOOT_HEIGHT)
        foot_centre = (sole_xyz[0], 0.0, -ANKLE_HEIGHT + FOOT_HEIGHT / 2)
        r = CONTACT_SPHERE_RADIUS
        corners = [("toe_left", +1, +1), ("toe_right", +1, -1),
                   ("heel_left", -1, +1), ("heel_right", -1, -1)]
        spheres = [Shape("sphere", (r,),
                         (sole_xyz[0] + sx * FOOT_LENGTH / 2, sy * FOOT_WIDTH / 2, sole_xyz[2] + r),
                         material="black", name=f"{prefix}sole_{corner}", friction=FOOT_FRICTION)
                   for corner, sx, sy in corners]
        links.append(Link(
            f"{prefix}foot",
            parts=[box_part(1.2, foot_size, foot_centre)],
            visuals=[Shape("box", foot_size, foot_centre, material="orange")]
            + [Shape("sphere", (r,), s.xyz, material="black") for s in spheres],
            collisions=spheres,
        ))
        joints.append(Joint(f"{prefix}ankle_roll", "revolute", f"{prefix}ankle_link",
                            f"{prefix}foot", (0.0, 0.0, 0.0), X,
                            *side_limits(LEG_LIMITS, "ankle_roll", sign),
                            rotor_inertia=LEG_ROTOR, gear_ratio=LEG_GEAR))
        links.append(Link(f"{prefix}sole"))  # massless frame
        joints.append(Joint(f"{prefix}sole_fixed", "fixed", f"{prefix}foot", f"{prefix}sole",
                            sole_xyz))

    # --- torso and head --------------------------------------------------------
    torso_size = (0.20, 0.32, 0.40)
    torso_centre = (0.0, 0.0, 0.22)
    links.append(Link(
        "torso",
        parts=[box_part(20.0, torso_size, torso_centre)],
        visuals=[Shape("box", torso_size, torso_centre, material="blue"),
                 Shape("cylinder", (0.05, 0.08), (0.0, 0.0, 0.03), material="dark_grey")],
        collisions=[Shape("box", torso_size, torso_centre, name="torso_box",
                          friction=OTHER_FRICTION)],
    ))
    joints.append(Joint("waist_yaw", "revolute", "pelvis", "torso", (0.0, 0.0, WAIST_Z), Z,
                        *WAIST_LIMITS, rotor_inertia=LEG_ROTOR, gear_ratio=LEG_GEAR))
    head_centre = (0.01, 0.0, HEAD_CENTRE_Z)
    links.append(Link(
        "head",
        parts=[sphere_part(3.7, HEAD_RADIUS, head_centre),
               cylinder_part(0.3, 0.04, 0.04, (0.0, 0.0, 0.02))],
        visuals=[Shape("sphere", (HEAD_RADIUS,), head_centre, material="skin"),
                 Shape("cylinder", (0.04, 0.04), (0.0, 0.0, 0.02), material="dark_grey"),
                 Shape("box", (0.02, 0.12, 0.03), (0.095, 0.0, HEAD_CENTRE_Z + 0.02),
                       material="black")],
        collisions=[Shape("sphere", (HEAD_RADIUS,), head_centre, name="head_sphere",
                          friction=OTHER_FRICTION)],
    ))
    joints.append(Joint("neck_fixed", "fixed", "torso", "head", (0.0, 0.0, NECK_Z)))

    for prefix, sign in (("l_", 1.0), ("r_", -1.0)):
        colour = "green" if sign > 0 else "red"
        # --- arm ---------------------------------------------------------------
        links.append(Link(
            f"{prefix}shoulder_link",
            parts=[sphere_part(0.5, 0.05, (0.0, 0.0, 0.0))],
            visuals=[Shape("sphere", (0.05,), material="dark_grey")],
        ))
        joints.append(Joint(f"{prefix}shoulder_pitch", "revolute", "torso",
                            f"{prefix}shoulder_link", (0.0, sign * SHOULDER_Y, SHOULDER_Z), Y,
                            *side_limits(ARM_LIMITS, "shoulder_pitch", sign),
                            rotor_inertia=ARM_ROTOR, gear_ratio=ARM_GEAR))
        upper_centre = (0.0, 0.0, -UPPER_ARM / 2)
        links.append(Link(
            f"{prefix}upper_arm",
            parts=[cylinder_part(1.5, 0.04, UPPER_ARM - 0.02, upper_centre)],
            visuals=[Shape("cylinder", (0.04, UPPER_ARM - 0.02), upper_centre, material=colour)],
        ))
        joints.append(Joint(f"{prefix}shoulder_roll", "revolute", f"{prefix}shoulder_link",
                            f"{prefix}upper_arm", (0.0, 0.0, 0.0), X,
                            *side_limits(ARM_LIMITS, "shoulder_roll", sign),
                            rotor_inertia=ARM_ROTOR, gear_ratio=ARM_GEAR))
        fore_centre = (0.0, 0.0, -FOREARM / 2)
        hand_centre = (0.0, 0.0, HAND_Z)
        links.append(Link(
            f"{prefix}forearm",
            parts=[cylinder_part(1.0, 0.035, FOREARM - 0.02, fore_centre),
                   sphere_part(0.4, HAND_RADIUS, hand_centre)],
            visuals=[Shape("cylinder", (0.035, FOREARM - 0.02), fore_centre, material="light_grey"),
                     Shape("sphere", (0.04,), (0.0, 0.0, 0.0), material="dark_grey"),
                     Shape("sphere", (HAND_RADIUS,), hand_centre, material="skin")],
            collisions=[Shape("sphere", (HAND_RADIUS,), hand_centre, name=f"{prefix}hand_sphere",
                              friction=OTHER_FRICTION)],
        ))
        joints.append(Joint(f"{prefix}elbow", "revolute", f"{prefix}upper_arm",
                            f"{prefix}forearm", (0.0, 0.0, -UPPER_ARM), Y,
                            *side_limits(ARM_LIMITS, "elbow", sign),
                            rotor_inertia=ARM_ROTOR, gear_ratio=ARM_GEAR))

    return links, joints


# ----------------------------------------------------------------------------
# URDF writer
# ----------------------------------------------------------------------------


def fmt(value: float) -> str:
    text = f"{value:.9g}"
    return "0" if text in ("-0", "0") else text


def vec(values) -> str:
    return " ".join(fmt(v) for v in values)


def geometry_xml(shape: Shape) -> str:
    if shape.kind == "box":
        return f'<box size="{vec(shape.dims)}"/>'
    if shape.kind == "cylinder":
        return f'<cylinder radius="{fmt(shape.dims[0])}" length="{fmt(shape.dims[1])}"/>'
    if shape.kind == "sphere":
        return f'<sphere radius="{fmt(shape.dims[0])}"/>'
    raise ValueError(shape.kind)


def link_xml(link: Link) -> list[str]:
    out = [f'  <link name="{link.name}">']
    if link.parts:
        mass, com, inertia = combine(link.parts)
        check_inertia(link.name, mass, inertia)
        out += [
            "    <inertial>",
            f'      <origin xyz="{vec(com)}" rpy="0 0 0"/>',
            f'      <mass value="{fmt(mass)}"/>',
            f'      <inertia ixx="{fmt(inertia[0, 0])}" ixy="{fmt(inertia[0, 1])}" '
            f'ixz="{fmt(inertia[0, 2])}" iyy="{fmt(inertia[1, 1])}" '
            f'iyz="{fmt(inertia[1, 2])}" izz="{fmt(inertia[2, 2])}"/>',
            "    </inertial>",
        ]
    for i, shape in enumerate(link.visuals):
        out += [
            f'    <visual name="{link.name}_visual_{i}">',
            f'      <origin xyz="{vec(shape.xyz)}" rpy="{vec(shape.rpy)}"/>',
            f"      <geometry>{geometry_xml(shape)}</geometry>",
            f'      <material name="{shape.material}"/>',
            "    </visual>",
        ]
    for i, shape in enumerate(link.collisions):
        name = shape.name or f"{link.name}_collision_{i}"
        out += [
            f'    <collision name="{name}">',
            f'      <origin xyz="{vec(shape.xyz)}" rpy="{vec(shape.rpy)}"/>',
            f"      <geometry>{geometry_xml(shape)}</geometry>",
        ]
        if shape.friction is not None:
            out += [
                "      <drake:proximity_properties>",
                f'        <drake:mu_dynamic value="{fmt(shape.friction)}"/>',
                f'        <drake:mu_static value="{fmt(shape.friction)}"/>',
                "      </drake:proximity_properties>",
            ]
        out.append("    </collision>")
    out.append("  </link>")
    return out


def joint_xml(joint: Joint) -> list[str]:
    out = [
        f'  <joint name="{joint.name}" type="{joint.kind}">',
        f'    <parent link="{joint.parent}"/>',
        f'    <child link="{joint.child}"/>',
        f'    <origin xyz="{vec(joint.xyz)}" rpy="0 0 0"/>',
    ]
    if joint.kind == "revolute":
        out += [
            f'    <axis xyz="{vec(joint.axis)}"/>',
            f'    <limit lower="{fmt(joint.lower)}" upper="{fmt(joint.upper)}" '
            f'effort="{fmt(joint.effort)}" velocity="{fmt(joint.velocity)}"/>',
            '    <dynamics damping="0" friction="0"/>',
        ]
    out.append("  </joint>")
    return out


def transmission_xml(joint: Joint) -> list[str]:
    return [
        f'  <transmission name="{joint.name}_transmission">',
        "    <type>transmission_interface/SimpleTransmission</type>",
        f'    <joint name="{joint.name}">',
        "      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>",
        "    </joint>",
        f'    <actuator name="{joint.name}_motor">',
        "      <mechanicalReduction>1</mechanicalReduction>",
        f'      <drake:rotor_inertia value="{fmt(joint.rotor_inertia)}"/>',
        f'      <drake:gear_ratio value="{fmt(joint.gear_ratio)}"/>',
        "    </actuator>",
        "  </transmission>",
    ]


def make_urdf() -> str:
    links, joints = build_model()
    names = [link.name for link in links]
    if len(set(names)) != len(names):
        raise ValueError("duplicate link names")
    out = [
        '<?xml version="1.0"?>',
        "<!-- Generated by models/humanoid/make_humanoid.py; do not edit by hand. -->",
        '<robot name="humanoid" xmlns:drake="http://drake.mit.edu">',
    ]
    for name, rgba in MATERIALS.items():
        out.append(f'  <material name="{name}"><color rgba="{vec(rgba)}"/></material>')
    for link in links:
        out += link_xml(link)
    for joint in joints:
        out += joint_xml(joint)
    for joint in joints:
        if joint.kind == "revolute":
            out += transmission_xml(joint)
    # Filter every robot self-collision; the foot spheres still touch the ground.
    out.append('  <drake:collision_filter_group name="humanoid_self">')
    for link in links:
        if link.collisions:
            out.append(f'    <drake:member link="{link.name}"/>')
    out.append('    <drake:ignored_collision_filter_group name="humanoid_self"/>')
    out.append("  </drake:collision_filter_group>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def summary() -> str:
    links, joints = build_model()
    total = sum(combine(link.parts)[0] for link in links if link.parts)
    height = (ANKLE_HEIGHT + SHANK + THIGH - HIP_Z + WAIST_Z + NECK_Z + HEAD_CENTRE_Z
              + HEAD_RADIUS)
    actuated = sum(j.kind == "revolute" for j in joints)
    return f"mass {total:.2f} kg, height {height:.3f} m, {actuated} actuated joints"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="only check that humanoid.urdf is up to date")
    parser.add_argument("--output", type=Path, default=URDF_PATH)
    args = parser.parse_args(argv)
    text = make_urdf()
    if args.check:
        current = args.output.read_text() if args.output.exists() else ""
        if current != text:
            print(f"{args.output} is out of date; run make_humanoid.py", file=sys.stderr)
            return 1
        print(f"{args.output} is up to date ({summary()})")
        return 0
    args.output.write_text(text)
    print(f"wrote {args.output} ({summary()})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
