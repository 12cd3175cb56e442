"""The policies shipped in ``robots/<robot>/policies``: loadable, compatible with the env, finite, documented."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from omninet_gym import make_env
from omninet_gym.env import single_threaded
from omninet_rl.deploy.policy import find_shipped, load_onnx, motor_for, policies_dir, require_compatible

SHIPPED = [(task, path) for task in ("jump", "trot") if (path := find_shipped("go2", task)) is not None]


def test_something_is_shipped():
    assert SHIPPED, f"no policy in {policies_dir('go2')}"


@pytest.mark.parametrize(("task", "path"), SHIPPED, ids=[t for t, _ in SHIPPED])
@single_threaded
def test_shipped_policy_runs_in_the_env(task, path):
    agent = load_onnx(path)
    assert agent.info["task"] == task and path.with_suffix(".md").is_file(), "every shipped policy has a model card"
    env = make_env(task, "go2", num_envs=4, seed=3, estimator_xy=agent.info.get("estimate_xy_frame", "window"),
                   motor=motor_for(agent, None))  # on the motors it was trained on
    require_compatible(agent, env.deployment_info(), task)
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.5 if task == "jump" else 0.32]))
    terminated = 0
    for _ in range(50):
        obs = env.get_observations()
        actions, estimates = agent(obs["policy"].numpy(), obs["history"].numpy())
        assert actions.shape == (4, 12) and np.isfinite(actions).all() and np.isfinite(estimates).all()
        _, _, term, _, _ = env.step(torch.as_tensor(actions))
        terminated += int(term.sum())
    assert terminated <= 1, f"the shipped {task} policy should not fall in 1 s from a reset ({terminated} falls)"
    env.close()
