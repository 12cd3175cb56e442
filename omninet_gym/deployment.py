"""The deployment contract: everything a robot-side runtime needs to build a policy's inputs and use its outputs.

``deployment_info`` is written next to every export (``policy.json``) and checked when a policy is loaded. It is
built from the env config and the compiled model alone, so the real env and the test doubles produce it the same
way. A runtime rebuilds o_t from it as ``clip(concat((x_i - offset_i) * scale_i), -clip, clip)`` over the
layout entries, keeps the last ``history_length`` frames oldest first (filled with the first frame at a reset),
and sends joint targets ``q* = default_joint_pos + action_scale * clip(a, -action_clip, action_clip)``, clipped
to ``joint_limits``, to PD motors with ``kp``/``kd`` whose torque is bounded by the ``motor`` entry.
"""

from __future__ import annotations

from typing import Any

from omninet_robots import FOOT_NAMES, JOINT_NAMES, get_robot

from omninet_gym.config import EnvCfg
from omninet_gym.mdp.commands import COMMAND_NAMES
from omninet_gym.mdp.observations import ESTIMATE_LAYOUT, POLICY_DIM, POLICY_LAYOUT, layout_slices
from omninet_gym.sim.motors import MotorLimits

FORMAT = 2
"""Version of this layout (2: motor model, offsets, clips and the history fill are stated)."""

OFFSETS: dict[str, str] = {"joint_pos_rel": "default_joint_pos"}
"""Layout entries from which a named vector of this contract is subtracted before scaling."""

SOURCES: dict[str, str] = {
    "base_ang_vel": "IMU angular velocity, body frame [rad/s]",
    "projected_gravity": "gravity unit vector in the body frame",
    "lin_vel_cmd": "commanded v_x, v_y [m/s] (heading frame)",
    "yaw_rate_cmd": "commanded yaw rate [rad/s]",
    "height_cmd": "commanded apex base height [m] (stand: below jump_min_height)",
    "joint_pos_rel": "joint angles [rad], policy joint order",
    "joint_vel": "joint velocities [rad/s], policy joint order",
    "last_action": "the policy's previous action, clipped to +-action_clip (before the scale)",
}
"""What each o_t entry is measured from."""


def deployment_info(cfg: EnvCfg, joint_limits: list[list[float]], motor: MotorLimits,
                    command_ranges: list[list[float]]) -> dict[str, Any]:
    """The contract of ``cfg`` on its robot: ``joint_limits`` (12, 2) and ``motor`` from the compiled model,
    ``command_ranges`` (4, 2) what the command sampler can draw."""
    robot = get_robot(cfg.robot)
    o = cfg.observations
    slices = layout_slices(POLICY_LAYOUT)
    layout = []
    for name, _size, scale in POLICY_LAYOUT:
        start, stop = slices[name]
        entry: dict[str, Any] = {"name": name, "start": start, "stop": stop,
                                 "scale": getattr(o, scale) if scale else 1.0, "source": SOURCES[name]}
        if name in OFFSETS:
            entry["offset"] = OFFSETS[name]
        layout.append(entry)
    est = [{"name": n, "start": a, "stop": b} for n, (a, b) in layout_slices(ESTIMATE_LAYOUT).items()]
    return {
        "format": FORMAT,
        "robot": robot.name,
        "task": cfg.task,
        "joint_names": list(JOINT_NAMES),
        "foot_names": list(FOOT_NAMES),
        "default_joint_pos": list(robot.default_joint_pos),
        "kp": robot.kp,
        "kd": robot.kd,
        "motor": motor.to_dict(),
        "action_scale": cfg.actions.scale,
        "action_clip": cfg.actions.clip,
        "joint_target": "q* = default_joint_pos + action_scale * clip(action, -action_clip, action_clip), "
                        + ("clipped to joint_limits" if cfg.actions.clip_to_joint_limits else "not clipped"),
        "joint_limits": [list(map(float, r)) for r in joint_limits],
        "control_dt": cfg.sim.dt * cfg.sim.decimation,
        "sim_dt": cfg.sim.dt,
        "policy_obs_layout": layout,
        "policy_obs_dim": POLICY_DIM,
        "policy_obs_clip": o.clip,
        "history_length": o.history_length,
        "history_order": "oldest first, current frame last",
        "history_reset": "at an episode start (and when a command is set before the first step) every frame of the "
                         "window is the first frame",
        "estimate_layout": est,
        "estimate_xy_frame": o.estimator_xy,
        "command_names": list(COMMAND_NAMES),
        "command_ranges": [list(map(float, r)) for r in command_ranges],
        "jump_min_height": cfg.commands.jump_min_height,
        "stand_height": cfg.commands.stand_height,
    }


__all__ = ["FORMAT", "deployment_info"]
