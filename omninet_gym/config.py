"""Typed configuration tree of the batched env (one dataclass per concern, numbers cite their source).

The task presets that fill these in (the paper's jump task, the trot task, per robot) are in
``omninet_gym.tasks.presets``. Every field has a short docstring; units are SI.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import torch


@dataclass
class SimCfg:
    """Physics settings (applied to the compiled MuJoCo model before the batch is built)."""

    dt: float = 0.005
    """Physics timestep [s] (authors' sim dt)."""
    decimation: int = 4
    """Physics substeps per policy step: 4 x 5 ms = 50 Hz policy (docs/notes/sources.md §S1, §S11 #14)."""
    cone: str = "pyramidal"
    """Friction cone: ``pyramidal`` is 2x faster than ``elliptic`` while hopping and as stable
    (docs/notes/design.md)."""
    impratio: float = 100.0
    """Frictional-to-normal impedance ratio; high values suppress slip at landing."""
    iterations: int = 100
    """Newton iteration cap. Keep it > 10: lower caps diverge or gain energy while hopping (docs/notes/design.md)."""
    ls_iterations: int = 50
    """Line-search iteration cap."""
    tolerance: float = 1e-8
    """Solver tolerance; Newton exits after 2.5-4 iterations at this value."""
    nthread: int = 0
    """Physics threads; 0 = all CPUs this process may use (``os.sched_getaffinity``)."""
    warp_nconmax: int = 24
    """``backend="warp"`` only: contacts per world in the shared contact pool (worlds may exceed it while the pool
    holds); raise it when the backend warns that the pool overflowed."""


@dataclass
class TerrainCfg:
    """Ground the robots stand on."""

    type: str = "flat"
    """``flat`` (a plane, the paper's training terrain) or ``rough`` (a height field for landing tests)."""
    roughness: float = 0.04
    """Peak-to-peak height [m] of the rough terrain's random bumps."""
    bump_scale: float = 0.4
    """Horizontal length scale [m] of the bumps."""
    flat_radius: float = 0.0
    """Radius [m] of a level patch around the origin (0: none, jumps take off and land on the bumps)."""
    flat_blend: float = 0.1
    """Width [m] over which the level patch blends into the bumps."""
    seed: int = 0
    """Seed of the terrain generator (the same terrain in every env)."""
    spawn_spread: float = 3.0
    """On rough ground, episodes start at x, y drawn U(+-value) [m] around the origin, so that envs (and evaluation
    trials) take off and land on different bumps; flat ground ignores it."""


@dataclass
class CommandsCfg:
    """Command sampling: v_x, v_y, yaw rate and jump height (docs/notes/sources.md §S3, §S11 #7)."""

    resampling_time_s: float = 10.0
    """Commands are redrawn every this many seconds of an episode, and at every reset."""
    lin_vel_x: tuple[float, float] = (-0.2, 1.0)
    """Forward velocity range [m/s]."""
    lin_vel_y: tuple[float, float] = (-0.5, 0.5)
    """Lateral velocity range [m/s]."""
    yaw_rate: tuple[float, float] = (-0.8, 0.8)
    """Yaw-rate range [rad/s]; sampled here (the authors' training never sampled it)."""
    min_speed: float = 0.2
    """Planar velocity commands with a norm at or below this are set to zero (in-place jumps)."""
    zero_yaw_probability: float = 0.0
    """Probability that the yaw-rate command is zero (straight jumps)."""
    zero_velocity_probability: float = 0.0
    """Probability that the planar velocity command is zero (in-place or pure turning jumps)."""
    height: tuple[float, float] = (0.45, 0.70)
    """Jump-height range [m] (base height at the apex) for jump commands."""
    height_levels: tuple[float, ...] | None = None
    """If set, jump heights are drawn from these values instead of the range (the authors used 0.50, 0.68)."""
    stand_probability: float = 0.25
    """Probability of a "stand/trot" command (height = ``stand_height``; jump terms are off)."""
    stand_height: float = 0.32
    """Height command [m] meaning "do not jump" (authors' class 0.32)."""
    jump_min_height: float = 0.38
    """Height commands below this are stand/trot commands (authors' mask)."""
    stand_start_probability: float = 0.0
    """Share of episodes that begin with a stand command held for a ``stand_start_s`` draw and then switch to a
    jump command: jumps from a standing start, as a user's robot begins (the jump recipe's ``stand_starts`` stage)."""
    stand_start_s: tuple[float, float] = (0.4, 2.0)
    """Range [s] of the stand before the first jump command of a stand start."""
    stand_start_height: tuple[float, float] | None = None
    """Jump-height range [m] of the jump command that ends a stand start (None: ``height`` / ``height_levels``): the
    first jump from rest on a low command is the one a policy learns to stand through, and under the full range it
    is a few percent of the stand starts."""
    stand_start_in_place: float = 0.0
    """Share of the jump commands that end a stand start set in place (no velocity, no yaw rate): from rest a policy
    stands through a low in-place command (0.45 m) while it jumps on the same height with a little velocity or
    yaw, and under ``zero_velocity_probability`` x ``zero_yaw_probability`` few stand starts end in place."""
    stand_starts_at_rest_only: bool = False
    """Draw stand starts only among the episodes that begin at rest in the stand (the stand-pose starts of
    ``DomainRandCfg.stand_pose_start_fraction``), so that a stand command after a spawn still always means a stand."""
    clip_out_of_range: bool = True
    """``set_commands`` clips values outside the ranges (one warning) instead of raising."""


@dataclass
class CurriculumCfg:
    """Ramps over training time (policy steps per env, ``env.common_step_counter``) that make omnidirectional jumps
    emerge; both are off by default and set by a recipe stage (``omninet_gym.recipe``). A resumed run continues them
    where its checkpoint stopped."""

    command_scale_start: float = 1.0
    """Drawn v_x, v_y and yaw-rate commands are multiplied by a scale that starts here and grows linearly to 1."""
    command_ramp_steps: int = 0
    """Policy steps per env over which the command scale reaches 1 (0: always 1)."""
    command_ramp_origin: int = 0
    """Policy step per env at which the command ramp begins (a recipe stage's start)."""
    takeoff_assist: float = 0.0
    """Fraction of jump lift-offs at which the base's planar velocity and yaw rate are set to the commanded ones,
    so landings with every commanded momentum are experienced before the policy can produce it (take-off assist)."""
    takeoff_assist_steps: int = 0
    """Policy steps per env over which the assisted fraction falls linearly to 0 (the policy must end without it)."""
    takeoff_assist_origin: int = 0
    """Policy step per env at which the take-off assist begins (a recipe stage's start)."""


@dataclass
class ActionsCfg:
    """Joint-position actions: q* = q^ + scale * a, clipped to the joint limits (paper II-B-2)."""

    scale: float = 0.25
    """Action scale [rad] (authors' value)."""
    clip: float = 100.0
    """Raw actions are clipped to +-clip before scaling (authors' value: effectively unclipped)."""
    clip_to_joint_limits: bool = True
    """Clip targets to the joint ranges (the PD torque is then bounded by kp * (limit - q))."""


@dataclass
class ObservationsCfg:
    """Observation groups and their scales (docs/notes/sources.md §S2)."""

    ang_vel_scale: float = 0.25
    """Scale of the body angular velocity."""
    lin_vel_cmd_scale: float = 2.0
    """Scale of the (v_x, v_y) command."""
    yaw_rate_cmd_scale: float = 0.25
    """Scale of the yaw-rate command."""
    height_cmd_scale: float = 2.0
    """Scale of the height command."""
    joint_vel_scale: float = 0.05
    """Scale of the joint velocities."""
    history_length: int = 20
    """Frames H in the estimator's history (paper: 20 -> 920 inputs)."""
    estimator_xy: str = "spawn"
    """Frame of the estimator target's base (x, y): ``spawn`` = world displacement from the episode's spawn point
    (docs/notes/sources.md §S11 #9); ``window`` = displacement over the history window, in the current heading frame
    (what a 20-frame history can actually reveal; spawn-relative x, y grow with every step walked)."""
    scan_size: tuple[int, int] = (17, 11)
    """Height-scan points along body x and y (187 points, paper: 1.6 m x 1.0 m)."""
    scan_spacing: float = 0.1
    """Height-scan point spacing [m]."""
    scan_clip: float = 1.0
    """Scan values are clip(z_base - offset - h, -clip, clip) * scale (authors' encoding)."""
    scan_scale: float = 5.0
    """Scale of the height-scan values."""
    clip: float = 100.0
    """All observations are clipped to +-clip (authors' value)."""


@dataclass
class JumpCfg:
    """Jump bookkeeping: contacts, phases, apex and the success rule (paper eq. 5)."""

    contact_force: float = 1.0
    """A foot is in contact when its vertical contact force exceeds this [N]."""
    success_tolerance: float = 0.04
    """A jump succeeds when |apex - h_cmd| < tolerance at touch-down (paper: +-0.04 m)."""
    takeoff_velocity: float = 0.3
    """On the ground, an upward base speed above this [m/s] is the take-off phase."""
    landing_window_s: float = 0.2
    """The landing phase lasts this long after touch-down (paper II-C: ~0.2 s)."""


@dataclass
class TerminationsCfg:
    """When an episode ends early (paper III-A; docs/notes/sources.md §S6, §S11 #18)."""

    contact_bodies: tuple[str, ...] = ("trunk", "hip", "thigh", "calf")
    """Body groups whose ground contact terminates (paper: trunk, thigh, calf, hip)."""
    contact_force: float = 1.0
    """Contact force [N] above which a body counts as touching."""
    max_roll: float = 2.4
    """|roll| above this [rad] terminates (authors' value)."""
    episode_length_s: float = 20.0
    """Time-out [s]; reported as truncation."""


@dataclass
class DomainRandCfg:
    """Domain randomisation (paper Table II, plus the authors' extras of docs/notes/sources.md §S6)."""

    payload: bool = True
    """Add a payload to the base mass at start-up."""
    payload_range: tuple[float, float] = (-5.0, 5.0)
    """Payload [kg] (Table II)."""
    friction: bool = True
    """Randomise the robot's geom friction (robot geoms have priority, so theirs is used)."""
    friction_range: tuple[float, float] = (0.2, 1.25)
    """Friction coefficient (Table II)."""
    com_shift: bool = True
    """Shift the base centre of mass in x, y."""
    com_shift_range: tuple[float, float] = (-0.05, 0.05)
    """CoM shift [m] (Table II)."""
    motor_strength: bool = True
    """Scale each motor's torque per env and joint (PD gains, and for ``unitree`` / ``dcmotor`` the whole torque-speed
    curve)."""
    motor_strength_range: tuple[float, float] = (0.9, 1.1)
    """Motor strength factor (Table II)."""
    actuation_delay: bool = True
    """Delay new joint targets by a per-episode number of physics substeps."""
    actuation_delay_range_s: tuple[float, float] = (0.0, 0.004)
    """Delay range [s] (Table II: 0-4 ms), rounded to whole substeps of ``SimCfg.dt``."""
    joint_friction: bool = False
    """Joint dry friction (authors' extra)."""
    joint_friction_range: tuple[float, float] = (0.0, 0.04)
    """Joint friction loss [N m] (authors' extra)."""
    push: bool = False
    """Push robots by setting their planar base velocity (authors' extra)."""
    push_interval_s: float = 15.0
    """Seconds between pushes (authors' extra)."""
    push_velocity: float = 1.0
    """Push velocity range +-[m/s] (authors' extra)."""
    init_joint_scale: tuple[float, float] = (0.5, 1.5)
    """Initial joints = q^ x U(range) elementwise, clipped to limits (authors' init); (1, 1) disables."""
    init_base_velocity: float = 0.5
    """Initial base linear and angular velocity U(+-value) (authors' init); 0 disables."""
    init_xy_range: float = 0.0
    """Initial base x, y offset U(+-value) [m] (envs do not share a world, so 0 by default)."""
    init_yaw_range: float = 0.0
    """Initial yaw U(+-value) [rad] (authors: 0)."""
    landing_start_fraction: float = 0.0
    """Share of resets that start as the landing of a jump (0 disables): the base raised by U(``landing_raise``),
    falling at U(``landing_fall_speed``) with U(+-``landing_planar_speed``) planar velocity and
    U(+-``landing_yaw_rate``) yaw rate. The trot partner trains on them: it takes over from the jump policy's
    landings (paper III-D)."""
    landing_raise: tuple[float, float] = (0.02, 0.12)
    """Extra spawn height [m] of a landing start."""
    landing_fall_speed: tuple[float, float] = (0.5, 2.5)
    """Downward base speed [m/s] of a landing start (a 0.66 m jump lands at about 2.5 m/s)."""
    landing_planar_speed: float = 1.0
    """Planar base velocity U(+-value) [m/s] per axis of a landing start."""
    landing_yaw_rate: float = 2.0
    """Yaw rate U(+-value) [rad/s] of a landing start."""
    stand_pose_start_fraction: float = 0.0
    """Share of resets that start at rest in the robot's straight-legged stand (``RobotSpec.stand_joint_pos``, each
    joint x U(``stand_pose_scale``), no initial velocity, the previous action the one holding that pose; 0
    disables): the state a stand command leaves the robot in, from which every first jump of a user's robot starts.
    Unlike a stand command held before the first jump command, the command stays what the episode drew."""
    stand_pose_scale: tuple[float, float] = (0.95, 1.05)
    """Joint noise of a stand-pose start (elementwise factor on ``RobotSpec.stand_joint_pos``)."""


@dataclass
class RewardTerm:
    """One reward term: ``weight * func(env, **params)`` per env, multiplied by the policy dt."""

    func: Callable[..., torch.Tensor]
    """Free function of the env returning a (num_envs,) tensor."""
    weight: float
    """Weight; 0 disables the term."""
    params: dict[str, Any] = field(default_factory=dict)
    """Extra keyword arguments for ``func``."""


def term(func: Callable[..., torch.Tensor], weight: float, **params: Any) -> Any:
    """Dataclass field holding a ``RewardTerm`` default (keeps ``RewardsCfg`` classes one line per term)."""
    return field(default_factory=lambda: RewardTerm(func, weight, dict(params)))


def reward_terms(rewards: Any) -> dict[str, RewardTerm]:
    """The ``RewardTerm`` fields of a rewards config, by name, in declaration order."""
    out: dict[str, RewardTerm] = {}
    for f in dataclasses.fields(rewards):
        value = getattr(rewards, f.name)
        if isinstance(value, RewardTerm):
            out[f.name] = value
    return out


@dataclass
class EnvCfg:
    """Everything that defines one task on one robot."""

    task: str
    """``jump`` or ``trot``."""
    robot: str
    """Robot name from ``omninet_robots.ROBOTS``."""
    rewards: Any
    """A rewards dataclass whose fields are ``RewardTerm`` (``omninet_gym.tasks.presets``)."""
    sim: SimCfg = field(default_factory=SimCfg)
    terrain: TerrainCfg = field(default_factory=TerrainCfg)
    commands: CommandsCfg = field(default_factory=CommandsCfg)
    actions: ActionsCfg = field(default_factory=ActionsCfg)
    observations: ObservationsCfg = field(default_factory=ObservationsCfg)
    jump: JumpCfg = field(default_factory=JumpCfg)
    terminations: TerminationsCfg = field(default_factory=TerminationsCfg)
    randomization: DomainRandCfg = field(default_factory=DomainRandCfg)
    curriculum: CurriculumCfg = field(default_factory=CurriculumCfg)
    reward_weights: dict[str, float] = field(default_factory=dict)
    """Weights on top of ``rewards`` by term name (a recipe stage's): a term ``rewards`` lacks is added with its
    ``omninet_gym.mdp.rewards`` function's default parameters."""
    pose_targets: Any = None
    """``omninet_gym.mdp.kinematics.IKTargetsCfg`` of the three joint-angle terms; None: the robot's defaults."""
    motor: str | None = None
    """Motor model (``omninet_robots.MOTORS``; None: the robot's ``default_motor``, ``unitree`` on the Go2):
    ``unitree`` = the vendor's torque-speed curve (full torque to a knee speed, then linear to zero); ``dcmotor`` =
    torque falls linearly with joint speed from the URDF effort to zero at the URDF velocity limit; ``ideal`` = full
    peak torque at any speed. ``omninet_gym.sim.motors``."""
    backend: str = "cpu"
    """Simulation backend: ``cpu`` (MuJoCo batch on native threads) or ``warp`` (MuJoCo Warp)."""
