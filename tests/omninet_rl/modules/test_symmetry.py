"""The mirror maps of ``omninet_rl.modules.symmetry``: involutions, and right on the physics (the observations of a mirrored
MuJoCo state are the mirrored observations), plus one PPO update with the augmentation on."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from omninet_gym import make_cfg, make_env
from omninet_gym.mdp.observations import POLICY_LAYOUT, layout_slices
from omninet_rl.modules import symmetry as S
from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg

__all__ = ["one_thread"]


def test_every_mirror_is_an_involution():
    g = torch.Generator().manual_seed(0)
    for name, f in S.GROUP_MIRRORS.items():
        dim = {"policy": 46, "history": 920, "estimator_target": 10, "height_scan": 187}[name]
        x = torch.randn(5, dim, generator=g)
        assert not torch.equal(f(x), x), name
        torch.testing.assert_close(f(f(x)), x, msg=name)
    a = torch.randn(5, 12, generator=g)
    torch.testing.assert_close(S.mirror_actions(S.mirror_actions(a)), a)


def test_augment_concatenates_originals_then_mirrors():
    obs = TensorDict({k: torch.randn(3, d) for k, d in (("policy", 46), ("history", 920))}, batch_size=[3])
    a = torch.randn(3, 12)
    obs2, a2 = S.mirror_augment(None, obs, a)
    assert obs2 is not None and a2 is not None and obs2.batch_size[0] == 6
    torch.testing.assert_close(obs2["policy"][:3], obs["policy"])
    torch.testing.assert_close(obs2["policy"][3:], S.mirror_policy(obs["policy"]))
    torch.testing.assert_close(a2[3:], S.mirror_actions(a))
    with pytest.raises(ValueError, match="no mirror for observation groups"):
        S.mirror_obs(TensorDict({"camera": torch.zeros(1, 4)}, batch_size=[1]))


@pytest.mark.parametrize("robot", ["go2", "aliengo"])
def test_default_pose_is_mirror_symmetric(robot):
    env = make_env("jump", robot, num_envs=1, cfg=make_cfg("jump", robot, play=True), seed=0)
    q = env.default_joint_pos.reshape(1, 12)
    torch.testing.assert_close(S.mirror_actions(q), q)  # so joint offsets mirror like actions
    env.close()


def _mirror_state(qpos: torch.Tensor, qvel: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The MuJoCo state mirrored in the world x-z plane (free joint: world position, quaternion w x y z, world
    linear velocity, body angular velocity; then the 12 joints)."""
    p, v = qpos.clone(), qvel.clone()
    p[:, 1] = -qpos[:, 1]
    p[:, 3:7] = qpos[:, 3:7] * torch.tensor([1.0, -1.0, 1.0, -1.0])
    p[:, 7:] = S.mirror_actions(qpos[:, 7:])
    v[:, 1] = -qvel[:, 1]
    v[:, 3:6] = qvel[:, 3:6] * torch.tensor([-1.0, 1.0, -1.0])
    v[:, 6:] = S.mirror_actions(qvel[:, 6:])
    return p, v


def test_observations_of_the_mirrored_state_are_the_mirrored_observations():
    env = make_env("jump", "go2", num_envs=2, cfg=make_cfg("jump", "go2", play=True), seed=0)
    g = torch.Generator().manual_seed(3)
    qpos = env.default_qpos.reshape(1, -1).clone()
    qpos[:, 2] = 0.45
    roll, pitch, yaw = 0.2, -0.15, 0.4  # a tilted, turned base
    quat = _quat(roll, pitch, yaw)
    qpos[:, 3:7] = quat
    qpos[:, 7:] += 0.2 * torch.randn(1, 12, generator=g)
    qvel = torch.randn(1, env.model.nv, generator=g)
    mp, mv = _mirror_state(qpos, qvel)
    env.set_commands(torch.tensor([[0.8, 0.3, 0.6, 0.6], [0.8, -0.3, -0.6, 0.6]]))
    obs = env.write_state(torch.tensor([0, 1]), torch.cat([qpos, mp]), torch.cat([qvel, mv]))
    torch.testing.assert_close(obs["policy"][1], S.mirror_policy(obs["policy"][0]), atol=1e-4, rtol=1e-4)
    keep = [0, *range(3, 10)]  # the base x, y columns depend on each env's own reference point
    torch.testing.assert_close(obs["estimator_target"][1, keep], S.mirror_estimate(obs["estimator_target"][0])[keep],
                               atol=1e-4, rtol=1e-4)
    last = slice(-46, None)  # the current frame of the history
    torch.testing.assert_close(obs["history"][1, last], S.mirror_history(obs["history"][0])[last], atol=1e-4, rtol=1e-4)
    env.close()


def _quat(roll: float, pitch: float, yaw: float) -> torch.Tensor:
    r, p, y = (torch.tensor(a / 2) for a in (roll, pitch, yaw))
    return torch.stack([
        torch.cos(r) * torch.cos(p) * torch.cos(y) + torch.sin(r) * torch.sin(p) * torch.sin(y),
        torch.sin(r) * torch.cos(p) * torch.cos(y) - torch.cos(r) * torch.sin(p) * torch.sin(y),
        torch.cos(r) * torch.sin(p) * torch.cos(y) + torch.sin(r) * torch.cos(p) * torch.sin(y),
        torch.cos(r) * torch.cos(p) * torch.sin(y) - torch.sin(r) * torch.sin(p) * torch.cos(y),
    ])


def test_policy_layout_columns_that_flip():
    sl = layout_slices(POLICY_LAYOUT)
    x = torch.zeros(1, 46)
    x[0, sl["lin_vel_cmd"][0] + 1] = 1.0  # v_y command
    x[0, sl["joint_pos_rel"][0]] = 0.5  # FL hip
    m = S.mirror_policy(x)
    assert m[0, sl["lin_vel_cmd"][0] + 1] == -1.0
    assert m[0, sl["joint_pos_rel"][0] + 3] == -0.5 and m[0, sl["joint_pos_rel"][0]] == 0.0  # -> FR hip


def test_update_trains_on_every_mini_batch_and_its_mirror_image(one_thread):
    runner = make_runner(small_cfg(num_envs=8, symmetry=True), seed=1)
    sym = runner.alg.symmetry
    assert sym is not None and sym.use_data_augmentation
    sizes = []
    func = sym.data_augmentation_func

    def spy(env=None, obs=None, actions=None):
        obs2, act2 = func(env=env, obs=obs, actions=actions)
        assert obs is not None and obs2 is not None and act2 is not None
        sizes.append((obs.batch_size[0], obs2.batch_size[0], act2.shape[0]))
        torch.testing.assert_close(obs2["policy"][obs.batch_size[0]:], S.mirror_policy(obs["policy"]))
        return obs2, act2

    sym.data_augmentation_func = spy
    before = {k: v.clone() for k, v in runner.alg.actor.state_dict().items()}
    fill_rollout(runner)
    stats = runner.alg.update()
    alg = runner.alg
    assert len(sizes) == alg.num_learning_epochs * alg.num_mini_batches
    assert all(big == act == 2 * n for n, big, act in sizes)
    assert all(torch.isfinite(torch.tensor(v)) for v in stats.values())
    assert any(not torch.equal(before[k], v) for k, v in runner.alg.actor.state_dict().items())
