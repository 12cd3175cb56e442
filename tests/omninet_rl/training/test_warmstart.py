"""Scripted hop demonstrations and the behaviour-cloning warm start (``--warm-start demos``)."""

from __future__ import annotations

import contextlib

import pytest
import torch

from omninet_gym import make_cfg, make_env
from omninet_gym.env import single_threaded
from omninet_gym.mdp.observations import COMMAND_COLUMNS as CMD
from omninet_gym.mdp.observations import POLICY_DIM
from omninet_rl.training.demos import PARAM_NAMES, DemoCfg, ScriptedHopper, collect_demos, sample_params
from omninet_rl.training.start import WarmStartCfg, clone, warm_start
from tests.omninet_rl.helpers import one_thread  # noqa: F401  (fixture)


@pytest.fixture
def hop_env():
    cfg = make_cfg("jump", "go2", play=True)
    env = make_env("jump", "go2", num_envs=8, seed=0, cfg=cfg, terminations="authors")
    yield env
    env.close()


def mid_params(n: int) -> torch.Tensor:
    """A profile that hops stably in the play env (found by a scan of the box)."""
    c = DemoCfg()
    lo, hi = torch.tensor(c.low), torch.tensor(c.high)
    return (lo + (hi - lo) * 0.8).expand(n, len(PARAM_NAMES)).clone()


def test_params_box_matches_names():
    c = DemoCfg()
    assert len(c.low) == len(c.high) == len(PARAM_NAMES)
    p = sample_params(c, 64, torch.Generator().manual_seed(0))
    assert ((p >= torch.tensor(c.low)) & (p <= torch.tensor(c.high))).all()


@single_threaded
def test_hopper_leaves_the_ground_and_tucks(hop_env):
    env = hop_env
    hop = ScriptedHopper(env, mid_params(env.num_envs), pitch_gains=(1.0, 0.1))
    env.reset()
    apex, tucked = 0.0, False
    for _ in range(60):
        a = hop.actions()
        assert a.shape == (env.num_envs, 12) and torch.isfinite(a).all()
        rising = env.jump.mid_air & (env.state.base_lin_vel_w[:, 2] >= 0)
        if rising.any():
            t = hop.targets()[rising]
            tucked |= bool(torch.allclose(t, env.pose_targets["aerial"].expand_as(t)))
        env.step(a)
        apex = max(apex, float(env.state.base_height.max()))
    assert apex > 0.4, f"the scripted hop should leave the ground (apex {apex:.3f})"
    assert tucked, "airborne and rising -> the aerial (tuck) pose target"


@single_threaded
def test_collect_relabels_commands_with_the_achieved_hop(hop_env):
    env = hop_env
    data, stats, per_env = collect_demos(env, DemoCfg(num_steps=80), params=mid_params(env.num_envs),
                                         pitch_gains=(1.0, 0.1))
    assert stats["hops_kept"] > 0 and data.batch_size[0] == stats["samples"]
    h = data["policy"][:, CMD.stop - 1] / env.cfg.observations.height_cmd_scale
    lo, hi = env.cfg.commands.height
    assert ((h >= max(lo, DemoCfg().min_apex) - 1e-6) & (h <= hi + 1e-6)).all(), "kept apexes, in the command range"
    assert len(torch.unique(h)) <= stats["hops_kept"], "one relabelled height per kept hop, held over its samples"
    expected = min(max(stats["apex_max"], lo), hi)  # labels are clipped into the command range
    assert float(h.max()) == pytest.approx(expected), "the highest label is the highest kept apex"
    assert not torch.isclose(h[:, None], env.commands.command[:, 3][None, :]).all(1).any(), "not the drawn command"
    hist = data["history"].view(-1, env.cfg.observations.history_length, POLICY_DIM)
    assert torch.equal(hist[:, :, CMD], data["policy"][:, None, CMD].expand_as(hist[:, :, CMD]))
    assert data["action"].shape == (data.batch_size[0], 12)
    assert torch.isfinite(data["ret"]).all()
    assert per_env["apex"].shape == (env.num_envs,) and per_env["velocity"].shape == (env.num_envs, 3)


@single_threaded
def test_dagger_rollout_keeps_the_given_command(hop_env):
    env = hop_env
    cmd = torch.tensor([0.0, 0.0, 0.0, 0.55]).expand(env.num_envs, 4)
    acted = []

    def policy(obs):
        acted.append(obs["policy"][:, CMD].clone())
        return torch.zeros(env.num_envs, 12)

    data, _, _ = collect_demos(env, DemoCfg(num_steps=20, min_apex=0.0), params=mid_params(env.num_envs),
                               policy=policy, command=cmd)
    scaled = torch.tensor([0.0, 0.0, 0.0, 0.55 * env.cfg.observations.height_cmd_scale])
    assert len(acted) == 20 and all(torch.allclose(a, scaled.expand_as(a)) for a in acted)


def test_clone_reduces_the_imitation_loss(one_thread):  # noqa: F811
    from tests.omninet_rl.helpers import make_runner, small_cfg

    runner = make_runner(small_cfg(num_envs=64))
    alg = runner.alg
    obs = runner.env.get_observations()
    data = obs.clone()
    data["action"] = torch.sin(obs["policy"][:, :12] * 3.0)
    data["ret"] = obs["policy"][:, 0]
    cfg = WarmStartCfg(epochs=1, batch_size=64)
    first = clone(alg.actor, alg.critic, data, cfg, log=lambda _m: None)
    for _ in range(30):
        last = clone(alg.actor, alg.critic, data, cfg, log=lambda _m: None, update_normalizers=False)
    assert last["bc"] < 0.5 * first["bc"] and last["value"] < first["value"]


def test_warm_start_on_the_real_env_sets_std(one_thread):  # noqa: F811
    from omninet_rl.rsl import OmniNetRunner
    from tests.omninet_rl.helpers import small_cfg

    cfg = small_cfg(num_envs=16)
    env = make_env("jump", "go2", num_envs=16, seed=0, terminations="authors")
    with contextlib.redirect_stdout(None):
        runner = OmniNetRunner(env, cfg, log_dir=None)
    before = [p.detach().clone() for p in runner.alg.actor.mlp.parameters()]
    ws = WarmStartCfg(demos=DemoCfg(num_steps=40, min_apex=0.36), rounds=1, dagger_rounds=1, epochs=1, std=0.25)
    summary = warm_start(runner, ws, log=lambda _m: None)
    assert summary["samples"] > 0 and len(summary["rounds"]) == 2
    assert torch.allclose(runner.alg.actor.distribution.std_param, torch.tensor(0.25))
    assert any(not torch.equal(a, b) for a, b in zip(before, runner.alg.actor.mlp.parameters(), strict=True))
    env.close()


def test_termination_sets():
    env = make_env("jump", "go2", num_envs=1, terminations="authors")
    assert "calf" not in env.cfg.terminations.contact_bodies
    assert "calf" in make_env("jump", "go2", num_envs=1).cfg.terminations.contact_bodies
    with pytest.raises(ValueError, match="unknown terminations"):
        make_env("jump", "go2", num_envs=1, terminations="nope")


def test_in_place_command_stage():
    env = make_env("jump", "go2", num_envs=16, commands="in_place")
    env.commands.resample(torch.arange(16))
    assert torch.equal(env.commands.command[:, :3], torch.zeros(16, 3))
    with pytest.raises(ValueError, match="unknown command stage"):
        make_env("jump", "go2", num_envs=1, commands="sideways")
