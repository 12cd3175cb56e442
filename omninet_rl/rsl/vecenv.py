"""The env seen as rsl-rl's ``VecEnv``: the gymnasium 5-tuple ``step`` as ``(obs, rew, dones, extras)``."""

from __future__ import annotations

from typing import Any, cast

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict


# ---------------------------------------------------------------------------------------------------------------
# env adapter
# ---------------------------------------------------------------------------------------------------------------
class OmniNetVecEnv(VecEnv):
    """rsl-rl ``VecEnv`` view of an OmniNet env (5-tuple step, auto-reset inside step, fresh tensors).

    ``episode_length_buf`` is forwarded to the wrapped env, because the runner replaces it
    (``init_at_random_ep_len``) and the env must see the replacement.
    """

    def __init__(self, env: Any) -> None:
        self.env = env
        self.num_envs = int(env.num_envs)
        self.num_actions = int(env.num_actions)
        self.max_episode_length = int(env.max_episode_length)
        self.device = env.device
        self.cfg = env.cfg

    @property
    def episode_length_buf(self) -> torch.Tensor:  # type: ignore[override]
        return self.env.episode_length_buf

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        self.env.episode_length_buf = value

    def get_observations(self) -> TensorDict:
        return self.env.get_observations()

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        obs, reward, terminated, truncated, extras = self.env.step(actions)
        extras = dict(extras)
        extras["time_outs"] = truncated  # truncation only: PPO bootstraps r += γ·V(s)·time_outs
        return obs, reward, terminated | truncated, extras

    def reset(self) -> tuple[TensorDict, dict]:
        return self.env.reset()

    def deployment_info(self) -> dict | None:
        fn = getattr(self.env, "deployment_info", None)
        return cast("dict | None", fn()) if callable(fn) else None  # the env's optional deployment_info() -> dict

    def close(self) -> None:
        self.env.close()
