"""The registered envs: ids, observation layout, random rollouts, resets, extras, determinism, bad input."""

from __future__ import annotations

import gymnasium as gym
import pytest
import torch

from omninet_gym import OBS_GROUPS, TASK_IDS, OmniJumpEnv, make_env, task_id

SIZES = {"policy": 46, "history": 920, "estimator_target": 10, "height_scan": 187}


@pytest.mark.parametrize("env_id", sorted(TASK_IDS))
def test_gym_make(env_id):
    """Every registered id builds and steps (all 8: jump/trot x Go2/Aliengo x training/play)."""
    env = gym.make(env_id, num_envs=3, device="cpu", seed=1)
    assert isinstance(env, OmniJumpEnv)
    obs = env.get_observations()
    assert tuple(obs.keys()) == OBS_GROUPS
    for k, n in SIZES.items():
        assert obs[k].shape == (3, n) and obs[k].dtype == torch.float32
    obs2, rew, term, trunc, extras = env.step(torch.zeros(3, 12))
    assert rew.shape == (3,) and term.dtype == torch.bool and trunc.dtype == torch.bool
    assert "time_outs" in extras and "log" in extras
    assert env.num_actions == 12 and env.max_episode_length > 0
    env.close()


def test_task_ids():
    assert task_id("jump", "go2") == "OmniJump-Go2-v0"
    assert task_id("trot", "go2", play=True) == "OmniTrot-Go2-Play-v0"
    with pytest.raises(ValueError, match="valid tasks"):
        task_id("backflip", "go2")
    with pytest.raises(ValueError, match="valid robots"):
        task_id("jump", "spot")


def test_random_rollout_1000_steps():
    """N=256, 1000 random steps: everything finite, resets happen, extras carry time_outs and logs."""
    env = make_env("jump", "go2", num_envs=256, seed=3)
    g = torch.Generator().manual_seed(0)
    resets = 0
    logged: set[str] = set()
    env.episode_length_buf = torch.randint(0, env.max_episode_length, (256,), generator=g)  # as rsl-rl does
    timeouts = 0
    for _ in range(1000):
        obs, rew, term, trunc, extras = env.step(0.7 * torch.randn(256, 12, generator=g))
        for k in OBS_GROUPS:
            assert torch.isfinite(obs[k]).all(), k
        assert torch.isfinite(rew).all()
        assert torch.equal(extras["time_outs"], trunc)
        resets += int((term | trunc).sum())
        timeouts += int(trunc.sum())
        logged |= set(extras["log"])
    assert resets > 0 and timeouts > 0
    assert any(k.startswith("Episode_Reward/") for k in logged)
    assert "Episode_Termination/time_out" in logged
    assert (env.episode_length_buf < env.max_episode_length).all()
    env.close()


def test_fresh_tensors_each_step(small_env):
    """rsl-rl keeps references to returned obs: a later step must not change them."""
    obs, *_ = small_env.step(torch.zeros(4, 12))
    saved = {k: v.clone() for k, v in obs.items()}
    small_env.step(torch.ones(4, 12))
    for k in OBS_GROUPS:
        assert torch.equal(obs[k], saved[k]), k


def test_determinism_same_seed():
    def rollout():
        env = make_env("jump", "go2", num_envs=8, seed=42)
        g = torch.Generator().manual_seed(7)
        out = [env.get_observations()["policy"].clone()]
        for _ in range(100):
            obs, *_ = env.step(0.5 * torch.randn(8, 12, generator=g))
            out.append(torch.cat([obs[k] for k in OBS_GROUPS], dim=1))
        env.close()
        return out

    a, b = rollout(), rollout()
    for x, y in zip(a, b):
        assert torch.equal(x, y)


def test_different_seeds_differ():
    e1 = make_env("jump", "go2", num_envs=8, seed=1)
    e2 = make_env("jump", "go2", num_envs=8, seed=2)
    assert not torch.equal(e1.get_observations()["policy"], e2.get_observations()["policy"])


