"""Every reward term on a hand-built state, its value computed by hand; Table I weights; logging."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
import torch

from omninet_gym import Phase, make_cfg, make_env
from omninet_gym.config import reward_terms
from omninet_gym.mdp import rewards as R
from omninet_gym.tasks.jump.jump_env_cfg import AuthorsJumpRewardsCfg, JumpRewardsCfg


def fake_env(**over):
    """Two envs: env 0 and env 1 differ where a term should tell them apart."""
    q0 = torch.linspace(-1, 1, 12)
    state = SimpleNamespace(
        base_height=torch.tensor([0.50, 0.30]),
        base_lin_vel_w=torch.tensor([[1.0, 0.0, 0.2], [0.0, 0.5, 0.0]]),
        base_lin_vel_b=torch.tensor([[1.0, 0.0, 0.2], [0.0, 0.5, -0.3]]),
        base_ang_vel_b=torch.tensor([[0.0, 0.0, 0.5], [0.1, 0.0, -0.2]]),
        yaw=torch.tensor([0.0, math.pi / 2]),
        projected_gravity=torch.tensor([[0.1, -0.2, -0.97], [0.0, 0.0, -1.0]]),
        joint_pos=torch.stack([q0 + 0.1, q0 - 0.2]),
        joint_vel=torch.stack([torch.ones(12), torch.zeros(12)]),
        joint_torque=torch.stack([torch.full((12,), 2.0), torch.zeros(12)]),
        body_contact_force=torch.tensor([[0.0] * 13, [0.0, 5.0, 0.0, 0.0, 0.0, 0.05, 3.0] + [0.0] * 6]),
    )
    jump = SimpleNamespace(
        in_flight=torch.tensor([True, False]),
        mid_air=torch.tensor([True, False]),
        apex=torch.tensor([0.60, 0.34]),
        success=torch.tensor([True, False]),
        phase=torch.tensor([int(Phase.FLIGHT_ASCENDING), int(Phase.STANCE)]),
        feet_air_time_at_contact=torch.tensor([[0.0, 0.7, 0.0, 0.0], [0.3, 0.0, 0.0, 0.0]]),
    )
    jump.phase_mask = lambda *ps: sum((jump.phase == int(p)) for p in ps).bool()
    commands = SimpleNamespace(command=torch.tensor([[0.8, 0.1, 0.3, 0.65], [0.0, 0.0, 0.0, 0.32]]))
    commands.is_jump = commands.command[:, 3] >= 0.38
    env = SimpleNamespace(
        state=state,
        jump=jump,
        commands=commands,
        action=torch.stack([torch.full((12,), 0.5), torch.zeros(12)]),
        last_action=torch.stack([torch.zeros(12), torch.zeros(12)]),
        prev_joint_vel=torch.stack([torch.zeros(12), torch.zeros(12)]),
        step_dt=0.02,
        default_joint_pos=q0,
        pose_targets={"aerial": q0, "prelanding": q0 + 1, "landing": q0},
        num_envs=2,
        device=torch.device("cpu"),
    )
    for k, v in over.items():
        setattr(env, k, v)
    return env


def close(a, b):
    torch.testing.assert_close(a, torch.tensor(b, dtype=torch.float32), rtol=1e-5, atol=1e-6)


def test_height_tracking():
    env = fake_env()
    # env 0: apex 0.60 vs 0.65 -> e^{-20*0.0025}; env 1: stand command -> masked to 0
    close(R.height_tracking(env), [math.exp(-20 * 0.05**2), 0.0])
    close(R.height_tracking(env, signal="instant"), [math.exp(-20 * 0.15**2), 0.0])
    env.commands.command[1, 3] = 0.5  # a jump command while standing: paid, unless flight_only
    env.commands.is_jump = torch.tensor([True, True])
    close(R.height_tracking(env), [math.exp(-20 * 0.05**2), math.exp(-20 * 0.16**2)])
    close(R.height_tracking(env, flight_only=True), [math.exp(-20 * 0.05**2), 0.0])


def test_successful_jump():
    close(R.successful_jump(fake_env()), [1.0, 0.0])


def test_flight_tuck_pays_successful_jumps_by_their_tuck():
    env = fake_env()
    env.jump.tuck = torch.tensor([-0.20, -0.10])
    close(R.flight_tuck(env), [2 / 3, 0.0])  # env 1 tucked fully but did not succeed
    env.jump.success = torch.tensor([True, True])
    close(R.flight_tuck(env), [2 / 3, 1.0])
    env.jump.tuck = torch.tensor([-0.35, -1.0])  # below the untucked height, or no flight
    close(R.flight_tuck(env), [0.0, 0.0])


def test_jump_from_stand_pays_landings_after_a_long_stance_by_their_apex():
    env = fake_env()  # env 0: jump command 0.65 m, apex 0.60; env 1: a stand command
    env.jump.touchdown = torch.tensor([True, True])
    env.jump.jumped = torch.tensor([True, True])
    env.jump.stance_time = torch.tensor([0.8, 0.8])
    close(R.jump_from_stand(env), [0.5, 0.0])  # 5 cm short of 0.65 m on a 10 cm scale; no jump commanded
    env.jump.jumped = torch.tensor([False, True])  # a shuffle of the feet, not a jump
    close(R.jump_from_stand(env), [0.0, 0.0])
    env.jump.jumped = torch.tensor([True, True])
    env.jump.stance_time = torch.tensor([0.2, 0.8])  # a hop's stance
    close(R.jump_from_stand(env), [0.0, 0.0])
    env.jump.stance_time = torch.tensor([0.8, 0.8])
    env.jump.apex = torch.tensor([0.80, 0.30])  # 15 cm over: nothing
    close(R.jump_from_stand(env), [0.0, 0.0])
    env.jump.touchdown = torch.tensor([False, False])
    env.jump.apex = torch.tensor([0.65, 0.30])
    close(R.jump_from_stand(env), [0.0, 0.0])


def test_jump_apex_pays_every_landed_jump_by_its_apex():
    env = fake_env()  # env 0: jump command 0.65 m, apex 0.60; env 1: a stand command
    env.jump.touchdown = torch.tensor([True, True])
    env.jump.jumped = torch.tensor([True, True])
    env.jump.stance_time = torch.tensor([0.1, 0.1])  # a hop's stance pays too
    close(R.jump_apex(env), [0.5, 0.0])
    close(R.jump_apex(env, scale=0.05), [0.0, 0.0])
    env.jump.apex = torch.tensor([0.67, 0.30])  # 2 cm over
    close(R.jump_apex(env), [0.8, 0.0])
    env.jump.jumped = torch.tensor([False, True])  # a shuffle of the feet
    close(R.jump_apex(env), [0.0, 0.0])
    env.jump.jumped = torch.tensor([True, True])
    env.jump.touchdown = torch.tensor([False, False])  # still in the air
    close(R.jump_apex(env), [0.0, 0.0])


def test_jump_idle_counts_steps_a_jump_command_went_without_a_jump():
    env = fake_env()
    env.jump.wait_time = torch.tensor([1.2, 0.6])
    close(R.jump_idle(env), [1.0, 0.0])
    close(R.jump_idle(env, after=0.5), [1.0, 1.0])
    env.jump.wait_time = torch.tensor([0.0, 0.0])  # a stand command, or just landed
    close(R.jump_idle(env), [0.0, 0.0])


def test_lin_vel_tracking_in_heading_frame():
    env = fake_env()
    # env 0: yaw 0, v=(1, 0) vs (0.8, 0.1): err 0.04 + 0.01; env 1: yaw 90deg, world v (0, 0.5) = heading (0.5, 0)
    close(R.lin_vel_tracking(env), [math.exp(-4 * 0.05), math.exp(-4 * 0.25)])


def test_ang_vel_tracking():
    close(R.ang_vel_tracking(fake_env()), [math.exp(-4 * 0.2**2), math.exp(-4 * 0.2**2)])


def test_orientation():
    close(R.orientation(fake_env()), [0.01 + 0.04, 0.0])


def test_joint_angle_terms_use_their_phase_and_target():
    env = fake_env()
    close(R.joint_angle_aerial(env), [12 * 0.1, 0.0])  # env 0 rising: |q - q_air| = 0.1 each
    close(R.joint_angle_prelanding(env), [0.0, 0.0])  # nobody descending
    close(R.joint_angle_landing(env), [0.0, 12 * 0.2])  # env 1 on the ground
    env.jump.phase = torch.tensor([int(Phase.FLIGHT_DESCENDING), int(Phase.LANDING)])
    close(R.joint_angle_prelanding(env), [12 * 0.9, 0.0])  # |q0 + 0.1 - (q0 + 1)|
    close(R.joint_angle_landing(env), [0.0, 12 * 0.2])
    close(R.joint_angle_aerial(env), [0.0, 0.0])


def test_collisions_counts_legs_not_trunk():
    close(R.collisions(fake_env()), [0.0, 2.0])  # 5 N hip and 3 N thigh; 0.05 N is below threshold


def test_smoothness_terms():
    env = fake_env()
    close(R.joint_torque(env), [12 * 4.0, 0.0])
    close(R.action_rate(env), [12 * 0.25, 0.0])
    close(R.joint_acc(env), [12 * (1 / 0.02) ** 2, 0.0])


def test_upward_velocity():
    env = fake_env(robot=SimpleNamespace(nominal_height=0.34))
    # env 0: v_z 0.2 below the cap sqrt(2 g 0.31) = 2.47; env 1: stand command -> 0
    close(R.upward_velocity(env), [0.2, 0.0])
    env.state.base_lin_vel_w[0, 2] = 5.0
    close(R.upward_velocity(env), [math.sqrt(2 * 9.81 * 0.31), 0.0])


def test_gait_terms():
    env = fake_env()
    close(R.feet_air_time(env, threshold=0.5), [0.2, 0.0])  # env 1 has no velocity command
    close(R.stand_still(env), [0.0, 12 * 0.2])
    close(R.base_height(env, target=0.32), [0.18**2, 0.02**2])
    close(R.lin_vel_z(env), [0.04, 0.09])


def test_table_one_weights():
    """The default preset is the paper's Table I, term for term."""
    w = {k: t.weight for k, t in reward_terms(JumpRewardsCfg()).items()}
    assert w == {
        "height_tracking": 1.0,
        "successful_jump": 20.0,
        "lin_vel_tracking": 1.5,
        "ang_vel_tracking": 0.6,
        "orientation": -0.8,
        "joint_angle_aerial": -0.4,
        "joint_angle_prelanding": -0.6,
        "joint_angle_landing": -0.12,
        "collisions": -1.0,
        "joint_torque": -1e-5,
        "action_rate": -0.01,
        "joint_acc": -2.5e-7,
    }
    a = {k: t.weight for k, t in reward_terms(AuthorsJumpRewardsCfg()).items()}
    assert a["height_tracking"] == 2.0 and a["successful_jump"] == 40.0 and a["joint_torque"] == -1e-6


