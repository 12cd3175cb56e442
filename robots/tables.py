"""The published URDF parameters the robot models are written from (``robots/make_models.py``): inertials,
collision geoms, joint limits and the vendor's motor curves of the Go2 and the Aliengo. Every number is a fact
from Unitree's URDFs and motor data (docs/notes/sources.md)."""

from __future__ import annotations

import dataclasses


def fmt_number(v: float) -> str:
    """A number as MJCF text: 9 significant digits, no negative zero."""
    s = f"{v:.9g}"
    return "0" if s in ("-0", "0") else s


_f = fmt_number


@dataclasses.dataclass(frozen=True)
class Inertial:
    """A body's inertial in the URDF link frame: mass, centre of mass and full inertia tensor."""

    mass: float
    pos: tuple[float, float, float]
    ixx: float
    iyy: float
    izz: float
    ixy: float
    ixz: float
    iyz: float

    def mirrored(self, rule: str) -> Inertial:
        """Apply a URDF mirror rule: '-y' right legs, '-x' rear legs, '-x-y' both, '=' identity."""
        x, y, z = self.pos
        ixy, ixz, iyz = self.ixy, self.ixz, self.iyz
        if "x" in rule:
            x, ixy, ixz = -x, -ixy, -ixz
        if "y" in rule:
            y, ixy, iyz = -y, -ixy, -iyz
        return dataclasses.replace(self, pos=(x, y, z), ixy=ixy, ixz=ixz, iyz=iyz)

    def xml(self) -> str:
        p = " ".join(_f(v) for v in self.pos)
        fi = " ".join(_f(v) for v in (self.ixx, self.iyy, self.izz, self.ixy, self.ixz, self.iyz))
        return f'<inertial pos="{p}" mass="{_f(self.mass)}" fullinertia="{fi}"/>'


@dataclasses.dataclass(frozen=True)
class Geom:
    """A collision primitive in a body frame (MuJoCo sizes: half-extents, radius + half-length)."""

    type: str
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] | None = None
    name: str | None = None
    cls: str = "collision"

    def mirrored_y(self) -> Geom:
        x, y, z = self.pos
        return dataclasses.replace(self, pos=(x, -y, z))

    def xml(self) -> str:
        attrs = [f'class="{self.cls}"']
        if self.name:
            attrs.append(f'name="{self.name}"')
        attrs.append(f'type="{self.type}" size="{" ".join(_f(v) for v in self.size)}"')
        if any(self.pos):
            attrs.append(f'pos="{" ".join(_f(v) for v in self.pos)}"')
        if self.quat is not None:
            attrs.append(f'quat="{" ".join(_f(v) for v in self.quat)}"')
        return f"<geom {' '.join(attrs)}/>"


ROLL90 = (0.7071068, 0.7071068, 0.0, 0.0)  # cylinder axis along y (hip motor)
PITCH90 = (0.7071068, 0.0, 0.7071068, 0.0)  # box long axis along z (thigh/shank)


@dataclasses.dataclass(frozen=True)
class MotorCurve:
    """A vendor torque-speed curve: peak torque ``y1`` [N m] (torque and speed the same way) up to the knee speed
    ``x1`` [rad/s], then linear to zero at the no-load speed ``x2``; ``y2`` is the vendor's braking peak (torque
    against the motion), kept for the record: MuJoCo's symmetric force range caps braking at ``y1``."""

    x1: float
    x2: float
    y1: float
    y2: float

    def geared(self, ratio: float) -> MotorCurve:
        """The curve behind a further reduction ``ratio``: torques x ratio, speeds / ratio."""
        return MotorCurve(self.x1 / ratio, self.x2 / ratio, self.y1 * ratio, self.y2 * ratio)

    @property
    def stall(self) -> float:
        """Stall-torque intercept of the line through (x1, y1) and (x2, 0)."""
        return self.y1 * self.x2 / (self.x2 - self.x1)


GO2_M8010 = MotorCurve(x1=13.5, x2=30.0, y1=20.2, y2=23.4)
"""Unitree's model of the Go2's GO-M8010-6 joint motors (docs/notes/sources.md, "Motor curve")."""