@pytest.mark.parametrize(
    "bad, match",
    [
        (torch.zeros(3, 12), "shape"),
        (torch.zeros(4, 11), "shape"),
        (torch.zeros(4, 12, dtype=torch.long), "floating"),
        (torch.full((4, 12), float("nan")), "NaN"),
        (torch.full((4, 12), float("inf")), "NaN or Inf"),
        ([[0.0] * 12] * 4, "torch.Tensor"),
    ],
)
def test_bad_actions(small_env, bad, match):
    with pytest.raises(ValueError, match=match):
        small_env.step(bad)


def test_unknown_names():
    with pytest.raises(ValueError, match="valid robots"):
        make_env("jump", "spot")
    with pytest.raises(ValueError, match="valid tasks"):
        make_env("backflip", "go2")
    with pytest.raises(TypeError, match="valid"):
        gym.make("OmniJump-Go2-v0", num_envs=2, nun_envs=3)
    with pytest.raises(ValueError, match="valid backends"):
        make_env("jump", "go2", backend="gpu")
    with pytest.raises(ValueError, match="valid"):
        make_env("jump", "go2", terrain="lava")
    with pytest.raises(ValueError, match="positive"):
        make_env("jump", "go2", num_envs=0)


def test_commands_set_and_clip(small_env):
    small_env.set_commands(torch.tensor([0.5, 0.0, 0.2, 0.6]))
    assert torch.allclose(small_env.commands.command, torch.tensor([0.5, 0.0, 0.2, 0.6]).expand(4, 4))
    obs = small_env.get_observations()["policy"]
    assert torch.allclose(obs[:, 6:10], torch.tensor([1.0, 0.0, 0.05, 1.2]).expand(4, 4))
    with pytest.warns(UserWarning, match="outside the trained ranges"):
        small_env.set_commands(torch.tensor([5.0, 0.0, 0.0, 0.6]), env_ids=torch.tensor([1]))
    assert small_env.commands.command[1, 0] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="shape"):
        small_env.set_commands(torch.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        small_env.set_commands(torch.tensor([float("nan"), 0, 0, 0.5]))


def test_commands_at_episode_start_refill_the_history(small_env):
    """A command set before the first step replaces the reset's drawn command in every history frame; later it
    only enters the current frame."""
    env = small_env
    env.reset()
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.6]))
    hist = env.get_observations()["history"].view(4, -1, 46)
    assert torch.allclose(hist[:, :, 9], torch.full((4, hist.shape[1]), 1.2))
    env.step(torch.zeros(4, 12))
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.5]))
    hist = env.get_observations()["history"].view(4, -1, 46)
    assert torch.allclose(hist[:, -1, 9], torch.full((4,), 1.0)) and torch.allclose(hist[:, -2, 9], torch.full((4,), 1.2))


def test_command_sampling_ranges():
    env = make_env("jump", "go2", num_envs=512, seed=0)
    c = env.commands.command
    assert (c[:, 0] >= -0.2).all() and (c[:, 0] <= 1.0).all() and (c[:, 1].abs() <= 0.5).all()
    assert (c[:, 2].abs() <= 0.8).all() and c[:, 2].abs().max() > 0.5  # yaw rate is sampled
    stand = c[:, 3] == 0.32
    assert 0.1 < stand.float().mean() < 0.4
    assert (c[~stand, 3] >= 0.45).all() and (c[~stand, 3] <= 0.70).all()
    small = torch.hypot(c[:, 0], c[:, 1]) <= 0.2
    assert (c[small, :2] == 0).all()


def test_blow_up_resets_only_that_env(small_env):
    """A diverged sim (here: an absurd velocity written into env 2) resets env 2 only, is counted, never raises."""
    env = small_env
    for _ in range(5):
        env.step(torch.zeros(4, 12))
    qpos = env.state.base_pos.new_zeros(1, 19)
    qpos[0, :7] = torch.tensor([0, 0, 0.34, 1, 0, 0, 0])
    qpos[0, 7:] = env.default_joint_pos
    qvel = torch.zeros(1, 18)
    qvel[0, 6:] = 1e6
    env.write_state(torch.tensor([2]), qpos, qvel)
    before = env.episode_length_buf.clone()
    obs, rew, term, trunc, extras = env.step(torch.zeros(4, 12))
    assert bool(extras["diverged"][2]) and int(extras["diverged"].sum()) == 1
    assert bool(term[2]) and extras["log"]["Episode_Termination/sim_diverged"] == 1.0
    assert env.num_divergences == 1
    assert env.episode_length_buf[2] == 0 and (env.episode_length_buf[[0, 1, 3]] == before[[0, 1, 3]] + 1).all()
    assert torch.isfinite(rew).all() and all(torch.isfinite(v).all() for v in obs.values())
    obs, *_ = env.step(torch.zeros(4, 12))
    assert all(torch.isfinite(v).all() for v in obs.values())


