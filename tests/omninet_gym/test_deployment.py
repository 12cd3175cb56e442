"""The deployment contract of the real env: its keys and values, and a robot-side rebuild of o_t and the history
from the JSON alone that matches the env bit for bit."""

from __future__ import annotations

import json

import pytest
import torch
from omninet_robots import GO2, JOINT_NAMES

from omninet_gym import make_env

KEYS = {
    "format", "robot", "task", "joint_names", "foot_names", "default_joint_pos", "kp", "kd", "motor", "action_scale",
    "action_clip", "joint_target", "joint_limits", "control_dt", "sim_dt", "policy_obs_layout", "policy_obs_dim",
    "policy_obs_clip", "history_length", "history_order", "history_reset", "estimate_layout", "estimate_xy_frame",
    "command_names", "command_ranges", "jump_min_height", "stand_height",
}


@pytest.fixture(scope="module")
def env():
    e = make_env("jump", "go2", num_envs=3, seed=4)
    yield e
    e.close()


def test_keys_and_values(env):
    info = json.loads(json.dumps(env.deployment_info()))  # JSON-serialisable as written
    assert set(info) == KEYS
    assert info["robot"] == "go2" and info["task"] == "jump" and info["joint_names"] == list(JOINT_NAMES)
    assert info["default_joint_pos"] == list(GO2.default_joint_pos)
    assert info["kp"] == 40.0 and info["kd"] == 1.2  # paper III-A-2
    assert info["action_scale"] == 0.25 and info["control_dt"] == pytest.approx(0.02) and info["sim_dt"] == 0.005
    assert info["motor"]["model"] == "unitree"  # the Go2's default: the vendor curve (test_motors.py has its values)
    assert info["motor"]["Y1"] == pytest.approx([20.2, 20.2, 20.2 * 45.43 / 23.7] * 4)
    assert info["motor"]["X2"] == pytest.approx([30.0, 30.0, 30.0 * 23.7 / 45.43] * 4)
    assert info["joint_limits"][2] == pytest.approx([-2.7227, -0.83776])
    assert info["policy_obs_dim"] == 46 and info["history_length"] == 20
    names = [e["name"] for e in info["policy_obs_layout"]]
    assert names == ["base_ang_vel", "projected_gravity", "lin_vel_cmd", "yaw_rate_cmd", "height_cmd",
                     "joint_pos_rel", "joint_vel", "last_action"]
    scales = {e["name"]: e["scale"] for e in info["policy_obs_layout"]}
    assert scales == {"base_ang_vel": 0.25, "projected_gravity": 1.0, "lin_vel_cmd": 2.0, "yaw_rate_cmd": 0.25,
                      "height_cmd": 2.0, "joint_pos_rel": 1.0, "joint_vel": 0.05, "last_action": 1.0}
    assert [e["name"] for e in info["estimate_layout"]] == ["base_height", "base_xy", "foot_height", "base_lin_vel_b"]
    assert info["command_ranges"][3][1] == pytest.approx(0.70)


def _rebuild_frame(info: dict, measured: dict[str, torch.Tensor]) -> torch.Tensor:
    """What a robot-side runtime computes from the JSON and its own measurements."""
    parts = []
    for e in info["policy_obs_layout"]:
        x = measured[e["name"]]
        if "offset" in e:
            x = x - torch.tensor(info[e["offset"]])
        parts.append(x * e["scale"])
    frame = torch.cat(parts, dim=-1)
    assert frame.shape[-1] == info["policy_obs_dim"]
    return frame.clamp(-info["policy_obs_clip"], info["policy_obs_clip"])


def _measure(env, last_action: torch.Tensor) -> dict[str, torch.Tensor]:
    s, c = env.state, env.commands.command
    return {"base_ang_vel": s.base_ang_vel_b, "projected_gravity": s.projected_gravity, "lin_vel_cmd": c[:, :2],
            "yaw_rate_cmd": c[:, 2:3], "height_cmd": c[:, 3:4], "joint_pos_rel": s.joint_pos,
            "joint_vel": s.joint_vel, "last_action": last_action}


def test_policy_obs_and_history_rebuilt_from_the_json_alone(env):
    info = env.deployment_info()
    h = info["history_length"]
    obs, _ = env.reset(seed=11)
    last = torch.zeros(3, 12)
    frame = _rebuild_frame(info, _measure(env, last))
    assert torch.equal(frame, obs["policy"])
    window = [frame] * h  # history_reset: the first frame everywhere
    assert torch.equal(torch.stack(window, dim=1).flatten(1), obs["history"])
    g = torch.Generator().manual_seed(0)
    for _ in range(30):
        action = 0.5 * torch.randn(3, 12, generator=g)
        obs, _, term, trunc, _ = env.step(action)
        assert not (term | trunc).any()
        frame = _rebuild_frame(info, _measure(env, action.clamp(-info["action_clip"], info["action_clip"])))
        assert torch.equal(frame, obs["policy"])
        window = [*window[1:], frame]  # oldest first, current last
        assert torch.equal(torch.stack(window, dim=1).flatten(1), obs["history"])


def test_joint_target_rule(env, monkeypatch):
    """q* = q^ + scale * clip(a), clipped to the joint limits, is exactly what the env sends to the motors."""
    info = env.deployment_info()
    env.reset(seed=1)
    sent = []
    step = env.backend.step
    monkeypatch.setattr(env.backend, "step", lambda t, *a: (sent.append(t.clone()), step(t, *a))[1])
    a = 0.8 * torch.randn(3, 12, generator=torch.Generator().manual_seed(2))
    a[:, 2] = 10.0  # FL calf far beyond its upper limit
    a[:, 5] = 500.0  # beyond the action clip
    env.step(a)
    clip = info["action_clip"]
    q_star = torch.tensor(info["default_joint_pos"]) + info["action_scale"] * a.clamp(-clip, clip)
    lo, hi = torch.tensor(info["joint_limits"]).T
    q_star = torch.maximum(torch.minimum(q_star, hi), lo)
    assert torch.equal(sent[0], q_star)
    assert float(q_star[0, 2]) == pytest.approx(-0.83776)