@dataclasses.dataclass(frozen=True)
class RobotTables:
    """Everything the generator needs for one robot, FL leg given, the others mirrored."""

    name: str
    base: Inertial
    base_geoms: tuple[Geom, ...]
    imu_pos: tuple[float, float, float]
    hip_pos: tuple[float, float, float]
    thigh_pos: tuple[float, float, float]
    calf_pos: tuple[float, float, float]
    foot_pos: tuple[float, float, float]
    hip: Inertial
    thigh: Inertial
    calf: Inertial
    foot: Inertial
    hip_mirror: dict[str, str]
    thigh_mirror: dict[str, str]
    calf_mirror: dict[str, str]
    hip_geom: Geom
    thigh_geom: Geom
    calf_geoms: dict[str, tuple[Geom, ...]]
    foot_radius: float
    foot_geom_offset: tuple[float, float, float]
    hip_range: tuple[float, float]
    front_thigh_range: tuple[float, float]
    rear_thigh_range: tuple[float, float]
    calf_range: tuple[float, float]
    effort: tuple[float, float, float]
    """Stall (peak) torque [N m] of hip, thigh, calf: the URDF joint effort limits."""
    velocity: tuple[float, float, float]
    """No-load speed [rad/s] of hip, thigh, calf: the URDF joint velocity limits."""
    armature: tuple[float, float, float]
    """Reflected rotor inertia [kg m^2] of hip, thigh, calf (rotor inertia x reduction^2), 0 where unpublished."""
    curve: tuple[MotorCurve, MotorCurve, MotorCurve] | None = None
    """The vendor's torque-speed curve of hip, thigh, calf (the ``unitree`` motor model; None: not published)."""


GO2 = RobotTables(
    name="go2",
    # base link merged with the two 1 g head links (release used by the paper's authors)
    base=Inertial(6.923, (0.0211894, 0.0, -0.00537167),
                  0.0245024, 0.0982429, 0.107163, 0.00012166, 0.0014957, -3.12e-5),
    base_geoms=(
        Geom("box", (0.1881, 0.04675, 0.057), name="trunk"),
        Geom("cylinder", (0.05, 0.045), (0.285, 0.0, 0.01), name="head_upper"),
        Geom("sphere", (0.047,), (0.293, 0.0, -0.06), name="head_lower"),
    ),
    imu_pos=(-0.02557, 0.0, 0.04232),
    hip_pos=(0.1934, 0.0465, 0.0),
    thigh_pos=(0.0, 0.0955, 0.0),
    calf_pos=(0.0, 0.0, -0.213),
    foot_pos=(0.0, 0.0, -0.213),
    hip=Inertial(0.678, (-0.0054, 0.00194, -0.000105), 0.00048, 0.000884, 0.000596, -3.01e-06, 1.11e-06, -1.42e-06),
    thigh=Inertial(1.152, (-0.00374, -0.0223, -0.0327), 0.00584, 0.0058, 0.00103, 8.72e-05, -0.000289, 0.000808),
    calf=Inertial(0.154, (0.00548, -0.000975, -0.115), 0.00108, 0.0011, 3.29e-05, 3.4e-07, 1.72e-05, 8.28e-06),
    foot=Inertial(0.04, (0.0, 0.0, 0.0), 9.6e-06, 9.6e-06, 9.6e-06, 0.0, 0.0, 0.0),
    hip_mirror={"FL": "=", "FR": "-y", "RL": "-x", "RR": "-x-y"},
    thigh_mirror={"FL": "=", "FR": "-y", "RL": "=", "RR": "-y"},
    calf_mirror={"FL": "=", "FR": "-y", "RL": "=", "RR": "-y"},
    hip_geom=Geom("cylinder", (0.046, 0.02), (0.0, 0.08, 0.0), ROLL90),
    thigh_geom=Geom("box", (0.1065, 0.01225, 0.017), (0.0, 0.0, -0.1065), PITCH90),
    calf_geoms={
        "FL": (
            Geom("cylinder", (0.012, 0.06), (0.008, 0.0, -0.06), (0.9944926, 0.0, -0.1048072, 0.0)),
            Geom("cylinder", (0.011, 0.0325), (0.02, 0.0, -0.148), (0.9996875, 0.0, 0.0249974, 0.0)),
            Geom("cylinder", (0.0155, 0.015), (0.00801333, 0.0, -0.18745), (0.9650925, 0.0, 0.2619093, 0.0)),
        ),
        "other": (
            Geom("cylinder", (0.013, 0.06), (0.01, 0.0, -0.06), (0.9950042, 0.0, -0.09983342, 0.0)),
            Geom("cylinder", (0.011, 0.0325), (0.02, 0.0, -0.148), (0.9996875, 0.0, 0.0249974, 0.0)),
            Geom("cylinder", (0.0155, 0.015), (0.00801333, 0.0, -0.18745), (0.9650925, 0.0, 0.2619093, 0.0)),
        ),
    },
    foot_radius=0.022,
    foot_geom_offset=(-0.002, 0.0, 0.0),
    hip_range=(-1.0472, 1.0472),
    front_thigh_range=(-1.5708, 3.4907),
    rear_thigh_range=(-0.5236, 4.5379),
    calf_range=(-2.7227, -0.83776),
    effort=(23.7, 23.7, 45.43),
    velocity=(30.1, 30.1, 15.70),
    # rotor spin inertia 1.11842e-4 kg m^2 (the rotor links of Unitree's current Go2 URDF) through the GO-M8010-6
    # reduction 6.33; the knee has a further 45.43 / 23.7 = 1.917 linkage (its effort and speed limits' ratio)
    armature=(
        1.11842e-4 * 6.33**2,
        1.11842e-4 * 6.33**2,
        1.11842e-4 * (6.33 * 45.43 / 23.7) ** 2,
    ),
    # the vendor curve is given at the motor; the knee's 45.43 / 23.7 linkage scales it for the calf
    curve=(GO2_M8010, GO2_M8010, GO2_M8010.geared(45.43 / 23.7)),
)

