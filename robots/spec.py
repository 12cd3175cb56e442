"""What the rest of omninet needs to know about a robot, in one place.

The joint order FL, FR, RL, RR x (hip, thigh, calf) is the order of qpos[7:], of qvel[6:], of the
actuators, of actions and of every 12-vector in observations, rewards and exports. The MJCF files are
written in that order (``robots/make_models.py``); ``omninet_gym.sim`` checks it when it loads a model.

Numbers that are physical facts of the model (masses, joint ranges, torque limits) live in the MJCF and
are read from the compiled model; this spec only holds what the controller layer chooses on top of it, and the
robot's training schedule.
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
``RobotSpec.motors``; ``omninet_gym.motors``):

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
class OmniSchedule:
    """Learning iterations at which the ``omni`` training chain (``python train.py --task jump --preset omni``,
    docs/training.md) changes stage on a robot. The chain's structure is the same on every robot; only these
    iterations differ (on the Aliengo the Go2's stage 2 lost the forward and turning jumps, docs/training.md)."""

    tracking: int = 1000
    """Stage 2: the tracking weights of ``flight_authors_track`` (x3 / x1.5)."""
    progress: int = 1500
    """Stage 3: + the progress terms and the quiet stand of ``flight_authors_progress``."""
    low_entropy: int | None = 1500
    """The entropy bonus drops from 0.01 to 0.0025 (None: never, also on a fine-tune past the chain's end)."""
    quiet_stand: int | None = 2500
    """Stage 4: the quiet-stand weight x4 (``stand_quiet`` -4.0; None: never)."""
    stepping_stand: int | None = 2900
    """Stage 5: the quiet-stand weight lowered to -2.0 (at -4.0 heavy robots on slippery ground slid and fell
    standing: with their feet held down they could not step to catch themselves; None: never)."""
    stand_starts: int | None = None
    """Stage 6 (option; Go2: 3950, from rest only): 75 % of the episodes begin with a stand of 0.4-2 s and then a
    jump command (``omninet_gym.tasks.STAND_START_PROBABILITY``), the jump from a standing start that every
    evaluation trial and every user's robot begins with (docs/training.md, "First jumps from a stand")."""
    stand_starts_end: int | None = None
    """Stage 7 (option, off on every robot): stand starts off again."""
    fall_penalty: int | None = None
    """Stage 8 (option; Go2: 3600-3799): a termination penalty (the ``fall`` reward at
    ``omninet_gym.tasks.FALL_PENALTY``) from this iteration on."""
    fall_penalty_end: int | None = None
    """Stage 8 ends (option): the ``fall`` reward back to weight 0 from this iteration on (the penalty made the
    stand bob; docs/training.md, "Starts at rest in the stand")."""
    tuck: int | None = None
    """Stage 9 (option; Go2: 3150): the per-jump tuck bonus (the ``flight_tuck`` reward at
    ``omninet_gym.tasks.TUCK_WEIGHT``) from this iteration on."""
    stand_poses: int | None = None
    """Stage 10 (option; Go2: 3400): from this iteration on, ``omninet_gym.tasks.STAND_POSE_FRACTION`` of
    the resets start at rest in the robot's stand (``DomainRandCfg.stand_pose_start_fraction``)."""
    stand_starts_at_rest: bool = False
    """Option (Go2: on): stage 6 draws its stand starts only among stage 10's starts at rest in the
    stand (``CommandsCfg.stand_starts_at_rest_only``), so a stand command after a spawn keeps meaning a stand."""
    estimator_refit: int | None = None
    """Option (off on every robot): from this iteration on only the height estimator learns, the policy frozen
    (``AlgorithmCfg.estimator_refit_from``)."""
    estimator_refit_end: int | None = None
    """The refit ends: PPO again from this iteration on (``AlgorithmCfg.estimator_refit_to``)."""
    total: int = 3150
    """Iterations of the whole chain (``--resume`` without ``--max-iterations`` runs what is left)."""

    def __post_init__(self) -> None:
        later = [v for v in (self.low_entropy, self.quiet_stand, self.stepping_stand, self.stand_starts,
                             self.stand_starts_end, self.fall_penalty, self.fall_penalty_end, self.tuck, self.stand_poses,
                             self.estimator_refit, self.estimator_refit_end) if v is not None]
        for name in ("stand_starts", "fall_penalty", "estimator_refit"):  # an option's end needs its start before it
            start, end = getattr(self, name), getattr(self, f"{name}_end")
            if end is not None and (start is None or end <= start):
                raise ValueError(f"OmniSchedule: {name}_end needs {name} before it, got {self}")
        if self.stand_starts_at_rest and (self.stand_starts is None or self.stand_poses is None):
            raise ValueError(f"OmniSchedule: stand_starts_at_rest needs stand_starts and stand_poses, got {self}")
        stands = [v for v in (self.progress, self.quiet_stand, self.stepping_stand) if v is not None]
        if not 0 <= self.tracking <= self.progress < self.total or any(v < 0 for v in later) \
                or stands != sorted(stands):
            raise ValueError("OmniSchedule: need 0 <= tracking <= progress <= quiet_stand <= stepping_stand (where "
                             f"set), progress < total and the later stages >= 0 or None, got {self}")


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
    legs mirror y. The IK of ``omninet_gym.kinematics`` turns them into joint targets."""
    pre_landing_feet: tuple[tuple[float, float, float], tuple[float, float, float]]
    """Body-frame (left-front, left-rear) foot positions [m] of the pre-landing (extended stance) pose target."""
    ik_hip_angle: float
    """Hip angle [rad] (left +, right -) the pose targets use instead of the IK's own (the authors' choice)."""
    stand_joint_pos: tuple[float, ...] | None = None
    """Joint angles (12, policy order) of the straight-legged stand the jump policy holds on a stand command: where
    ``DomainRandCfg.stand_pose_start_fraction`` starts episodes (None: that option is refused)."""
    omni_schedule: OmniSchedule = OmniSchedule()
    """Stage iterations of the ``omni`` training chain on this robot."""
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
        """``motor`` checked against this robot's models (None: its default), else a ValueError naming the valid ones."""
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