def test_device_spellings_are_normalised():
    env = make_env("jump", "go2", num_envs=2, device="cpu:0")
    assert env.device == torch.device("cpu")
    env.step(torch.zeros(2, 12, device="cpu:0"))  # was: "actions are on cpu, the env is on cpu:0"
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="CUDA is not available"):
            make_env("jump", "go2", num_envs=2, device="cuda")


def test_seed_none_draws_and_records_a_seed():
    env = gym.make("OmniJump-Go2-v0", num_envs=2, seed=None)
    assert isinstance(env.seed, int) and 0 <= env.seed < 2**31


@pytest.mark.parametrize(("command", "ids", "match"), [
    (0.5, None, "shape"),
    (torch.zeros(3, 4), None, "3 command rows for 4 envs"),
    (torch.zeros(4), [-1], r"in \[0, 4\)"),
    (torch.zeros(4), [4], r"in \[0, 4\)"),
    (torch.zeros(4), [1, 1], "repeated"),
    (torch.zeros(4), torch.tensor([True, False]), "mask must have shape"),
    (torch.zeros(4), [0.5], "integers"),
])
def test_set_commands_refuses_bad_input_clearly(small_env, command, ids, match):
    with pytest.raises(ValueError, match=match):
        small_env.set_commands(command, ids)


def test_set_commands_accepts_lists_ints_and_masks(small_env):
    env = small_env
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.5]), [1, 3])
    assert env.commands.command[[1, 3], 3].tolist() == [0.5, 0.5]
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.6]), 2)
    assert float(env.commands.command[2, 3]) == pytest.approx(0.6)
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.45]), torch.tensor([True, False, False, False]))
    assert float(env.commands.command[0, 3]) == pytest.approx(0.45)


def test_write_state_refuses_non_finite_states(small_env):
    env = small_env
    qpos, qvel = env.default_qpos[None].clone(), torch.zeros(1, env.model.nv)
    qpos[0, 2] = float("nan")
    with pytest.raises(ValueError, match="finite"):
        env.write_state([0], qpos, qvel)
    qpos[0, 2], qvel[0, 0] = 0.34, float("inf")
    with pytest.raises(ValueError, match="finite"):
        env.write_state([0], qpos, qvel)


def test_every_registered_id_is_a_declared_config():
    """``gym.make(id)`` builds exactly the declared config class of that id (no string patching on the way)."""
    for entry in TASK_IDS.values():
        task, robot, play = entry.task, entry.robot, entry.play
        env_cfg = entry.cfg_cls()
        assert (env_cfg.task, env_cfg.robot) == (task, robot)
        assert (env_cfg.terminations.episode_length_s == 3600.0) is play
        assert env_cfg.randomization.payload is not play
        if task == "trot":
            assert env_cfg.commands.stand_probability == 1.0
            assert env_cfg.rewards.feet_air_time.params["threshold"] == 0.25
    env = gym.make("OmniTrot-Aliengo-Play-v0", num_envs=1)
    assert type(env.cfg).__name__ == "AliengoTrotPlayEnvCfg"


@pytest.mark.parametrize("robot", ["go2", "aliengo"])
def test_the_trot_id_is_the_env_its_shipped_policy_trained_on(robot):
    """``gym.make("OmniTrot-<Robot>-Play-v0")`` on the policy's motors + the shipped trot ONNX: the same estimator
    frame, no mismatch warning."""
    import warnings

    from omninet_rl.deploy.policy import find_shipped, load_onnx, motor_for, require_compatible

    path = find_shipped(robot, "trot")
    if path is None:
        pytest.skip(f"no shipped {robot} trot policy")
    agent = load_onnx(path)
    env = gym.make(task_id("trot", robot, play=True), num_envs=1, motor=motor_for(agent, None))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        require_compatible(agent, env.unwrapped.deployment_info(), "trot")
    env.close()
