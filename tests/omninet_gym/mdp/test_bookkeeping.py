"""Bookkeeping the env does every step, checked against independent computations: reward sums and episode logs,
frames and signs of the tracking terms, pose targets reaching their own terms, command resampling, time-outs vs
terminations, pushes, the roll limit, and the success band to the millimetre."""

from __future__ import annotations

import math

import pytest
import torch

from omninet_gym import Phase, make_cfg, make_env
from omninet_gym.config import reward_terms
from omninet_gym.mdp import rewards as R
from omninet_gym.mdp.kinematics import IKTargetsCfg, phase_pose_targets
from omninet_gym.mdp.observations import POLICY_LAYOUT, layout_slices


def _play_env(n: int = 2, **over):
    cfg = make_cfg("jump", "go2", play=True)
    for k, v in over.items():
        section, field = k.split("__")
        setattr(getattr(cfg, section), field, v)
    return make_env("jump", "go2", num_envs=n, cfg=cfg, seed=0)


def _yawed(env, yaw: float, lin_vel_w=(0.0, 0.0, 0.0), wz: float = 0.0, z: float = 1.0):
    """qpos/qvel of every env: base at height z, yaw ``yaw``, world linear velocity, body yaw rate."""
    n = env.num_envs
    qpos = env.default_qpos.expand(n, -1).clone()
    qpos[:, 2] = z
    qpos[:, 3:7] = torch.tensor([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    qvel = torch.zeros(n, env.model.nv)
    qvel[:, :3] = torch.tensor(lin_vel_w)
    qvel[:, 5] = wz
    return qpos, qvel


# -- rewards ---------------------------------------------------------------------------------------------------
def test_total_reward_and_episode_log_match_an_independent_sum(monkeypatch):
    """Total = sum of weight * term * dt from the term functions and the config's weights; Episode_Reward/<term> =
    the episode's sum of that term / the episode length in seconds (Isaac Lab convention), at its time-out."""
    env = _play_env(2, terminations__episode_length_s=0.3)  # 15 steps
    weights = {k: t.weight for k, t in reward_terms(env.cfg.rewards).items() if t.weight != 0}
    funcs = {k: (t.func, t.params) for k, t in reward_terms(env.cfg.rewards).items()}
    sums = {k: torch.zeros(2) for k in weights}
    totals: list[torch.Tensor] = []
    compute = env.reward_manager.compute

    def spy(e):
        total = torch.zeros(2)
        for k, w in weights.items():
            f, params = funcs[k]
            v = f(e, **params) * w * e.step_dt
            sums[k] += v
            total += v
        totals.append(total)
        return compute(e)

    monkeypatch.setattr(env.reward_manager, "compute", spy)
    env.set_commands(torch.tensor([0.3, 0.0, 0.5, 0.5]))
    g = torch.Generator().manual_seed(3)
    for _ in range(15):
        _, reward, term, trunc, extras = env.step(0.3 * torch.randn(2, 12, generator=g))
        torch.testing.assert_close(reward, totals[-1], rtol=1e-5, atol=1e-7)
        assert not term.any()
    assert trunc.all()
    log = extras["log"]
    assert {f"Episode_Reward/{k}" for k in weights} <= set(log)
    for k, s in sums.items():
        assert log[f"Episode_Reward/{k}"] == pytest.approx(float(s.mean()) / 0.3, rel=1e-5, abs=1e-8), k
    assert any(abs(float(s.mean())) > 1e-4 for s in sums.values())  # the episode earned something
    for k in weights:  # the sums restart with the new episode
        assert float(env.reward_manager.episode_sums[k].abs().max()) == 0.0


# -- frames and signs ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("yaw", [math.pi / 2, -math.pi / 2])
def test_lin_vel_tracking_in_the_heading_frame_at_quarter_turns(yaw):
    """A robot facing +-90 deg and moving along its own nose at 1 m/s tracks a forward command exactly; a mirrored
    frame rotation would read it as moving backwards (reward e^-16)."""
    env = _play_env(1)
    nose = (math.cos(yaw), math.sin(yaw), 0.0)
    env.write_state(torch.tensor([0]), *_yawed(env, yaw, lin_vel_w=nose))
    env.set_commands(torch.tensor([1.0, 0.0, 0.0, 0.5]))
    assert float(R.lin_vel_tracking(env)[0]) == pytest.approx(1.0, abs=1e-5)
    env.set_commands(torch.tensor([0.0, 0.5, 0.0, 0.5]))  # leftward command: error (-1, 0.5)
    assert float(R.lin_vel_tracking(env)[0]) == pytest.approx(math.exp(-4 * 1.25), rel=1e-4)


def test_yaw_rate_sign_through_observation_reward_and_heading():
    """+yaw rate = counter-clockwise seen from above: the command column is +0.25 w, the reward pays a body spinning
    at +w, and the heading the evaluation differentiates grows."""
    env = _play_env(1)
    env.write_state(torch.tensor([0]), *_yawed(env, 0.0, wz=0.8, z=2.0))
    env.set_commands(torch.tensor([0.0, 0.0, 0.8, 0.5]))
    col = layout_slices(POLICY_LAYOUT)["yaw_rate_cmd"][0]
    assert float(env.get_observations()["policy"][0, col]) == pytest.approx(0.2)
    assert float(R.ang_vel_tracking(env)[0]) == pytest.approx(1.0, abs=1e-5)
    yaw0 = float(env.state.yaw[0])
    env.step(torch.zeros(1, 12))  # airborne: nothing stops the spin
    assert float(env.state.yaw[0]) - yaw0 == pytest.approx(0.8 * env.step_dt, rel=0.1)
    env.set_commands(torch.tensor([0.0, 0.0, -0.8, 0.5]))
    assert float(R.ang_vel_tracking(env)[0]) == pytest.approx(math.exp(-4 * 1.6**2), rel=1e-3)


# -- pose targets ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("term", "target", "phase"), [
    ("joint_angle_aerial", "aerial", Phase.FLIGHT_ASCENDING),
    ("joint_angle_prelanding", "pre_landing", Phase.FLIGHT_DESCENDING),
    ("joint_angle_landing", "landing", Phase.LANDING),
])
def test_each_pose_term_measures_its_own_ik_target(term, target, phase):
    """At a known joint configuration, each term = L1 distance to its phase's target from the IK (paper eq. 6)."""
    env = _play_env(1)
    expected_targets = phase_pose_targets(env.robot, IKTargetsCfg.for_robot("go2"))
    q = env.default_joint_pos + torch.linspace(-0.3, 0.3, 12)
    qpos, qvel = _yawed(env, 0.0)
    qpos[:, 7:] = q
    env.write_state(torch.tensor([0]), qpos, qvel)
    env.jump.phase = torch.tensor([int(phase)])
    want = float((q - torch.tensor(expected_targets[target], dtype=torch.float32)).abs().sum())
    assert float(getattr(R, term)(env)[0]) == pytest.approx(want, rel=1e-5)
    others = {"aerial", "pre_landing", "landing"} - {target}
    for o in others:  # the targets differ, so a swapped target would give another value
        assert abs(float((q - torch.tensor(expected_targets[o])).abs().sum()) - want) > 1e-3


