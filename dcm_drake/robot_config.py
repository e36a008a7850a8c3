"""Robot description for the controllers: every name of a link, frame or joint lives here.

The walking controller never names a link or joint of a particular robot: it reads
them from a :class:`RobotConfig`, loaded from a YAML file such as
``models/humanoid/humanoid.yaml`` with :func:`load_robot_config`. The YAML keys are
exactly the dataclass fields below (all required; unknown keys are errors)::

    model: humanoid.urdf          # URDF/SDFormat file, relative to the YAML file's folder
    floating_base: pelvis         # body of the floating joint
    pelvis_body: pelvis
    torso_body: torso
    left_foot:
      body: l_foot                # body that carries the sole
      sole_frame: l_sole          # frame at the centre of the sole's bottom surface,
                                  # z up (out of the ground), x forward
      contact_points:             # [x, y, z] in the sole frame, z = 0 (sole plane)
        - [0.11, 0.05, 0.0]
        - ...
      length: 0.22                # sole size along x [m]
      width: 0.10                 # sole size along y [m]
      leg_joints: [l_hip_yaw, ...]  # joints from the pelvis down to this foot
    right_foot: {...}
    posture_joints: [...]         # joints regulated to a nominal posture, in order
    nominal_posture: {joint: angle [rad], ...}  # exactly one angle per posture joint
    knee_joints: {left: l_knee, right: r_knee}
    mu: 1.0                       # foot-ground Coulomb friction the controller assumes

Validation raises :class:`~dcm_drake.errors.InvalidInputError` whose ``field`` reads
``"<file>: <dotted.key>"``. Names are only checked against the model by
:func:`dcm_drake.robot_model.check_robot_config`.
"""

# No "from __future__ import annotations": yaml_load_typed needs real (non-string) type hints.

import math
from dataclasses import dataclass, field
from pathlib import Path

from dcm_drake.errors import InvalidInputError
from dcm_drake.yaml_schema import check_schema

#: Upper bound accepted for ``mu`` (the configured friction is a coefficient, not a margin).
MU_MAX = 2.0


@dataclass
class FootConfig:
    """One foot: the body, its sole frame, and the sole's contact points and size."""

    body: str = ""
    sole_frame: str = ""
    contact_points: list[list[float]] = field(default_factory=list)
    length: float = 0.0
    width: float = 0.0
    leg_joints: list[str] = field(default_factory=list)


@dataclass
class KneeJoints:
    """Knee joint names (used e.g. for knee-singularity handling and toe-off)."""

    left: str = ""
    right: str = ""


@dataclass
class RobotConfig:
    """Everything the controllers need to know about the robot, by name.

    After :func:`load_robot_config`, ``model`` is an absolute path.
    """

    model: str = ""
    floating_base: str = ""
    pelvis_body: str = ""
    torso_body: str = ""
    left_foot: FootConfig = field(default_factory=FootConfig)
    right_foot: FootConfig = field(default_factory=FootConfig)
    posture_joints: list[str] = field(default_factory=list)
    nominal_posture: dict[str, float] = field(default_factory=dict)
    knee_joints: KneeJoints = field(default_factory=KneeJoints)
    mu: float = 1.0

    def foot(self, side: str) -> FootConfig:
        """``"left"`` or ``"right"`` foot."""
        if side == "left":
            return self.left_foot
        if side == "right":
            return self.right_foot
        raise InvalidInputError("side", "must be 'left' or 'right'", side)

    def nominal_angles(self) -> list[float]:
        """Nominal posture angles in ``posture_joints`` order."""
        return [self.nominal_posture[name] for name in self.posture_joints]


#: The humanoid shipped with the project.
DEFAULT_CONFIG_PATH = Path(__file__).resolve().parent / "models" / "humanoid" / "humanoid.yaml"
"""The humanoid's config (``dcm_drake/models`` is the repository's ``models/``, shipped in wheels)."""


