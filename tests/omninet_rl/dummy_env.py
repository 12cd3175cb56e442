"""A tiny stand-in for the OmniNet MuJoCo env, with exactly the real env's contract.

The learner tests run against this so their dynamics never depend on MuJoCo; its deployment contract is the real
one (built by ``omninet_gym.deployment`` from the task config and the robot model). Dynamics are random
but learnable: a hidden state ``s`` evolves as ``tanh(A s + B a)``; the proprioceptive observation, the height
scan and the estimator target are fixed linear maps of ``s`` (so the target is recoverable from the history);
the reward is highest when the action matches a fixed function of the target (so knowing the estimate helps).
Every step returns fresh tensors (rsl-rl keeps references to them in its storage).
"""

from __future__ import annotations

import dataclasses
import functools

import torch
from tensordict import TensorDict

OBS_DIM = 46
HISTORY_LENGTH = 20
TARGET_DIM = 10
SCAN_DIM = 187
NUM_ACTIONS = 12
STATE_DIM = 16
JOINT_NAMES = tuple(f"{leg}_{part}_joint" for leg in ("FL", "FR", "RL", "RR") for part in ("hip", "thigh", "calf"))


@dataclasses.dataclass
class DummyEnvCfg:
    """Configuration of the dummy env (mirrors the fields the learner reads from the real EnvCfg)."""

    task: str = "jump"
    """Task name, "jump" or "trot"."""
    robot: str = "go2"
    """Robot name, "go2" or "aliengo"."""
    episode_length_s: float = 1.0
    """Episode length in seconds (50 steps at 0.02 s)."""
    termination_prob: float = 0.01
    """Per-step probability of a random termination (exercises the done path)."""