# -- commands, time-outs, pushes, roll -------------------------------------------------------------------------
def test_commands_are_redrawn_exactly_at_the_resampling_period():
    env = _play_env(4, commands__resampling_time_s=0.1)  # every 5 steps
    env.commands.resample_steps = 5
    changes = []
    prev = env.commands.command.clone()
    for _ in range(15):
        env.step(torch.zeros(4, 12))
        now = env.commands.command.clone()
        changes.append(bool((now != prev).any()))
        prev = now
    assert [t for t, c in enumerate(changes, start=1) if c] == [5, 10, 15]


def test_a_fall_on_the_last_step_is_a_termination_not_a_time_out():
    env = _play_env(2, terminations__episode_length_s=0.2)  # 10 steps
    for _ in range(9):
        env.step(torch.zeros(2, 12))
    qpos, qvel = _yawed(env, 0.0, z=2.0)
    qpos[:, 3:7] = torch.tensor([math.cos(1.4), math.sin(1.4), 0.0, 0.0])  # roll 2.8 rad: upside down
    env.write_state(torch.tensor([0]), qpos[:1], qvel[:1])
    _, _, term, trunc, extras = env.step(torch.zeros(2, 12))
    assert term.tolist() == [True, False] and trunc.tolist() == [False, True]
    assert extras["time_outs"].tolist() == [False, True]


