"""The MuJoCo Warp backend on Warp's CPU device at tiny N: layout, parity with the CPU backend, DR, resets, divergence.

Skipped when mujoco_warp is not installed (``pip install omninet[warp]``). The first run JIT-compiles the
MuJoCo Warp kernels for the CPU (about a minute, cached in ~/.cache/warp afterwards).
"""

from __future__ import annotations

import pytest
import torch

pytest.importorskip("mujoco_warp", reason="MuJoCo Warp is not installed (pip install omninet[warp])")

from omninet_gym.factory import make_env
from omninet_gym.sim.warp import WarpBackend

N = 4
H_TOL, H_TOL_ANY = 2e-5, 1e-3
"""Base-height agreement [m] CPU vs Warp over the rollout below, reset seed 0, dcmotor motors: the median env
(measured 5e-6; float32 vs float64) and any env (measured 4.2e-4: an env whose randomised start slips a foot, the
chattering contact amplifies float32 rounding; seeds 0-5 give 1e-6..4.2e-4 per env, docs/installation.md)."""
Q_TOL, Q_TOL_ANY = 2e-4, 2e-2
"""Joint-angle agreement [rad], median env (measured 5.5e-5) and any env (measured 8.3e-3; seeds 0-5: up to 1.4e-2)."""


@pytest.fixture(scope="module")
def envs():
    e = {b: make_env("jump", "go2", num_envs=N, backend=b, seed=0) for b in ("cpu", "warp")}
    yield e
    for env in e.values():
        env.close()


def _crouch(n: int) -> list[torch.Tensor]:
    """25 standing steps (zero actions), a 10-step crouch ramp, 5 steps held."""
    crouch = torch.tensor([0.0, 0.5, -0.8] * 4).expand(n, 12)
    return [torch.zeros(n, 12)] * 25 + [crouch * (t / 10) for t in range(10)] + [crouch] * 5


def test_same_observation_layout(envs):
    cpu, warp = envs["cpu"].get_observations(), envs["warp"].get_observations()
    assert list(cpu.keys()) == list(warp.keys())
    for k in cpu.keys():
        assert cpu[k].shape == warp[k].shape and cpu[k].dtype == warp[k].dtype, k
        assert warp[k].device == cpu[k].device
    assert envs["warp"].observation_space == envs["cpu"].observation_space


def test_parity_with_cpu_backend(envs):
    """Same seed (same DR draws, delays and initial state) and same actions: the two backends agree."""
    cpu, warp = envs["cpu"], envs["warp"]
    cpu.reset(seed=0)
    warp.reset(seed=0)
    assert torch.equal(cpu.backend.state().qpos, warp.backend.state().qpos)
    dh, dq = torch.zeros(N), torch.zeros(N)
    for a in _crouch(N):
        _, r_c, te_c, tr_c, ex_c = cpu.step(a)
        _, r_w, te_w, tr_w, ex_w = warp.step(a)
        assert not ex_w["diverged"].any() and torch.equal(te_c | tr_c, te_w | tr_w)
        sc, sw = cpu.backend.state(), warp.backend.state()
        dh = torch.maximum(dh, (sc.qpos[:, 2] - sw.qpos[:, 2]).abs())
        dq = torch.maximum(dq, (sc.qpos[:, 7:] - sw.qpos[:, 7:]).abs().amax(dim=1))
    print(f"CPU vs Warp per env: max |d base height| {dh.tolist()} m, max |d joint angle| {dq.tolist()} rad")
    assert float(dh.median()) < H_TOL and float(dq.median()) < Q_TOL, (dh, dq)
    assert float(dh.max()) < H_TOL_ANY and float(dq.max()) < Q_TOL_ANY, (dh, dq)
    # the crouch happened (the comparison is not of two robots standing still)
    assert float(sc.qpos[:, 2].mean()) < 0.30
    close = (dh < H_TOL) & (dq < Q_TOL)  # the envs without a slipping foot agree in every output
    torch.testing.assert_close(sw.foot_force[close], sc.foot_force[close], atol=0.1, rtol=0.01)
    torch.testing.assert_close(sw.foot_pos[close], sc.foot_pos[close], atol=1e-3, rtol=0)
    torch.testing.assert_close(r_w[close], r_c[close], atol=1e-3, rtol=1e-3)


