"""Both robots go through one code path: the registered env, the learner's networks and an export, with every
robot-specific number read from the robot's spec (``robots/<robot>/robot.py``) or its MJCF."""

from __future__ import annotations

import contextlib
import json

import pytest
import torch
from omninet_robots import ROBOTS

import omninet_gym
from omninet_gym import make_env
from omninet_gym.mdp.kinematics import IKTargetsCfg


@pytest.mark.parametrize("robot", sorted(ROBOTS))
@pytest.mark.parametrize("task", ["jump", "trot"])
def test_env_and_policy_of_every_robot_from_the_same_code(robot, task, tmp_path):
    from omninet_rl.config import make_train_cfg
    from omninet_rl.deploy.export import export_actor
    from omninet_rl.rsl import OmniNetRunner

    spec = ROBOTS[robot]
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        env = make_env(task, robot, num_envs=4, seed=0)
        assert omninet_gym.task_id(task, robot).startswith(("OmniJump-", "OmniTrot-"))
        assert env.robot is spec and env.deployment_info()["robot"] == robot
        assert env.default_joint_pos.tolist() == pytest.approx(list(spec.default_joint_pos))
        ik = IKTargetsCfg.for_robot(robot)
        assert (ik.aerial, ik.pre_landing, ik.hip_override) == (spec.aerial_feet, spec.pre_landing_feet,
                                                                 spec.ik_hip_angle)
        obs, _ = env.reset()
        cfg = make_train_cfg("cpu", task=task, robot=robot, num_envs=4, max_iterations=1)
        with contextlib.redirect_stdout(None):
            runner = OmniNetRunner(env, cfg, log_dir=None, device="cpu", export_on_save=False)
        actions = runner.alg.get_policy().as_deploy()(obs["policy"], obs["history"])[0]
        assert actions.shape == (4, 12)
        env.step(actions.detach())
        export_actor(runner.alg.get_policy(), runner.metadata, tmp_path, iteration=0, checkpoint="x.pt")
        info = json.loads((tmp_path / "policy.json").read_text())  # the export works the same for both robots
        assert (info["robot"], info["task"]) == (robot, task) and (tmp_path / "policy.onnx").stat().st_size > 0
        assert info["default_joint_pos"] == pytest.approx(list(spec.default_joint_pos))
        env.close()
    finally:
        torch.set_num_threads(n)
