"""What the rest of omninet needs to know about a robot, in one place.

The joint order FL, FR, RL, RR x (hip, thigh, calf) is the order of qpos[7:], of qvel[6:], of the
actuators, of actions and of every 12-vector in observations, rewards and exports. The MJCF files are
written in that order (``robots/make_models.py``); ``omninet_gym.sim`` checks it when it loads a model.

Numbers that are physical facts of the model (masses, joint ranges, torque limits) live in the MJCF and
are read from the compiled model; this spec only holds what the controller layer chooses on top of it (gains,
poses, the motor models) and deployment facts. How a robot is trained is its recipe
(``omninet_gym.tasks.<task>.config.<robot>``).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

LEGS: tuple[str, ...] = ("FL", "FR", "RL", "RR")
"""Leg order: front-left, front-right, rear-left, rear-right."""

JOINT_PARTS: tuple[str, ...] = ("hip", "thigh", "calf")
"""Joint order inside a leg."""

JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{part}_joint" for leg in LEGS for part in JOINT_PARTS)
"""MJCF joint names in policy order (12)."""

FOOT_NAMES: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEGS)
"""Foot body / site / geom names in leg order."""

MOTORS: tuple[str, ...] = ("unitree", "dcmotor", "ideal")
"""Motor models omninet knows (``robots/make_models.py`` writes one MJCF per robot and model it has, see
``RobotSpec.motors``; ``omninet_gym.sim.motors``):

* ``unitree``: the vendor's torque-speed curve (Unitree's actuator model): the full peak torque Y1 up to the knee
  speed X1, then linear to zero at the no-load speed X2 (MuJoCo's ``<dcmotor>`` whose voltage line passes through
  (X1, Y1) and (X2, 0), its torque capped at Y1; rotor armature);
* ``dcmotor``: the pure motor line tau_stall (1 - |w| / w_0) from the URDF effort at rest to zero at the URDF
  velocity limit (MuJoCo's ``<dcmotor>``, rotor armature);
* ``ideal``: the full URDF effort at any joint speed (a position servo clipped at the torque limit)."""


def check_motor(motor: str) -> str:
    """``motor`` if it names a motor model, else a ValueError listing the valid ones."""
    if motor not in MOTORS:
        raise ValueError(f"unknown motor {motor!r}; valid motors: {list(MOTORS)}")
    return motor


def robot_file(robot: str, motor: str, default_motor: str) -> str:
    """File name of a robot's MJCF under a motor model: ``go2.xml`` (its default motor), ``go2_ideal.xml``."""
    return f"{robot}.xml" if check_motor(motor) == default_motor else f"{robot}_{motor}.xml"


def scene_file(terrain: str, motor: str, default_motor: str) -> str:
    """File name of a scene: ``scene_flat.xml`` (the robot's default motor), ``scene_rough_ideal.xml``, ..."""
    if terrain not in ("flat", "rough"):
        raise ValueError(f"unknown terrain {terrain!r}; valid: 'flat', 'rough'")
    return f"scene_{terrain}.xml" if check_motor(motor) == default_motor else f"scene_{terrain}_{motor}.xml"


SDK_ORDER: tuple[int, ...] = (3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8)
"""Unitree SDK motor index order (FR, FL, RR, RL): ``sdk[i] = policy[SDK_ORDER[i]]`` and vice versa."""


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """A quadruped as the env and the learner see it."""

    name: str
    """Registry name, e.g. ``"go2"``."""
    default_joint_pos: tuple[float, ...]
    """Nominal pose q^ (12, policy order), the zero of the action space (paper Sec. II-B-2)."""
    kp: float
    """Joint stiffness [N m/rad] of the position actuators (paper III-A-2: 40)."""
    kd: float
    """Joint damping [N m s/rad] of the position actuators (paper III-A-2: 1.2)."""
    spawn_height: float
    """Base height [m] at which episodes start (the authors' init_state z)."""
    nominal_height: float
    """Base height [m] standing at q^; the apex tracker's value on the ground and the height-scan offset."""
    foot_radius: float
    """Foot sphere radius [m]."""
    body_length: float
    """Overall body length [m] used to normalise jump length (paper Table III)."""
    total_mass: float
    """Total mass [kg] of the published model, checked by the tests."""
    aerial_feet: tuple[tuple[float, float, float], tuple[float, float, float]]
    """Body-frame (left-front, left-rear) foot positions [m] of the paper's aerial (tucked) pose target; right
    legs mirror y. The IK of ``omninet_gym.mdp.kinematics`` turns them into joint targets."""
    pre_landing_feet: tuple[tuple[float, float, float], tuple[float, float, float]]
    """Body-frame (left-front, left-rear) foot positions [m] of the pre-landing (extended stance) pose target."""
    ik_hip_angle: float
    """Hip angle [rad] (left +, right -) the pose targets use instead of the IK's own (the authors' choice)."""
    stand_joint_pos: tuple[float, ...] | None = None
    """Joint angles (12, policy order) of the straight-legged stand the jump policy holds on a stand command: where
    ``DomainRandCfg.stand_pose_start_fraction`` starts episodes (None: that option is refused)."""
    motors: tuple[str, ...] = ("dcmotor", "ideal")
    """Motor models this robot has an MJCF for (``MOTORS``): ``unitree`` only where the vendor publishes a curve."""
    default_motor: str = "dcmotor"
    """The motor model an env uses when none is named (``EnvCfg.motor = None``)."""

    def __post_init__(self) -> None:
        for m in self.motors:
            check_motor(m)
        if self.default_motor not in self.motors:
            raise ValueError(f"RobotSpec {self.name}: default_motor {self.default_motor!r} not in motors {self.motors}")

    def motor(self, motor: str | None = None) -> str:
        """``motor`` checked against this robot's models (None: its default), else a ValueError naming the valid
        ones."""
        if motor is None:
            return self.default_motor
        check_motor(motor)
        if motor not in self.motors:
            raise ValueError(f"robot {self.name!r} has no {motor!r} motor model; valid motors: {list(self.motors)}")
        return motor

    @property
    def model_dir(self) -> Path:
        return Path(__file__).resolve().parent / self.name

    def scene_path(self, terrain: str = "flat", motor: str | None = None) -> Path:
        """MJCF scene with the robot (``motor`` model, None: its default) on ``flat`` or ``rough`` ground."""
        return self.model_dir / scene_file(terrain, self.motor(motor), self.default_motor)

    def robot_path_for(self, motor: str | None = None) -> Path:
        """The robot MJCF (no floor) under ``motor`` (None: the default)."""
        return self.model_dir / robot_file(self.name, self.motor(motor), self.default_motor)

    @property
    def robot_path(self) -> Path:
        """The robot MJCF with the default motors (bodies and joints are the same in every motor variant)."""
        return self.robot_path_for(None)


def leg_pose(front: tuple[float, float, float], rear: tuple[float, float, float]) -> tuple[float, ...]:
    """12-vector from left-leg (hip, thigh, calf) values; right legs mirror the hip angle."""
    out: list[float] = []
    for leg in LEGS:
        hip, thigh, calf = front if leg[0] == "F" else rear
        out += [hip if leg[1] == "L" else -hip, thigh, calf]
    return tuple(out)