@pytest.mark.parametrize(("roll", "ends"), [(2.3, False), (2.5, True)])
def test_roll_limit(roll, ends):
    env = _play_env(1)
    qpos, qvel = _yawed(env, 0.0, z=2.0)
    qpos[:, 3:7] = torch.tensor([math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0])
    env.write_state(torch.tensor([0]), qpos, qvel)
    _, _, term, _, _ = env.step(torch.zeros(1, 12))
    assert bool(term[0]) is ends


def test_pushes_set_the_planar_velocity_on_their_interval():
    """Every push_interval_s, after the step's state is read, each env's planar base velocity is overwritten by its
    own draw in +-push_velocity; between pushes the physics is left alone."""
    env = _play_env(8, randomization__push=True, randomization__push_interval_s=0.1)  # every 5 steps
    pushed = []
    for _ in range(10):
        env.step(torch.zeros(8, 12))
        physics = env.state.base_lin_vel_w[:, :2]  # read before the push
        now = env.backend.state().qvel[:, :2]
        if not torch.allclose(now, physics, atol=1e-6):
            pushed.append(env.common_step_counter)
            assert float(now.abs().max()) <= 1.0 + 1e-6 and float(now.std()) > 0.1
    assert pushed == [5, 10]


def test_success_band_to_the_millimetre():
    """The +-0.04 m rule (eq. 5) resolved to 1 mm: 0.039 off succeeds, 0.041 off fails, on both sides."""
    from omninet_gym.config import JumpCfg
    from omninet_gym.mdp.jump import JumpTracker

    tr = JumpTracker(JumpCfg(), 4, 0.02, 0.34, torch.device("cpu"))
    cmd = torch.tensor([0.60, 0.60, 0.60, 0.60])
    apex = cmd + torch.tensor([0.039, -0.039, 0.041, -0.041])
    feet, air, ground = torch.full((4, 4), 50.0), torch.zeros(4, 4), torch.full((4,), 0.34)
    jump = torch.ones(4, dtype=torch.bool)
    for f, h in ((feet, ground), (feet, ground), (air, ground), (air, apex), (air, ground), (feet, ground)):
        tr.update(f, h, torch.zeros(4), torch.zeros(4, 2), cmd, jump)
    assert tr.touchdown.all()
    assert tr.success.tolist() == [True, True, False, False]


