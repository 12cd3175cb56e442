"""Gymnasium views of the batched env, for code written against gymnasium's numpy API.

The raw :class:`~omninet_gym.env.OmniJumpEnv` speaks torch (Isaac Lab / mjlab conventions: a ``TensorDict`` of
(N, d) observations, (N,) rewards and flags, resets inside ``step``). Two wrappers speak numpy:

* :class:`NumpyVectorEnv` — a ``gymnasium.vector.VectorEnv`` (``gym.make_vec(id, num_envs=N)`` builds one): dict
  observations of float32 arrays (N, d), rewards (N,), boolean flags (N,), ``autoreset_mode`` SAME_STEP (a finished
  env's returned observation is its next episode's first, as in Isaac Lab).
* :class:`SingleEnv` — one robot as a plain ``gymnasium.Env`` (observations (d,), a float reward, boolean flags): what
  ``gymnasium.utils.env_checker.check_env`` checks.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode, VectorEnv

from omninet_gym.env import OmniJumpEnv
from omninet_gym.factory import make_env


def _numpy_obs(obs: Any) -> dict[str, np.ndarray]:
    return {str(k): v.detach().cpu().numpy().astype(np.float32, copy=False) for k, v in obs.items()}


def _box_dict(space: gym.spaces.Space) -> gym.spaces.Dict:
    assert isinstance(space, gym.spaces.Dict)
    return gym.spaces.Dict({k: gym.spaces.Box(-np.inf, np.inf, s.shape, np.float32) for k, s in space.spaces.items()})


class NumpyVectorEnv(VectorEnv):
    """``env`` as a gymnasium vector env with numpy inputs and outputs (module docstring)."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": ["rgb_array"]}  # noqa: RUF012

    def __init__(self, env: OmniJumpEnv) -> None:
        self.env = env
        self.num_envs = env.num_envs
        self.single_observation_space = _box_dict(env.single_observation_space)
        self.single_action_space = env.single_action_space
        self.observation_space = _box_dict(env.observation_space)
        self.action_space = env.action_space
        self.render_mode = env.render_mode

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None
              ) -> tuple[dict[str, np.ndarray], dict]:
        if isinstance(seed, list):
            seed = seed[0]
        obs, extras = self.env.reset(seed=seed, options=options)
        return _numpy_obs(obs), dict(extras)

    def step(self, actions: Any) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict]:
        obs, reward, terminated, truncated, extras = self.env.step(actions)
        info = {k: v for k, v in extras.items() if k != "diverged"}
        info["diverged"] = extras["diverged"].cpu().numpy()
        return (_numpy_obs(obs), reward.cpu().numpy().astype(np.float32), terminated.cpu().numpy(),
                truncated.cpu().numpy(), info)

    def render(self) -> np.ndarray | None:
        return self.env.render()

    def close_extras(self, **kwargs: Any) -> None:
        self.env.close()

    @property
    def unwrapped(self) -> Any:  # type: ignore[override]
        return self.env


class SingleEnv(gym.Env):
    """A one-robot ``env`` (``num_envs == 1``) as a plain gymnasium env with numpy inputs and outputs."""

    def __init__(self, env: OmniJumpEnv) -> None:
        if env.num_envs != 1:
            raise ValueError(f"SingleEnv views a one-robot env, this one has num_envs={env.num_envs}")
        self.env = env
        self.observation_space = _box_dict(env.single_observation_space)
        self.action_space = env.single_action_space
        self.metadata = env.metadata
        self.render_mode = env.render_mode

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict[str, np.ndarray], dict]:
        super().reset(seed=seed)
        obs, extras = self.env.reset(seed=seed, options=options)
        return {k: v[0] for k, v in _numpy_obs(obs).items()}, dict(extras)

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        a = torch.as_tensor(np.asarray(action, dtype=np.float32).reshape(1, -1), device=self.env.device)
        obs, reward, terminated, truncated, extras = self.env.step(a)
        return ({k: v[0] for k, v in _numpy_obs(obs).items()}, float(reward[0]), bool(terminated[0]),
                bool(truncated[0]), {"log": extras.get("log", {})})

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        return self.env.render()

    def close(self) -> None:
        self.env.close()


def make_vec_env(num_envs: int = 1, **kwargs: Any) -> NumpyVectorEnv:
    """``gym.make_vec``'s entry point: the registered env at ``num_envs`` robots, seen through
    :class:`NumpyVectorEnv`."""
    return NumpyVectorEnv(make_env(num_envs=num_envs, **kwargs))


__all__ = ["NumpyVectorEnv", "SingleEnv", "make_vec_env"]
