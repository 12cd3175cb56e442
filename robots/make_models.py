"""Write the Go2 and Aliengo MJCF files of this folder from the published URDF parameters.

Run ``python robots/make_models.py`` after changing a number below; the XML files it writes are committed,
so users never run this. Every number is a fact from Unitree's URDFs as tabulated in the project's
reference notes (Go2: the 15.019 kg release the paper's authors loaded; Aliengo: their ``aliengo_old``
variant, 20.638 kg). The legs are written from the front-left leg by the URDF's mirror rules, so the four
legs can never drift apart.

Modelling choices (see ``docs/notes/design.md``):
* primitive collision geoms only; robot geoms ``contype=1 conaffinity=0`` against a floor with
  ``conaffinity=1``: robot-floor pairs collide, robot-robot pairs never do (no self-collision);
* the foot is its own welded body (no joint) below the calf, so a contact sensor on the calf body sees the
  shank and never the foot;
* up to three motor models, one robot file each (``RobotSpec.motors``; the robot's ``default_motor`` is
  ``<robot>.xml``, the others ``<robot>_<motor>.xml``; docs/notes/design.md): ``unitree``: MuJoCo's ``<dcmotor>``, PD in
  torque space, the vendor's torque-speed curve (flat at the peak torque Y1 to the knee speed X1, linear to zero at
  X2: a voltage line through (X1, Y1) and (X2, 0), force range capped at Y1), rotor armature; ``dcmotor``: the same
  actuator as the pure line from the URDF effort at rest to zero at the URDF velocity limit; ``ideal``:
  ``position`` actuators clipped at the URDF effort at any speed. All act inside every physics substep;
* joint and actuator order FL, FR, RL, RR x (hip, thigh, calf), the order the policy uses.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from omninet_robots import ALIENGO as ALIENGO_SPEC
from omninet_robots import GO2 as GO2_SPEC
from omninet_robots import RobotSpec
from omninet_robots.spec import MOTORS, robot_file, scene_file

HERE = Path(__file__).resolve().parent
LEGS = ("FL", "FR", "RL", "RR")  # = omninet_robots.spec.LEGS (this script must not depend on its own order)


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


def _f(v: float) -> str:
    s = f"{v:.9g}"
    return "0" if s in ("-0", "0") else s


GO2 = RobotTables(
    name="go2",
    # base link merged with the two 1 g head links (release used by the paper's authors)
    base=Inertial(6.923, (0.0211894, 0.0, -0.00537167), 0.0245024, 0.0982429, 0.107163, 0.00012166, 0.0014957, -3.12e-5),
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
    base=Inertial(9.042, (0.00846406, 0.00404455, -0.000762916), 0.0333602, 0.161173, 0.174705, -0.000451662, 0.000487609, 4.83591e-5),
    base_geoms=(Geom("box", (0.3235, 0.075, 0.056), name="trunk"),),
    imu_pos=(0.0, 0.0, 0.0),
    hip_pos=(0.2399, 0.051, 0.0),
    thigh_pos=(0.0, 0.083, 0.0),
    calf_pos=(0.0, 0.0, -0.25),
    foot_pos=(0.0, 0.0, -0.25),
    hip=Inertial(1.993, (-0.022191, 0.015144, -1.5e-05), 0.002903894, 0.004907517, 0.005586944, -7.185e-05, -1.262e-06, -1.75e-06),
    thigh=Inertial(0.639, (-0.005607, -0.003877, -0.048199), 0.005666803, 0.005847229, 0.000369811, 3.597e-06, 0.000491446, 1.0086e-05),
    calf=Inertial(0.207, (0.002781, 6.3e-05, -0.142518), 0.006341369, 0.006355157, 3.9188e-05, -3e-09, -8.7951e-05, -1.336e-06),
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


def _mirror_pos(p: tuple[float, float, float], leg: str) -> tuple[float, float, float]:
    x, y, z = p
    return (-x if leg[0] == "R" else x, -y if leg[1] == "R" else y, z)


MOTOR_VOLTAGE = 24.0
"""Supply voltage [V] of the ``<dcmotor>`` actuators; any value gives the same line (constant and resistance follow from it)."""


def actuator_xml(t: RobotTables, spec: RobotSpec, motor: str, leg: str, j: int) -> str:
    """One joint's actuator: ``unitree`` (vendor curve), ``dcmotor`` (motor line) or ``ideal`` (position servo
    clipped at the effort)."""
    part = ("hip", "thigh", "calf")[j]
    rng = {"hip": t.hip_range, "thigh": t.front_thigh_range if leg[0] == "F" else t.rear_thigh_range,
           "calf": t.calf_range}[part]
    e, w0 = t.effort[j], t.velocity[j]
    head = f'name="{leg}_{part}" joint="{leg}_{part}_joint" ctrlrange="{_f(rng[0])} {_f(rng[1])}"'
    if motor == "ideal":
        return f'<position class="{t.name}" {head} forcerange="{_f(-e)} {_f(e)}"/>'
    if motor in ("dcmotor", "unitree"):
        stall, cap = e, e
        if motor == "unitree":
            if t.curve is None:
                raise ValueError(f"{t.name} has no published torque-speed curve: no 'unitree' motor model")
            c = t.curve[j]
            stall, cap, w0 = c.stall, c.y1, c.x2
        v = MOTOR_VOLTAGE
        return (f'<dcmotor {head} input="pos" nominal="{_f(v)} {_f(stall)} {_f(w0)}" '
                f'controller="{_f(spec.kp)} 0 {_f(spec.kd)} 0 0 {_f(v)}" saturation="{_f(cap)} 0 0"/>')
    raise ValueError(f"unknown motor {motor!r}; valid: {list(MOTORS)}")


def robot_xml(t: RobotTables, spec: RobotSpec, motor: str) -> str:
    """The robot MJCF (no floor): one free base, four 3-DoF legs, sensors and the ``motor`` model's actuators."""
    if motor not in MOTORS:
        raise ValueError(f"unknown motor {motor!r}; valid: {list(MOTORS)}")
    ind = "  "
    # reflected rotor inertia belongs to the motor model: the ideal servo keeps today's armature-free joints
    arm = [f' armature="{_f(a)}"' if motor != "ideal" and a > 0 else "" for a in t.armature]
    out: list[str] = []
    w = out.append
    w(f'<mujoco model="{t.name}">')
    w(f"{ind}<!-- Generated by robots/make_models.py from Unitree's published URDF parameters. Do not edit. -->")
    w(f"{ind}<!-- Motor model: {motor} -->")
    w(f'{ind}<compiler angle="radian" autolimits="true" inertiafromgeom="false"/>')
    w(f"{ind}<default>")
    w(f'{ind*2}<default class="{t.name}">')
    w(f'{ind*3}<joint type="hinge" damping="0" armature="0" frictionloss="0"/>')
    w(f'{ind*3}<position kp="{_f(spec.kp)}" kv="{_f(spec.kd)}"/>')
    w(f'{ind*3}<default class="collision">')
    w(f'{ind*4}<geom contype="1" conaffinity="0" condim="3" priority="1" friction="1 0.005 0.0001" group="3" rgba="0.75 0.75 0.78 1"/>')
    w(f'{ind*4}<default class="foot">')
    w(f'{ind*5}<geom solref="0.01 1" solimp="0.9 0.95 0.001" rgba="0.15 0.15 0.15 1"/>')
    w(f"{ind*4}</default>")
    w(f"{ind*3}</default>")
    w(f"{ind*2}</default>")
    w(f"{ind}</default>")
    w(f"{ind}<worldbody>")
    w(f'{ind*2}<body name="base" pos="0 0 {_f(spec.spawn_height)}" childclass="{t.name}">')
    w(f'{ind*3}<freejoint name="root"/>')
    w(f"{ind*3}{t.base.xml()}")
    for g in t.base_geoms:
        w(f"{ind*3}{g.xml()}")
    w(f'{ind*3}<site name="imu" pos="{" ".join(_f(v) for v in t.imu_pos)}" size="0.01"/>')
    for leg in LEGS:
        front = leg[0] == "F"
        thigh_range = t.front_thigh_range if front else t.rear_thigh_range
        w(f'{ind*3}<body name="{leg}_hip" pos="{" ".join(_f(v) for v in _mirror_pos(t.hip_pos, leg))}">')
        w(f'{ind*4}<joint name="{leg}_hip_joint" axis="1 0 0" range="{_f(t.hip_range[0])} {_f(t.hip_range[1])}"{arm[0]}/>')
        w(f"{ind*4}{t.hip.mirrored(t.hip_mirror[leg]).xml()}")
        hg = t.hip_geom if leg[1] == "L" else t.hip_geom.mirrored_y()
        w(f"{ind*4}{dataclasses.replace(hg, name=f'{leg}_hip').xml()}")
        w(f'{ind*4}<body name="{leg}_thigh" pos="{" ".join(_f(v) for v in _mirror_pos(t.thigh_pos, "F" + leg[1]))}">')
        w(f'{ind*5}<joint name="{leg}_thigh_joint" axis="0 1 0" range="{_f(thigh_range[0])} {_f(thigh_range[1])}"{arm[1]}/>')
        w(f"{ind*5}{t.thigh.mirrored(t.thigh_mirror[leg]).xml()}")
        w(f"{ind*5}{dataclasses.replace(t.thigh_geom, name=f'{leg}_thigh').xml()}")
        w(f'{ind*5}<body name="{leg}_calf" pos="{" ".join(_f(v) for v in t.calf_pos)}">')
        w(f'{ind*6}<joint name="{leg}_calf_joint" axis="0 1 0" range="{_f(t.calf_range[0])} {_f(t.calf_range[1])}"{arm[2]}/>')
        w(f"{ind*6}{t.calf.mirrored(t.calf_mirror[leg]).xml()}")
        for i, g in enumerate(t.calf_geoms.get(leg, t.calf_geoms["other"])):
            w(f"{ind*6}{dataclasses.replace(g, name=f'{leg}_calf{i}').xml()}")
        w(f'{ind*6}<body name="{leg}_foot" pos="{" ".join(_f(v) for v in t.foot_pos)}">')
        w(f"{ind*7}{t.foot.xml()}")
        foot = Geom("sphere", (t.foot_radius,), t.foot_geom_offset, name=f"{leg}_foot", cls="foot")
        w(f"{ind*7}{foot.xml()}")
        w(f'{ind*7}<site name="{leg}_foot" size="{_f(t.foot_radius)}"/>')
        w(f"{ind*6}</body>")
        w(f"{ind*5}</body>")
        w(f"{ind*4}</body>")
        w(f"{ind*3}</body>")
    w(f"{ind*2}</body>")
    w(f"{ind}</worldbody>")
    w(f"{ind}<actuator>")
    for leg in LEGS:
        for j in range(3):
            w(f"{ind*2}{actuator_xml(t, spec, motor, leg, j)}")
    w(f"{ind}</actuator>")
    w(f"{ind}<keyframe>")
    qj = list(spec.default_joint_pos)
    qpos = [0.0, 0.0, spec.spawn_height, 1.0, 0.0, 0.0, 0.0, *qj]
    w(f'{ind*2}<key name="home" qpos="{" ".join(_f(v) for v in qpos)}" ctrl="{" ".join(_f(v) for v in qj)}"/>')
    w(f"{ind}</keyframe>")
    w("</mujoco>")
    return "\n".join(out) + "\n"


