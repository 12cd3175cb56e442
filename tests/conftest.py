"""Shared fixtures: small envs (CPU, a handful of sims) so the suite stays fast on two cores."""

from __future__ import annotations

import pytest

import omninet_gym  # noqa: F401  (registers the ids)
from omninet_gym import make_cfg, make_env


@pytest.fixture
def small_env():
    """A 4-env Go2 jump env with the default (training) config."""
    env = make_env("jump", "go2", num_envs=4, seed=0)
    yield env
    env.close()


@pytest.fixture
def quiet_env():
    """A 2-env Go2 jump env without randomisation or initial noise (deterministic physics checks)."""
    cfg = make_cfg("jump", "go2", play=True)
    env = make_env("jump", "go2", num_envs=2, seed=0, cfg=cfg)
    yield env
    env.close()