class DummyOmniEnv:
    """Batched toy env with the real env's attributes, observation groups and 5-tuple ``step``."""

    def __init__(
        self,
        num_envs: int = 8,
        device: str | torch.device = "cpu",
        seed: int = 0,
        cfg: DummyEnvCfg | None = None,
        **overrides: object,
    ) -> None:
        self.cfg = cfg if cfg is not None else DummyEnvCfg()
        self.cfg = dataclasses.replace(self.cfg, **overrides)  # type: ignore[arg-type]
        self.num_envs = num_envs
        self.num_actions = NUM_ACTIONS
        self.step_dt = 0.02
        self.max_episode_length = round(self.cfg.episode_length_s / self.step_dt)
        self.device = torch.device(device)
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long, device=self.device)
        # fixed random "physics" (same for every env, seeded), separate from the per-step noise generator
        g = torch.Generator().manual_seed(1234)
        dev = self.device
        self._A = (0.9 * torch.randn(STATE_DIM, STATE_DIM, generator=g) / STATE_DIM**0.5).to(dev)
        self._B = (0.5 * torch.randn(NUM_ACTIONS, STATE_DIM, generator=g) / NUM_ACTIONS**0.5).to(dev)
        self._W_obs = torch.randn(STATE_DIM, OBS_DIM - NUM_ACTIONS, generator=g).to(dev)
        self._W_tgt = (0.3 * torch.randn(STATE_DIM, TARGET_DIM, generator=g)).to(dev)
        self._W_scan = (0.1 * torch.randn(STATE_DIM, SCAN_DIM, generator=g)).to(dev)
        self._W_act = torch.randn(TARGET_DIM, NUM_ACTIONS, generator=g).to(dev)
        self._gen = torch.Generator(device=dev).manual_seed(seed)
        self._state = torch.zeros(num_envs, STATE_DIM, device=dev)
        self._last_action = torch.zeros(num_envs, NUM_ACTIONS, device=dev)
        self._history = torch.zeros(num_envs, HISTORY_LENGTH, OBS_DIM, device=dev)
        self._reset_idx(torch.arange(num_envs, device=dev))

    # --- contract -------------------------------------------------------------------------------------------
    def reset(self) -> tuple[TensorDict, dict]:
        """Reset every env; returns (obs, extras)."""
        self._reset_idx(torch.arange(self.num_envs, device=self.device))
        self.episode_length_buf = torch.zeros_like(self.episode_length_buf)
        return self.get_observations(), {}

    def get_observations(self) -> TensorDict:
        """Current observation groups; never steps."""
        frame = self._history[:, -1]
        return TensorDict(
            {
                "policy": frame.clone(),
                "history": self._history.reshape(self.num_envs, -1).clone(),
                "estimator_target": self._target(),
                "height_scan": torch.tanh(self._state @ self._W_scan),
            },
            batch_size=[self.num_envs],
            device=self.device,
        )

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        """Advance one control step; auto-resets finished envs; gymnasium/Isaac-Lab 5-tuple."""
        actions = actions.to(self.device).clamp(-5.0, 5.0)
        wanted = torch.tanh(self._target() @ self._W_act)
        reward = torch.exp(-((actions - wanted) ** 2).mean(-1))
        noise = 0.05 * torch.randn(self.num_envs, STATE_DIM, generator=self._gen, device=self.device)
        self._state = torch.tanh(self._state @ self._A + actions @ self._B + noise)
        self._last_action = actions.clone()
        self._history = torch.cat([self._history[:, 1:], self._frame().unsqueeze(1)], dim=1)
        self.episode_length_buf = self.episode_length_buf + 1
        u = torch.rand(self.num_envs, generator=self._gen, device=self.device)
        terminated = u < self.cfg.termination_prob
        truncated = (self.episode_length_buf >= self.max_episode_length) & ~terminated
        done_ids = (terminated | truncated).nonzero().squeeze(-1)
        success = float((reward > 0.9).float().mean())
        if done_ids.numel() > 0:
            self._reset_idx(done_ids)
        extras = {
            "time_outs": truncated,
            "log": {"Episode_Reward/dummy_tracking": reward.mean(), "Jump/success_rate": success},
        }
        return self.get_observations(), reward, terminated, truncated, extras

    def deployment_info(self) -> dict:
        """The real contract of this task and robot (``omninet_gym.deployment``), as the MuJoCo env writes it."""
        return _real_contract(self.cfg.task, self.cfg.robot)

    def close(self) -> None:
        """Nothing to release."""

    # --- internals ------------------------------------------------------------------------------------------
    def _target(self) -> torch.Tensor:
        return self._state @ self._W_tgt

    def _frame(self) -> torch.Tensor:
        return torch.cat([torch.tanh(self._state @ self._W_obs), self._last_action], dim=-1)

    def _reset_idx(self, ids: torch.Tensor) -> None:
        n = ids.numel()
        self._state[ids] = 0.5 * torch.randn(n, STATE_DIM, generator=self._gen, device=self.device)
        self._last_action[ids] = 0.0
        frame = self._frame()[ids]
        self._history[ids] = frame.unsqueeze(1).expand(n, HISTORY_LENGTH, OBS_DIM)
        buf = self.episode_length_buf.clone()
        buf[ids] = 0
        self.episode_length_buf = buf


def make_dummy_env(task: str = "jump", robot: str = "go2", num_envs: int = 8, device: str = "cpu", seed: int = 0,
                   cfg=None, env_fields=None):
    """Factory with the same keyword arguments train.py passes to gym.make; a recipe's env config (``cfg``) is kept
    as ``env.recipe_cfg`` (the dummy dynamics ignore it)."""
    env = DummyOmniEnv(num_envs=num_envs, device=device, seed=seed, task=task, robot=robot)
    env.recipe_cfg = cfg
    env.env_fields = env_fields
    return env


@functools.lru_cache(maxsize=8)
def _real_contract(task: str, robot: str) -> dict:
    import mujoco
    from omninet_robots import get_robot

    from omninet_gym.deployment import deployment_info
    from omninet_gym.mdp.commands import CommandManager
    from omninet_gym.sim.motors import motor_limits
    from omninet_gym.tasks.presets import make_cfg

    cfg = make_cfg(task, robot)
    model = mujoco.MjModel.from_xml_path(str(get_robot(robot).scene_path("flat", cfg.motor)))
    ranges = CommandManager(cfg.commands, 1, 0.02, torch.device("cpu"), torch.Generator()).ranges().tolist()
    return deployment_info(cfg, model.jnt_range[1:].tolist(), motor_limits(model), ranges)
