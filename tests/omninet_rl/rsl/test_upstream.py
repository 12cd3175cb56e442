"""Guards on the rsl-rl code EstimatorPPO.update re-implements, and on the VecEnv adapter."""

from __future__ import annotations

import importlib.metadata

import torch

from omninet_rl import rsl as adapter
from tests.omninet_rl.dummy_env import DummyOmniEnv


def test_rsl_rl_ppo_update_is_the_reimplemented_one():
    """If this fails, rsl-rl changed PPO.update: re-read it, port the change to EstimatorPPO, update the hash."""
    assert importlib.metadata.version("rsl-rl-lib") == adapter.RSL_RL_VERSION
    assert adapter.upstream_update_hash() == adapter.PPO_UPDATE_SHA256


def test_vecenv_adapter_contract():
    env = DummyOmniEnv(num_envs=4)
    vec = adapter.OmniNetVecEnv(env)
    assert (vec.num_envs, vec.num_actions, vec.max_episode_length) == (4, 12, env.max_episode_length)
    new_buf = torch.full((4,), env.max_episode_length - 1, dtype=torch.long)
    vec.episode_length_buf = new_buf  # what OnPolicyRunner.learn(init_at_random_ep_len=True) does
    assert env.episode_length_buf is new_buf
    obs, rew, dones, extras = vec.step(torch.zeros(4, 12))
    assert dones.dtype == torch.bool and dones.all()  # everyone timed out
    assert extras["time_outs"].all() and rew.shape == (4,)
    assert set(obs.keys()) == {"policy", "history", "estimator_target", "height_scan"}