def test_option_presets_differ_from_table_one_only_where_documented():
    from omninet_gym.tasks.jump.jump_env_cfg import FlightAuthorsJumpRewardsCfg
    from omninet_gym.tasks.presets import REWARD_PRESETS

    fa = {k: t.weight for k, t in reward_terms(FlightAuthorsJumpRewardsCfg()).items()}
    a = {k: t.weight for k, t in reward_terms(AuthorsJumpRewardsCfg()).items()}
    assert {k for k in a if fa[k] != a[k]} == {"feet_air_time", "stand_still"}  # the authors' two extras off
    assert fa["height_tracking"] == 2.0 and fa["successful_jump"] == 40.0
    assert fa["feet_air_time"] == fa["stand_still"] == 0.0
    assert fa["joint_angle_aerial"] == fa["joint_angle_prelanding"] == 0.0  # not in the authors' release
    assert reward_terms(FlightAuthorsJumpRewardsCfg())["height_tracking"].params == {"flight_only": True}
    assert reward_terms(AuthorsJumpRewardsCfg())["height_tracking"].params == {}
    for name in REWARD_PRESETS:  # every preset builds a config
        make_cfg("trot" if name == "trot" else "jump", "go2", rewards=name)


def test_manager_scales_by_dt_and_sums_episodes():
    env = make_env("jump", "go2", num_envs=2, rewards="paper")
    m = env.reward_manager
    _, rew, *_ = env.step(torch.zeros(2, 12))
    total = sum(m.last_terms.values())
    torch.testing.assert_close(rew, total)
    torch.testing.assert_close(m.last_terms["orientation"], -0.8 * 0.02 * R.orientation(env))


