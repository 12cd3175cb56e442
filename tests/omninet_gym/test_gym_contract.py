"""The gymnasium habits a user brings: numpy actions, spaces that describe what reset and step return, check_env on
the one-robot view, gym.make_vec, render_mode="rgb_array" and close()."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import omninet_gym  # noqa: F401  (registers the ids)
from omninet_gym import make_env
from omninet_gym.render import RenderError
from omninet_gym.wrappers import NumpyVectorEnv, SingleEnv


def _numpy(obs):
    return {k: v.numpy() for k, v in obs.items()}


def test_sampled_numpy_actions_step_and_the_spaces_describe_the_returns():
    env = gym.make("OmniJump-Go2-v0", num_envs=4)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    assert u.observation_space.contains(_numpy(obs))
    assert set(u.single_observation_space.spaces) == set(obs.keys())
    assert all(u.single_observation_space[k].shape == (v.shape[-1],) for k, v in obs.items())
    assert u.single_action_space.shape == (12,) and u.action_space.shape == (4, 12)
    action = np.clip(env.action_space.sample(), -1.0, 1.0)  # numpy, as gymnasium code writes it
    obs, reward, terminated, truncated, _ = env.step(action)
    assert u.observation_space.contains(_numpy(obs))
    assert reward.shape == (4,) and terminated.dtype == torch.bool and truncated.shape == (4,)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((3, 12), np.float32))
    with pytest.raises(ValueError, match=r"torch\.Tensor or numpy array"):
        env.step([[0.0] * 12] * 4)
    env.close()


def test_check_env_passes_on_the_one_robot_view():
    env = SingleEnv(make_env("jump", "go2", num_envs=1))
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    obs, reward, terminated, truncated, _ = env.step(env.action_space.sample() * 0.0)
    assert isinstance(reward, float) and isinstance(terminated, bool) and env.observation_space.contains(obs)
    env.close()
    with pytest.raises(ValueError, match="one-robot env"):
        SingleEnv(make_env("jump", "go2", num_envs=2))


def test_make_vec_builds_a_numpy_vector_env():
    venv = gym.make_vec("OmniJump-Go2-v0", num_envs=3)
    assert isinstance(venv, NumpyVectorEnv) and venv.num_envs == 3
    obs, _ = venv.reset(seed=2)
    assert venv.observation_space.contains(obs)
    assert all(venv.single_observation_space[k].shape == (v.shape[1],) for k, v in obs.items())
    obs, reward, terminated, truncated, info = venv.step(np.zeros((3, 12), np.float32))
    assert venv.observation_space.contains(obs) and reward.dtype == np.float32 and reward.shape == (3,)
    assert terminated.dtype == np.bool_ and truncated.shape == (3,) and info["diverged"].shape == (3,)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    venv.close()


def test_rgb_array_renders_a_frame_or_says_what_is_missing():
    env = make_env("jump", "go2", num_envs=2, render_mode="rgb_array")
    assert make_env("jump", "go2", num_envs=1).render() is None
    try:
        frame = env.render()
    except RenderError as e:  # no offscreen GL backend: the error names the fix
        assert "MUJOCO_GL" in str(e) and ("egl" in str(e) or "osmesa" in str(e))
    else:
        assert frame is not None and frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    with pytest.raises(ValueError, match="render_mode must be None or one of"):
        make_env("jump", "go2", num_envs=1, render_mode="human")
    env.close()


def test_close_releases_the_env_and_refuses_later_steps():
    env = make_env("jump", "go2", num_envs=2)
    env.close()
    env.close()  # idempotent
    with pytest.raises(RuntimeError, match="closed"):
        env.step(torch.zeros(2, 12))
    with pytest.raises(RuntimeError, match="closed"):
        env.reset()


def test_a_num_envs_that_cannot_fit_is_refused_up_front(monkeypatch):
    from omninet_gym.sim import memory

    with pytest.raises(ValueError, match=r"num_envs=10000000 needs about .* GiB .* at most about \d+ envs fit"):
        make_env("jump", "go2", num_envs=10**7)
    monkeypatch.setattr(memory, "available_bytes", lambda backend, device: memory.FIXED_BYTES + 3 * memory.CPU_BYTES_PER_ENV)
    with pytest.raises(ValueError, match="at most about 3 envs fit"):
        make_env("jump", "go2", num_envs=4)
    make_env("jump", "go2", num_envs=3).close()


def test_an_out_of_range_command_warns_once_at_the_callers_line_with_clean_ranges():
    import warnings

    env = make_env("jump", "go2", num_envs=2)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env.set_commands(torch.tensor([2.0, 0.0, 0.0, 0.9]))
        env.set_commands(torch.tensor([2.0, 0.0, 0.0, 0.9]))
    assert len(caught) == 1 and caught[0].filename == __file__
    text = str(caught[0].message)
    assert "lin_vel_x [-0.2, 1]" in text and "height [0.32, 0.7]" in text and "0.69999" not in text


def test_the_recipe_id_takes_the_shipped_policys_fast_and_turning_commands_without_clipping():
    """``OmniJump-Go2-Omni-Play-v0`` is the env the jump recipe ends on: the shipped policy's v_x 2.0 and yaw
    3.5 rad/s commands go in unclipped, with no warning, and the policy runs in it."""
    import warnings

    from omninet_rl.deploy.policy import find_shipped, load_onnx, motor_for, require_compatible

    agent = load_onnx(find_shipped("go2", "jump"))
    env = gym.make("OmniJump-Go2-Omni-Play-v0", num_envs=2, motor=motor_for(agent, None))
    u = env.unwrapped
    assert u.cfg.commands.lin_vel_x[1] >= 2.0 and u.cfg.commands.yaw_rate == (-3.5, 3.5)
    assert u.cfg.curriculum.command_scale_start == 1.0 and u.cfg.curriculum.takeoff_assist == 0.0
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        require_compatible(agent, u.deployment_info(), "jump")
        u.set_commands(torch.tensor([[2.0, 0.0, 0.0, 0.6], [0.0, 0.0, 3.5, 0.55]]))
    assert torch.allclose(u.commands.command, torch.tensor([[2.0, 0.0, 0.0, 0.6], [0.0, 0.0, 3.5, 0.55]]))
    for _ in range(25):
        obs = u.get_observations()
        actions, _ = agent(obs["policy"].numpy(), obs["history"].numpy())
        env.step(actions)
    env.close()