def sensors_xml() -> str:
    """Contact sensors against the terrain geom, which every scene names "floor" (so they live in the scenes
    and the robot file compiles alone). Each gives (number of contacts, net force xyz) of that body pair."""
    lines = ["  <sensor>"]
    for leg in LEGS:
        lines.append(f'    <contact name="{leg}_foot_contact" body1="{leg}_foot" geom2="floor" data="found force" reduce="netforce"/>')
    lines.append('    <contact name="trunk_contact" body1="base" geom2="floor" data="found force" reduce="netforce"/>')
    for part in ("hip", "thigh", "calf"):
        for leg in LEGS:
            lines.append(
                f'    <contact name="{leg}_{part}_contact" body1="{leg}_{part}" geom2="floor" data="found force" reduce="netforce"/>'
            )
    lines.append("  </sensor>")
    return "\n".join(lines) + "\n"


OPTION = (
    '<option timestep="0.005" integrator="implicitfast" cone="pyramidal" impratio="100" '
    'solver="Newton" iterations="100" ls_iterations="50" tolerance="1e-8"/>'
)


def height_pole() -> str:
    """A visual-only pole 1 m beside the spawn, bands every 0.1 m (red at 0.3, 0.5, 0.7 m), never colliding."""
    lines = ['    <geom name="height_pole" type="cylinder" size="0.008 0.4" pos="0 1 0.4" contype="0" conaffinity="0" '
             'group="1" rgba="0.9 0.9 0.9 1"/>']
    for i in range(1, 8):
        z = 0.1 * i
        rgba = "0.85 0.15 0.15 1" if i in (3, 5, 7) else "0.2 0.2 0.2 1"
        lines.append(f'    <geom name="height_mark_{i}" type="cylinder" size="0.02 0.003" pos="0 1 {_f(z)}" '
                     f'contype="0" conaffinity="0" group="1" rgba="{rgba}"/>')
    return "\n".join(lines) + "\n"