def test_random_rollout_logs_every_term():
    """N=64 random actions: >= 12 Episode_Reward terms, all finite, plus jump statistics."""
    env = make_env("jump", "go2", num_envs=64, seed=0)
    env.episode_length_buf = torch.randint(0, env.max_episode_length, (64,), generator=torch.Generator().manual_seed(0))
    g = torch.Generator().manual_seed(1)
    seen: dict[str, float] = {}
    for _ in range(150):
        *_, extras = env.step(0.8 * torch.randn(64, 12, generator=g))
        seen.update(extras["log"])
    terms = [k for k in seen if k.startswith("Episode_Reward/")]
    assert len(terms) >= 12
    assert all(math.isfinite(v) for v in seen.values())
    assert {"Jump/success_rate", "Jump/apex_error", "Jump/aerial_time"} <= set(seen)


@pytest.mark.parametrize("task", ["jump", "trot"])
def test_terms_finite_in_env(task):
    env = make_env(task, "go2", num_envs=4, seed=2)
    for _ in range(5):
        env.step(torch.randn(4, 12))
    for name, t in env.reward_manager.terms.items():
        v = t.func(env, **t.params)
        assert v.shape == (4,) and torch.isfinite(v).all(), name


def test_non_finite_reward_terms_are_counted_logged_and_warned_not_hidden():
    """A term that returns NaN for one env: that value counts as 0 in the reward, the step's log carries
    ``Rewards/non_finite``, the manager counts it per term, and the env warns once."""
    import dataclasses
    import warnings

    env = make_env("jump", "go2", num_envs=3, rewards="paper")
    m = env.reward_manager
    orig = m.terms["orientation"].func

    def half_broken(e, **kw):
        v = orig(e, **kw).clone()
        v[1] = float("nan")
        return v

    m.terms["orientation"] = dataclasses.replace(m.terms["orientation"], func=half_broken)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _, rew, _, _, extras = env.step(torch.zeros(3, 12))
        env.step(torch.zeros(3, 12))
    assert torch.isfinite(rew).all() and extras["log"]["Rewards/non_finite"] == 1.0
    assert m.non_finite == {"orientation": 2}
    assert sum("non-finite reward-term values" in str(w.message) for w in caught) == 1


def test_reward_weights_override_add_and_drop_terms():
    """``EnvCfg.reward_weights``: a weight replaces the preset's, a term the preset lacks is added, a zero drops it,
    an unknown name is refused."""
    import dataclasses

    cfg = make_cfg("jump", "go2")
    cfg = dataclasses.replace(cfg, reward_weights={"orientation": -2.0, "stand_quiet": -1.0, "joint_acc": 0.0})
    m = make_env("jump", "go2", num_envs=2, cfg=cfg).reward_manager
    assert m.terms["orientation"].weight == -2.0 and m.terms["stand_quiet"].weight == -1.0
    assert "joint_acc" not in m.terms and cfg.rewards.orientation.weight == -0.8
    with pytest.raises(ValueError, match="names neither a term"):
        make_env("jump", "go2", num_envs=1, cfg=dataclasses.replace(cfg, reward_weights={"jump_higher": 1.0}))