def test_domain_randomisation_is_per_world(envs):
    """DR writes per-world Warp model fields, equal to the CPU backend's, and set_const derives per-world masses."""
    cpu, warp = envs["cpu"], envs["warp"]
    b = warp.backend
    idx = b.index
    fr = b.warp_model_field("geom_friction")
    assert fr.shape[0] == N
    torch.testing.assert_close(
        torch.as_tensor(fr[:, idx.robot_geom_ids[0], 0]), warp.randomizer.friction, atol=1e-6, rtol=0
    )
    assert len(set(fr[:, idx.robot_geom_ids[0], 0].tolist())) == N
    assert {"body_mass", "body_inertia", "body_ipos", "geom_friction", "actuator_gainprm"} <= set(b._fields)
    for name in b._fields:
        got = b.warp_model_field(name).reshape(N, -1)
        want = cpu.backend.model_field(name).reshape(N, -1)
        assert abs(got - want).max() < 1e-4 * max(1.0, abs(want).max()), name
    sub = b.warp_model_field("body_subtreemass")
    assert sub.shape[0] == N
    assert abs(sub[:, 0] - cpu.backend.model_field("body_mass").sum(axis=1)).max() < 1e-4


def test_reset_one_world(envs):
    warp = envs["warp"]
    b = warp.backend
    for _ in range(3):
        warp.step(0.3 * torch.ones(N, 12))
    before = b.state()
    qpos = warp.default_qpos.clone()[None]
    qpos[0, 2] += 0.05
    qvel = torch.zeros(1, 18)
    qvel[0, 0] = 0.7
    b.reset(torch.tensor([2]), qpos, qvel)
    after = b.state()
    torch.testing.assert_close(after.qpos[2], qpos[0])
    torch.testing.assert_close(after.qvel[2], qvel[0])
    others = torch.tensor([0, 1, 3])
    assert torch.equal(after.qpos[others], before.qpos[others])
    assert torch.equal(after.qvel[others], before.qvel[others])
    # the reset world holds its pose: control = reset joint angles, no contact force yet above the ground
    torch.testing.assert_close(b._ctrl[2], qpos[0, 7:])


def test_divergence_flags_only_that_world():
    """A NaN in one world and a constraint overflow in another are flagged; the other worlds step as a twin does."""
    env = make_env("jump", "go2", num_envs=1, backend="cpu", seed=0)
    model = env.model
    a, b = WarpBackend(model, N), WarpBackend(model, N)
    ids = torch.arange(N)
    q0 = torch.as_tensor(model.key_qpos[0], dtype=torch.float32).expand(N, -1)
    for be in (a, b):
        be.reset(ids, q0, torch.zeros(N, 18))
    targets = q0[:, 7:].clone()
    a.set_base_velocity(torch.tensor([1]), torch.tensor([[float("nan"), 0.0]]))
    a._overflow[3] = 1  # nefc > njmax in world 3 (as mujoco_warp marks it)
    div_a = a.step(targets, 4, None)
    div_b = b.step(targets, 4, None)
    assert div_a.tolist() == [False, True, False, True]
    assert not div_b.any()
    sa, sb = a.state(), b.state()
    assert not torch.isfinite(sa.qpos[1]).all()
    for w in (0, 2, 3):
        torch.testing.assert_close(sa.qpos[w], sb.qpos[w], atol=1e-6, rtol=0)
    # the flag is per call: after a reset the world steps normally again
    a.reset(torch.tensor([1]), q0[:1], torch.zeros(1, 18))
    assert not a.step(targets, 4, None).any()
    env.close()


def test_env_resets_diverged_world(envs):
    warp = envs["warp"]
    n0 = warp.num_divergences
    warp.backend.set_base_velocity(torch.tensor([0]), torch.tensor([[float("inf"), 0.0]]))
    obs, reward, terminated, _, extras = warp.step(torch.zeros(N, 12))
    assert extras["diverged"].tolist() == [True, False, False, False]
    assert terminated[0] and reward[0] == 0 and warp.num_divergences == n0 + 1
    assert all(torch.isfinite(v).all() for v in obs.values())
    assert torch.isfinite(warp.backend.state().qpos).all()


def test_contact_pool_size_from_the_env_config():
    """``EnvCfg.sim.warp_nconmax`` sizes the Warp backend's shared contact pool; a non-positive size is refused."""
    from omninet_gym.factory import make_env_cfg

    cfg = make_env_cfg("jump", "go2", backend="warp")
    cfg.sim.warp_nconmax = 32
    env = make_env("jump", "go2", num_envs=2, cfg=cfg, seed=0)
    assert isinstance(env.backend, WarpBackend)
    assert env.backend._d.naconmax == 2 * 32
    env.close()
    cfg.sim.warp_nconmax = 0
    with pytest.raises(ValueError, match="nconmax"):
        make_env("jump", "go2", num_envs=2, cfg=cfg, seed=0)