def scene_xml(t: RobotTables, spec: RobotSpec, rough: bool, motor: str) -> str:
    """A scene: the robot, the options, light and the terrain geom "floor" (plane or height field)."""
    grid = ('    <texture name="grid" type="2d" builtin="checker" rgb1="0.5 0.55 0.6" rgb2="0.44 0.48 0.53" width="200" '
            'height="200" mark="edge" markrgb="0.85 0.85 0.85"/>\n'
            '    <material name="grid" texture="grid" texrepeat="4 4" texuniform="true"/>\n')
    if rough:
        asset = (
            "  <asset>\n"
            "    <!-- 24 m x 24 m at 0.1 m resolution; heights are written by omninet_gym.sim.terrain at load time -->\n"
            '    <hfield name="terrain" nrow="241" ncol="241" size="12 12 0.2 0.1"/>\n'
            f"{grid}"
            "  </asset>\n"
        )
        floor = '<geom name="floor" type="hfield" hfield="terrain" contype="1" conaffinity="1" condim="3" friction="1 0.005 0.0001" material="grid"/>'
    else:
        asset = f"  <asset>\n{grid}  </asset>\n"
        floor = '<geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="1" condim="3" friction="1 0.005 0.0001" material="grid"/>'
    kind = "rough height-field" if rough else "flat"
    return (
        f'<mujoco model="{t.name}_{"rough" if rough else "flat"}">\n'
        f"  <!-- {t.name} ({motor} motors) on {kind} ground. Generated by robots/make_models.py. -->\n"
        f'  <include file="{robot_file(t.name, motor, spec.default_motor)}"/>\n'
        f"  {OPTION}\n"
        '  <visual><global offwidth="1280" offheight="720"/></visual>\n'
        f"{asset}"
        "  <worldbody>\n"
        '    <light pos="0 0 4" dir="0 0 -1" directional="true"/>\n'
        f"    {floor}\n"
        f"{height_pole()}"
        "  </worldbody>\n"
        f"{sensors_xml()}"
        "</mujoco>\n"
    )


def main() -> None:
    for t, spec in ((GO2, GO2_SPEC), (ALIENGO, ALIENGO_SPEC)):
        d = HERE / t.name
        d.mkdir(exist_ok=True)
        for motor in spec.motors:
            (d / robot_file(t.name, motor, spec.default_motor)).write_text(robot_xml(t, spec, motor))
            for terrain in ("flat", "rough"):
                (d / scene_file(terrain, motor, spec.default_motor)).write_text(
                    scene_xml(t, spec, rough=terrain == "rough", motor=motor))
        print(f"wrote {d}")


if __name__ == "__main__":
    main()
