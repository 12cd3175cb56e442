"""Terminations: trunk/hip/thigh/calf ground contact, roll, time-out as truncation."""

from __future__ import annotations

import math

import torch

from omninet_gym import make_cfg, make_env
from omninet_gym.mdp.rewards import fall


def _pose(env, z: float, roll: float = 0.0, joints=None):
    qpos = env.default_qpos.clone()[None]
    qpos[0, 2] = z
    qpos[0, 3:7] = torch.tensor([math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0])
    if joints is not None:
        qpos[0, 7:] = joints
    return qpos


def test_trunk_on_ground_terminates(quiet_env):
    env = quiet_env
    env.write_state(torch.tensor([0]), _pose(env, 0.056, roll=math.pi), torch.zeros(1, 18))  # on its back
    _, _, term, trunc, extras = env.step(torch.zeros(2, 12))
    assert bool(term[0]) and not bool(term[1]) and not trunc.any()
    assert extras["log"]["Episode_Termination/body_contact"] == 1.0
    assert fall(env).tolist() == [1.0, 0.0]  # the termination penalty's term sees this step's falls


def test_fall_reward_ignores_time_outs():
    env = make_env("jump", "go2", num_envs=2, cfg=make_cfg("jump", "go2", play=True))
    env.reset()
    env.episode_length_buf[0] = env.max_episode_length
    _, _, term, trunc, _ = env.step(torch.zeros(2, 12))
    assert bool(trunc[0]) and not term.any() and fall(env).tolist() == [0.0, 0.0]
    env.close()


def test_upside_down_terminates_by_roll(quiet_env):
    env = quiet_env
    env.write_state(torch.tensor([1]), _pose(env, 1.5, roll=2.8), torch.zeros(1, 18))  # in the air, no contact
    _, _, term, _, extras = env.step(torch.zeros(2, 12))
    assert bool(term[1]) and extras["log"]["Episode_Termination/bad_roll"] == 1.0


def test_calf_contact_terminates():
    """Kneeling (calves on the floor, feet up) ends the episode: the paper lists calf contact."""
    env = make_env("jump", "go2", num_envs=1, cfg=make_cfg("jump", "go2", play=True))
    q = env.default_joint_pos.clone()
    q[1::3], q[2::3] = 0.0, -2.7  # thighs vertical, shanks folded back up: knees are the lowest points
    env.write_state(torch.tensor([0]), _pose(env, 0.215, joints=q), torch.zeros(1, 18))
    assert float(env.state.body_contact_force[0, 9:].max()) > 1.0  # calves touch
    _, _, term, _, _ = env.step(((q - env.default_joint_pos) / 0.25)[None])
    assert bool(term[0])


def test_time_out_is_truncation():
    cfg = make_cfg("jump", "go2", play=True)
    cfg.terminations.episode_length_s = 0.2  # 10 steps
    env = make_env("jump", "go2", num_envs=2, cfg=cfg)
    for _ in range(10):
        _, _, term, trunc, extras = env.step(torch.zeros(2, 12))
    assert trunc.all() and not term.any() and extras["time_outs"].all()
    assert extras["log"]["Episode_Termination/time_out"] == 2.0
    assert (env.episode_length_buf == 0).all()
