"""Domain randomisation really changes the per-env models (Table II), and can be switched off."""

from __future__ import annotations

import numpy as np
import torch

from omninet_gym import make_cfg, make_env


def test_startup_randomisation_changes_models():
    env = make_env("jump", "go2", num_envs=64, seed=5)
    b, idx, r = env.backend, env.backend.index, env.randomizer
    base = idx.base_body_id
    mass = b.model_field("body_mass")[:, base]
    np.testing.assert_allclose(mass, env.model.body_mass[base] + r.payload.numpy(), atol=1e-5)
    assert (
        mass.std() > 1.0 and mass.min() >= env.model.body_mass[base] - 5 and mass.max() <= env.model.body_mass[base] + 5
    )
    ipos = b.model_field("body_ipos")[:, base, :2] - env.model.body_ipos[base, :2]
    assert np.abs(ipos).max() <= 0.05 + 1e-9 and ipos.std() > 0.01
    fr = b.model_field("geom_friction")[:, idx.foot_geom_ids, 0]
    assert fr.min() >= 0.2 and fr.max() <= 1.25 and fr.std() > 0.1
    assert np.allclose(fr, fr[:, :1])  # one coefficient per env, on all robot geoms
    gain = b.model_field("actuator_gainprm")[:, :, 0] / env.robot.kp
    kd = -b.model_field("actuator_biasprm")[:, :, 2] / env.robot.kd
    np.testing.assert_allclose(gain, kd, atol=1e-6)
    assert gain.min() >= 0.9 and gain.max() <= 1.1 and gain.std() > 0.02
    # delays: 0 or 1 substep of 5 ms for the 0-4 ms range
    assert set(r.delay_substeps.unique().tolist()) <= {0, 1} and r.delay_substeps.sum() > 0


def test_heavier_robot_sits_lower():
    """The payload reaches the physics: after settling, the heaviest env stands lower than the lightest."""
    cfg = make_cfg("jump", "go2", play=True)
    cfg.randomization.payload = True
    env = make_env("jump", "go2", num_envs=16, cfg=cfg, seed=1)
    for _ in range(100):
        env.step(torch.zeros(16, 12))
    p = env.randomizer.payload
    z = env.state.base_height
    assert z[p.argmax()] < z[p.argmin()] - 0.01


def test_play_config_disables_randomisation():
    env = make_env("jump", "go2", num_envs=4, cfg=make_cfg("jump", "go2", play=True))
    assert not env.randomizer.uses_delay
    assert env.backend.model_field("body_mass")[:, env.backend.index.base_body_id].std() == 0
    assert torch.equal(env.state.joint_pos, env.default_joint_pos.expand(4, 12))


def test_initial_state_noise():
    env = make_env("jump", "go2", num_envs=64, seed=0)
    q = env.state.joint_pos / env.default_joint_pos
    lo, hi = env.joint_range[:, 0], env.joint_range[:, 1]
    assert (env.state.joint_pos >= lo - 1e-6).all() and (env.state.joint_pos <= hi + 1e-6).all()
    inside = (env.default_joint_pos * 0.5 > lo) & (env.default_joint_pos * 1.5 < hi)
    assert q[:, inside].std() > 0.1
    assert env.state.base_lin_vel_w.abs().max() <= 0.5 + 1e-5