def test_training_ramps_follow_the_step_counter_from_their_stage_start():
    """The recipe's omni stage: command scale and take-off assist counted from the stage's start step, its reward
    weights and later stages' terms in the env it builds (the config untouched), and a resume (set_training_step)
    lands on the same values."""
    from omninet_gym.factory import make_env_cfg
    from omninet_gym.mdp.curriculum import assist_fraction, command_scale
    from omninet_gym.recipe import env_cfg_at
    from omninet_gym.registry import get_recipe

    recipe = get_recipe("jump", "go2")
    omni = next(s for s in recipe.stages if s.name == "omni")
    base = make_env_cfg("jump", "go2", **recipe.env_options)
    cfg = env_cfg_at(recipe, base, omni.start, 24)
    c, origin = cfg.curriculum, omni.start * 24
    assert command_scale(c, origin) == pytest.approx(0.15) and command_scale(c, origin + c.command_ramp_steps) == 1.0
    assert command_scale(c, origin - 100) == pytest.approx(0.15)  # before the stage: its start value
    assert assist_fraction(c, origin - 1) == 0.0 and assist_fraction(c, origin) == pytest.approx(0.5)
    assert assist_fraction(c, origin + c.takeoff_assist_steps // 2) == pytest.approx(0.25)
    assert assist_fraction(c, origin + c.takeoff_assist_steps) == 0.0
    env = make_env("jump", "go2", num_envs=2, cfg=cfg)
    assert env.reward_manager.terms["lin_vel_tracking"].weight == 3.0
    assert env.reward_manager.terms["ang_vel_tracking"].weight == 1.5
    assert env.cfg.rewards.lin_vel_tracking.weight == 1.0  # the rewards preset is untouched
    env.set_training_step(origin + c.command_ramp_steps // 2 - 1)
    env.step(torch.zeros(2, 12))
    assert env.commands.scale == pytest.approx(0.575)
    progress = env_cfg_at(recipe, base, next(s.start for s in recipe.stages if s.name == "progress"), 24)
    env = make_env("jump", "go2", num_envs=2, cfg=progress)
    assert env.reward_manager.terms["yaw_progress"].weight == 2.0 and env.reward_manager.terms["stand_quiet"].weight == -1.0
    assert env.reward_manager.terms["lin_vel_tracking"].weight == 3.0  # the omni stage's weights stay
    env.step(torch.zeros(2, 12))
    assert {"yaw_progress", "lin_vel_progress", "stand_quiet"} <= set(env.reward_manager.last_terms)  # computed


def test_progress_terms_pay_linearly_in_the_commanded_sense():
    """lin_vel_progress / yaw_progress: the fraction of the commanded speed / yaw rate reached in the commanded
    direction, clipped to [0, 1], zero for (near-)zero commands."""
    from omninet_gym.mdp import rewards as R

    env = make_env("jump", "go2", num_envs=4)
    env.reset()
    cmd = torch.tensor([[2.0, 0.0, 2.0, 0.5], [0.0, -1.0, -3.0, 0.5], [1.0, 0.0, 1.0, 0.5], [0.0, 0.0, 0.0, 0.5]])
    env.commands.command[:] = cmd
    yaw = env.state.yaw.clone()
    c, s = torch.cos(yaw), torch.sin(yaw)
    # heading-frame velocities (0.8, 0), (0, -0.25), (-1, 0), (1, 0) written in the world frame
    v_h = torch.tensor([[0.8, 0.0], [0.0, -0.25], [-1.0, 0.0], [1.0, 0.0]])
    env.state.base_lin_vel_w[:, 0] = c * v_h[:, 0] - s * v_h[:, 1]
    env.state.base_lin_vel_w[:, 1] = s * v_h[:, 0] + c * v_h[:, 1]
    env.state.base_ang_vel_b[:, 2] = torch.tensor([0.5, -6.0, -1.0, 1.0])
    assert R.lin_vel_progress(env).tolist() == pytest.approx([0.4, 0.25, 0.0, 0.0], abs=1e-5)
    assert R.yaw_progress(env).tolist() == pytest.approx([0.25, 1.0, 0.0, 0.0], abs=1e-6)
    env.commands.command[:, :2] = torch.tensor([[1.0, 0.0], [0.0, -0.2], [0.5, 0.0], [2.0, 0.0]])
    assert R.lin_vel_progress(env).tolist() == pytest.approx([0.8, 1.0, 0.0, 0.5], abs=1e-5)  # capped at 1


def test_stand_quiet_counts_lifted_feet_and_bobbing_on_stand_commands_only():
    from omninet_gym.mdp import rewards as R

    env = make_env("jump", "go2", num_envs=3)
    env.reset()
    env.commands.command[:] = torch.tensor([[0.0, 0.0, 0.0, 0.32], [0.0, 0.0, 0.0, 0.55], [0.5, 0.0, 0.0, 0.32]])
    env.jump.contact[:] = torch.tensor([True, False, True, True])  # one foot lifted
    env.state.base_lin_vel_w[:, 2] = 0.5
    assert R.stand_quiet(env).tolist() == pytest.approx([0.25 + 0.25, 0.0, 0.0])


def test_stand_height_is_the_squared_stance_error_on_stand_commands_only():
    from omninet_gym.mdp import rewards as R

    env = make_env("jump", "go2", num_envs=4)
    env.reset()
    # stand at 0.32 m, a jump, a motion command, a stand at 0.28 m (the target is the command's height)
    env.commands.command[:] = torch.tensor([[0.0, 0.0, 0.0, 0.32], [0.0, 0.0, 0.0, 0.55], [0.5, 0.0, 0.0, 0.32],
                                            [0.0, 0.0, 0.0, 0.28]])
    env.state.base_height[:] = 0.20  # a crouch
    assert R.stand_height(env).tolist() == pytest.approx([0.12 ** 2, 0.0, 0.0, 0.08 ** 2], abs=1e-6)
    env.state.base_height[:] = 0.32
    assert R.stand_height(env).tolist() == pytest.approx([0.0, 0.0, 0.0, 0.04 ** 2], abs=1e-6)


def test_stand_starts_stand_then_jump():
    """With stand_start_probability 1 every episode begins with a stand command (v = 0, yaw = 0, the stand height)
    held for its stand_start_s draw, then gets a jump command (never another stand); a set command cancels it."""
    cfg = make_cfg("jump", "go2")
    cfg.commands.stand_start_probability, cfg.commands.stand_start_s = 1.0, (0.1, 0.3)
    cfg.commands.stand_probability = 0.9  # the jump after a stand start is not drawn from these
    env = make_env("jump", "go2", num_envs=64, cfg=cfg, seed=0)
    env.reset(seed=3)
    cmd = env.commands
    assert (cmd.command[:, :3] == 0).all() and (cmd.command[:, 3] == cmd.cfg.stand_height).all()
    until = cmd.stand_until.clone()
    assert int(until.min()) >= 5 and int(until.max()) <= 15  # 0.1-0.3 s at 50 Hz
    for k in range(1, 16):
        env.step(torch.zeros(64, 12))
        started = until <= k
        assert cmd.is_jump[started].all() and not cmd.is_jump[~started].any()
    assert (cmd.stand_until == 0).all()
    env.reset(seed=4)
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.32]))
    for _ in range(16):
        env.step(torch.zeros(64, 12))
    assert not cmd.is_jump.any()  # the user's stand command held
    bad = make_cfg("jump", "go2")
    bad.commands.stand_start_s = (2.0, 0.4)
    with pytest.raises(ValueError, match="stand_start_s a range"):
        make_env("jump", "go2", num_envs=2, cfg=bad, seed=0)


