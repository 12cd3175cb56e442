"""The robot's state as the MDP reads it, derived once per policy step from the simulator's outputs."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import torch

from omninet_gym.sim import SimState
from omninet_gym.sim.terrain import TerrainHeights
from omninet_gym.utils.rotations import quat_rotate_inverse, roll_pitch_from_quat, yaw_from_quat


@dataclass
class RobotState:
    """Per-env quantities (float32, (N, ...)); frames are named in each field."""

    base_pos: torch.Tensor
    """(N, 3) base-link origin, world."""
    base_quat: torch.Tensor
    """(N, 4) base orientation (w, x, y, z)."""
    base_lin_vel_w: torch.Tensor
    """(N, 3) base linear velocity, world."""
    base_lin_vel_b: torch.Tensor
    """(N, 3) base linear velocity, body frame."""
    base_ang_vel_b: torch.Tensor
    """(N, 3) base angular velocity, body frame."""
    projected_gravity: torch.Tensor
    """(N, 3) unit gravity direction in the body frame (0, 0, -1 when level)."""
    yaw: torch.Tensor
    """(N,) heading."""
    roll: torch.Tensor
    """(N,)"""
    pitch: torch.Tensor
    """(N,)"""
    base_height: torch.Tensor
    """(N,) base height above the ground under it."""
    joint_pos: torch.Tensor
    """(N, 12) joint angles, policy order."""
    joint_vel: torch.Tensor
    """(N, 12) joint velocities."""
    joint_torque: torch.Tensor
    """(N, 12) actuator torques (last substep)."""
    foot_pos_w: torch.Tensor
    """(N, 4, 3) foot points, world."""
    foot_pos_b: torch.Tensor
    """(N, 4, 3) foot points relative to the base, body frame."""
    foot_height: torch.Tensor
    """(N, 4) foot-point height above the ground under it."""
    foot_force: torch.Tensor
    """(N, 4, 3) ground contact force on each foot, world."""
    body_contact_force: torch.Tensor
    """(N, 13) contact-force norm of trunk, 4 hips, 4 thighs, 4 calves."""

    @staticmethod
    def from_sim(s: SimState, terrain: TerrainHeights) -> RobotState:
        """Derive everything from one simulator read."""
        pos, quat = s.qpos[:, :3], s.qpos[:, 3:7]
        quat = quat / quat.norm(dim=-1, keepdim=True).clamp_min(1e-9)
        lin_w = s.qvel[:, :3]
        n = pos.shape[0]
        gravity = torch.tensor([0.0, 0.0, -1.0], device=pos.device).expand(n, 3)
        roll, pitch = roll_pitch_from_quat(quat)
        foot_rel_w = s.foot_pos - pos[:, None, :]
        foot_pos_b = quat_rotate_inverse(quat[:, None, :].expand(n, 4, 4), foot_rel_w)
        ground_base = terrain(pos[:, :2])
        ground_feet = terrain(s.foot_pos[..., :2])
        return RobotState(
            base_pos=pos,
            base_quat=quat,
            base_lin_vel_w=lin_w,
            base_lin_vel_b=quat_rotate_inverse(quat, lin_w),
            base_ang_vel_b=s.qvel[:, 3:6],
            projected_gravity=quat_rotate_inverse(quat, gravity),
            yaw=yaw_from_quat(quat),
            roll=roll,
            pitch=pitch,
            base_height=pos[:, 2] - ground_base,
            joint_pos=s.qpos[:, 7:],
            joint_vel=s.qvel[:, 6:],
            joint_torque=s.joint_torque,
            foot_pos_w=s.foot_pos,
            foot_pos_b=foot_pos_b,
            foot_height=s.foot_pos[..., 2] - ground_feet,
            foot_force=s.foot_force,
            body_contact_force=s.body_contact_force,
        )


    def scrub(self, diverged: torch.Tensor, nominal_height: float) -> None:
        """Replace the state of the ``diverged`` envs (bool, (N,)) with finite values (zeros, an upright base at
        ``nominal_height``) in place, so nothing downstream sees NaN before those envs reset."""
        for f in dataclasses.fields(self):
            t = getattr(self, f.name)
            mask = diverged.view(-1, *([1] * (t.dim() - 1)))
            setattr(self, f.name, torch.where(mask, torch.zeros_like(t), torch.nan_to_num(t)))
        self.base_quat[diverged, 0] = 1.0
        self.projected_gravity[diverged, 2] = -1.0
        self.base_height[diverged] = nominal_height
