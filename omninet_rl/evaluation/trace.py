"""The evaluation's recording: per-step arrays of N robots (state, jump flags, estimates, commands, motor limit)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch


class Trace:
    """Per-step arrays of N robots, recorded right before each ``env.step`` (state s_k, estimate of s_k)."""

    FIELDS = ("base_height", "base_xy", "speed", "yaw", "feet_z_body", "feet_height", "lin_vel_b", "q", "qd", "tau",
              "at_limit",
              "phase", "contact", "touchdown", "success", "apex", "command", "user_command", "est", "target",
              "active", "mode", "net", "switched")

    def __init__(self, num_envs: int, dt: float):
        self.num_envs = num_envs
        self.dt = dt
        self._rows: dict[str, list[np.ndarray]] = {k: [] for k in self.FIELDS}
        self._arrays: dict[str, np.ndarray] | None = None

    def record(self, env: Any, decision: Any, user_cmd: np.ndarray, active: np.ndarray) -> None:
        """Append one step: the env's state and jump flags, the decision's estimate/command, the user command."""
        s, j = env.state, env.jump
        n = self.num_envs
        mode = decision.mode if decision.mode is not None else np.full(n, -1)
        net = decision.net if decision.net is not None else np.full(n, -1)
        switched = decision.switched if decision.switched is not None else np.zeros(n, bool)
        row = {
            "base_height": s.base_height,
            "base_xy": s.base_pos[:, :2],
            "speed": s.base_lin_vel_w.norm(dim=-1),
            "yaw": s.yaw,
            "feet_z_body": s.foot_pos_b[..., 2].mean(dim=-1),
            "feet_height": s.foot_height,
            "lin_vel_b": s.base_lin_vel_b,
            "q": s.joint_pos,
            "qd": s.joint_vel,
            "tau": s.joint_torque,
            # delivering the most the motor allows at this speed (3 % of stall: the torque was computed at the
            # last substep's start, the speed is read at its end)
            "at_limit": env.motor_limits.at_limit(s.joint_vel, s.joint_torque, env.randomizer.motor_strength, 0.03),
            "phase": j.phase,
            "contact": j.contact,
            "touchdown": j.touchdown,
            "success": j.success,
            "apex": j.apex,
            "command": env.commands.command,
            "user_command": user_cmd,
            "est": decision.estimates,
            "target": env.get_observations()["estimator_target"],
            "active": active,
            "mode": mode,
            "net": net,
            "switched": switched,
        }
        for k, v in row.items():
            arr = v.detach().cpu().numpy() if isinstance(v, torch.Tensor) else np.asarray(v)
            self._rows[k].append(np.array(arr, copy=True))
        self._arrays = None

    def __len__(self) -> int:
        return len(self._rows["active"])

    @property
    def arrays(self) -> dict[str, np.ndarray]:
        """Each field stacked to (T, N, ...)."""
        if self._arrays is None:
            self._arrays = {k: np.stack(v) if v else np.zeros((0, self.num_envs)) for k, v in self._rows.items()}
        return self._arrays

    def env(self, i: int) -> dict[str, np.ndarray]:
        """Robot ``i``'s arrays (T_i, ...), cut at its first inactive step (fall or end)."""
        a = self.arrays
        active = a["active"][:, i].astype(bool)
        stop = int(np.argmin(active)) if not active.all() else len(active)
        return {k: v[:stop, i] for k, v in a.items()}