def load_robot_config(path: str | Path = DEFAULT_CONFIG_PATH) -> RobotConfig:
    """Load and validate a robot configuration YAML file.

    Raises :class:`InvalidInputError` (``field`` = ``"<file>: <key>"``) for a missing
    file, YAML syntax errors, unknown or missing keys, wrong types, non-finite or
    out-of-range numbers, inconsistent joint lists, and a model file that does
    not exist. ``model`` is resolved relative to the YAML file's folder.
    """
    from pydrake.common.yaml import yaml_load, yaml_load_typed

    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise InvalidInputError(where, "robot config file not found", str(path))
    try:
        raw = yaml_load(filename=str(path))
    except Exception as error:  # yaml syntax error
        raise InvalidInputError(where, f"cannot parse YAML: {error}") from error
    check_schema(RobotConfig, raw, where, require_all=True)
    try:
        config = yaml_load_typed(schema=RobotConfig, filename=str(path),
                                 allow_yaml_with_no_schema=False,
                                 allow_schema_with_no_yaml=False)
    except Exception as error:  # the schema check above should have caught it
        raise InvalidInputError(where, f"does not match the RobotConfig schema: {error}") from error
    model = Path(config.model)
    if not model.is_absolute():
        model = (path.resolve().parent / model).resolve()
    if not model.is_file():
        raise InvalidInputError(f"{where}: model", f"model file not found ({model})", config.model)
    config.model = str(model)
    validate_robot_config(config, where)
    return config


def validate_robot_config(config: RobotConfig, where: str = "RobotConfig") -> None:
    """Numeric and consistency checks that do not need the model (see module doc)."""

    def key(name: str) -> str:
        return f"{where}: {name}"

    for name in ("model", "floating_base", "pelvis_body", "torso_body"):
        if not getattr(config, name):
            raise InvalidInputError(key(name), "must be a non-empty name", getattr(config, name))
    for side in ("left", "right"):
        _validate_foot(config.foot(side), key(f"{side}_foot"))
    joints = config.posture_joints
    if not joints:
        raise InvalidInputError(key("posture_joints"), "must list at least one joint", joints)
    if len(set(joints)) != len(joints):
        raise InvalidInputError(key("posture_joints"), "must not repeat a joint", joints)
    missing = [j for j in joints if j not in config.nominal_posture]
    if missing:
        raise InvalidInputError(key("nominal_posture"),
                                f"needs an angle for every posture joint; missing {missing}")
    extra = [j for j in config.nominal_posture if j not in joints]
    if extra:
        raise InvalidInputError(key("nominal_posture"),
                                f"names joints that are not in posture_joints: {extra}")
    for joint, angle in config.nominal_posture.items():
        if not math.isfinite(angle):
            raise InvalidInputError(key(f"nominal_posture.{joint}"), "must be finite", angle)
    for side in ("left", "right"):
        if not getattr(config.knee_joints, side):
            raise InvalidInputError(key(f"knee_joints.{side}"), "must be a non-empty name")
    if not (math.isfinite(config.mu) and 0.0 < config.mu <= MU_MAX):
        raise InvalidInputError(key("mu"), f"must lie in (0, {MU_MAX:g}]", config.mu)


def _validate_foot(foot: FootConfig, where: str) -> None:
    for name in ("body", "sole_frame"):
        if not getattr(foot, name):
            raise InvalidInputError(f"{where}.{name}", "must be a non-empty name", getattr(foot, name))
    for name in ("length", "width"):
        value = getattr(foot, name)
        if not (math.isfinite(value) and value > 0.0):
            raise InvalidInputError(f"{where}.{name}", "must be finite and > 0", value)
    points = foot.contact_points
    if len(points) < 3:
        raise InvalidInputError(f"{where}.contact_points", "needs at least 3 points", points)
    tolerance = 1e-9
    for i, point in enumerate(points):
        field_name = f"{where}.contact_points[{i}]"
        if len(point) != 3:
            raise InvalidInputError(field_name, "must be [x, y, z]", point)
        if not all(math.isfinite(c) for c in point):
            raise InvalidInputError(field_name, "must be finite", point)
        x, y, z = point
        if abs(z) > tolerance:
            raise InvalidInputError(field_name, "must lie in the sole plane (z = 0)", point)
        if abs(x) > foot.length / 2 + tolerance or abs(y) > foot.width / 2 + tolerance:
            raise InvalidInputError(field_name, "must lie within the sole (|x| <= length/2, "
                                    "|y| <= width/2)", point)
    if not foot.leg_joints:
        raise InvalidInputError(f"{where}.leg_joints", "must list the leg's joints", foot.leg_joints)
    if len(set(foot.leg_joints)) != len(foot.leg_joints):
        raise InvalidInputError(f"{where}.leg_joints", "must not repeat a joint", foot.leg_joints)