def test_stand_start_height_and_in_place_draw_the_jump_that_ends_a_stand_start():
    """``stand_start_height`` / ``stand_start_in_place``: the jump command that ends a stand start has its height
    from that range and, in that share, no velocity and no yaw rate; later draws come from ``height`` and the
    velocity ranges again; a height range below ``jump_min_height`` is refused."""
    cfg = make_cfg("jump", "go2")
    cfg.commands.stand_start_probability, cfg.commands.stand_start_s = 1.0, (0.1, 0.1)
    cfg.commands.height, cfg.commands.stand_start_height = (0.60, 0.70), (0.45, 0.47)
    env = make_env("jump", "go2", num_envs=64, cfg=cfg, seed=0)
    env.reset(seed=3)
    cmd = env.commands
    for _ in range(6):
        env.step(torch.zeros(64, 12))
    h = cmd.command[:, 3]
    assert cmd.is_jump.all() and bool(((h >= 0.45) & (h <= 0.47)).all())
    cmd.resample(torch.arange(64), allow_stand=False)
    assert bool((cmd.command[:, 3] >= 0.60).all())
    assert cmd.ranges()[3].tolist() == pytest.approx([0.32, 0.70])
    cfg.commands.stand_start_in_place = 1.0
    cfg.commands.lin_vel_x, cfg.commands.yaw_rate = (1.0, 2.0), (1.0, 2.0)
    env = make_env("jump", "go2", num_envs=64, cfg=cfg, seed=0)
    env.reset(seed=3)
    for _ in range(6):
        env.step(torch.zeros(64, 12))
    assert env.commands.is_jump.all() and bool((env.commands.command[:, :3] == 0).all())  # in place
    env.commands.resample(torch.arange(64), allow_stand=False)
    assert bool((env.commands.command[:, 0] >= 1.0).all())  # later draws move again
    cfg.commands.stand_start_in_place = 0.5  # about half of the 256 stand starts end in place, the rest move
    env = make_env("jump", "go2", num_envs=256, cfg=cfg, seed=0)
    env.reset(seed=4)
    for _ in range(6):
        env.step(torch.zeros(256, 12))
    in_place = int((env.commands.command[:, :3] == 0).all(dim=1).sum())
    assert env.commands.is_jump.all() and 80 < in_place < 176
    bad = make_cfg("jump", "go2")
    bad.commands.stand_start_height = (0.30, 0.50)
    with pytest.raises(ValueError, match="stand_start_height must be a range"):
        make_env("jump", "go2", num_envs=2, cfg=bad, seed=0)
