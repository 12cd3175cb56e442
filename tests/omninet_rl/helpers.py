"""Shared pieces of the learner tests: a small config, a runner on the dummy env, a filled rollout."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import pytest
import torch

from omninet_rl.config import TrainCfg, make_train_cfg

from .dummy_env import DummyOmniEnv


@pytest.fixture(autouse=False)
def one_thread() -> Iterator[None]:
    """Run torch single-threaded (2 shared cores: two torch threads are far slower under contention)."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def small_cfg(num_envs: int = 32, obs_variant: str = "ours", robot: str = "go2", **alg: object) -> TrainCfg:
    """Paper networks, a tiny rollout (32 envs x 24 steps), fp32, no random episode start."""
    cfg = make_train_cfg("cpu", num_envs=num_envs, max_iterations=2, robot=robot, obs_variant=obs_variant)
    cfg.algorithm.use_mixed_precision = False
    cfg.init_at_random_ep_len = False
    for key, value in alg.items():
        setattr(cfg.algorithm, key, value)
    return cfg


def make_runner(cfg: TrainCfg | None = None, log_dir: Path | None = None, seed: int = 0, export_on_save: bool = False):
    """OmniNetRunner on a fresh dummy env matching ``cfg``'s robot and task."""
    from omninet_rl.rsl import OmniNetRunner

    cfg = cfg or small_cfg()
    torch.manual_seed(seed)
    env = DummyOmniEnv(num_envs=cfg.num_envs, seed=seed, task=cfg.task, robot=cfg.robot)
    with contextlib.redirect_stdout(None):  # rsl-rl prints the models and obs groups
        return OmniNetRunner(env, cfg, log_dir=log_dir, device="cpu", export_on_save=export_on_save)


def fill_rollout(runner) -> None:
    """One rollout into the storage plus returns, exactly as OnPolicyRunner.learn does it."""
    alg, env = runner.alg, runner.env
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(runner.cfg["num_steps_per_env"]):
            actions = alg.act(obs)
            obs, rewards, dones, extras = env.step(actions)
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)


def state_tensors(runner) -> dict[str, torch.Tensor]:
    """Every actor/critic tensor and optimizer state tensor, flattened into one name -> tensor dict."""
    out = {f"actor.{k}": v for k, v in runner.alg.actor.state_dict().items()}
    out |= {f"critic.{k}": v for k, v in runner.alg.critic.state_dict().items()}
    for pid, st in runner.alg.optimizer.state_dict()["state"].items():
        for k, v in st.items():
            out[f"opt.{pid}.{k}"] = torch.as_tensor(v)
    return out