ALIENGO = RobotTables(
    name="aliengo",
    # trunk merged with the 1 g imu link (authors' aliengo_old.urdf)
    base=Inertial(9.042, (0.00846406, 0.00404455, -0.000762916),
                  0.0333602, 0.161173, 0.174705, -0.000451662, 0.000487609, 4.83591e-5),
    base_geoms=(Geom("box", (0.3235, 0.075, 0.056), name="trunk"),),
    imu_pos=(0.0, 0.0, 0.0),
    hip_pos=(0.2399, 0.051, 0.0),
    thigh_pos=(0.0, 0.083, 0.0),
    calf_pos=(0.0, 0.0, -0.25),
    foot_pos=(0.0, 0.0, -0.25),
    hip=Inertial(1.993, (-0.022191, 0.015144, -1.5e-05),
                 0.002903894, 0.004907517, 0.005586944, -7.185e-05, -1.262e-06, -1.75e-06),
    thigh=Inertial(0.639, (-0.005607, -0.003877, -0.048199),
                   0.005666803, 0.005847229, 0.000369811, 3.597e-06, 0.000491446, 1.0086e-05),
    calf=Inertial(0.207, (0.002781, 6.3e-05, -0.142518),
                  0.006341369, 0.006355157, 3.9188e-05, -3e-09, -8.7951e-05, -1.336e-06),
    foot=Inertial(0.06, (0.0, 0.0, 0.0), 1.6854e-05, 1.6854e-05, 1.6854e-05, 0.0, 0.0, 0.0),
    hip_mirror={"FL": "=", "FR": "-y", "RL": "-x", "RR": "-x-y"},
    thigh_mirror={"FL": "=", "FR": "-y", "RL": "=", "RR": "-y"},
    calf_mirror={"FL": "=", "FR": "=", "RL": "=", "RR": "="},
    hip_geom=Geom("cylinder", (0.046, 0.0209), (0.0, 0.083, 0.0), ROLL90),
    thigh_geom=Geom("box", (0.125, 0.0187, 0.0215), (0.0, 0.0, -0.125), PITCH90),
    calf_geoms={"other": (Geom("box", (0.125, 0.0104, 0.008), (0.0, 0.0, -0.125), PITCH90),)},
    foot_radius=0.0265,
    foot_geom_offset=(0.0, 0.0, 0.0),
    hip_range=(-1.221730476, 1.221730476),
    front_thigh_range=(-1.047197551, 4.188790205),
    rear_thigh_range=(-1.047197551, 4.188790205),
    calf_range=(-2.775073511, -0.6457718232),
    effort=(35.278, 35.278, 44.4),
    velocity=(20.0, 20.0, 16.0),  # aliengo_old.urdf (the current URDF: calf 15.89)
    armature=(0.0, 0.0, 0.0),  # rotor inertias are published, the reduction ratio is not
)


__all__ = ["ALIENGO", "GO2", "Geom", "Inertial", "MotorCurve", "RobotTables", "fmt_number"]
