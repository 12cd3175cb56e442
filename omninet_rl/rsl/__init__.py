"""Everything that touches rsl-rl-lib (pinned 5.5.1) lives in this package: the boundary a new rsl-rl release
changes.

* :class:`OmniNetVecEnv` (``vecenv``) — the env as rsl-rl's ``VecEnv``.
* :class:`EstimatorActorModel` (``actor``) — ``MLPModel`` with the height estimator inside (eq. 1).
* :class:`EstimatorPPO` (``ppo``) — PPO with the β-weighted estimator loss (eq. 4), fused Adam, critic warm-up.
* :class:`OmniNetRunner` (``runner``) — ``OnPolicyRunner`` with atomic, checked checkpoints carrying metadata (robot,
  task, obs variant, obs layout, motor model, deployment info), export on every save, gloo on the CPU.

Design and its checks against rsl-rl-lib 5.5.1: ``docs/notes/design.md`` and ``docs/notes/sources.md``.
"""

from omninet_rl.rsl.actor import EstimatorActorModel
from omninet_rl.rsl.ppo import PPO_UPDATE_SHA256, RSL_RL_VERSION, EstimatorPPO, upstream_update_hash
from omninet_rl.rsl.runner import (
    OmniNetRunner,
    TrainingInterrupted,
    build_actor,
    load_actor,
    load_policy,
    make_metadata,
)
from omninet_rl.rsl.vecenv import OmniNetVecEnv

__all__ = [
    "PPO_UPDATE_SHA256",
    "RSL_RL_VERSION",
    "EstimatorActorModel",
    "EstimatorPPO",
    "OmniNetRunner",
    "OmniNetVecEnv",
    "TrainingInterrupted",
    "build_actor",
    "load_actor",
    "load_policy",
    "make_metadata",
    "upstream_update_hash",
]
