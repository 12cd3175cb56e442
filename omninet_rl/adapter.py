"""The stable import path of the rsl-rl-facing classes (``omninet_rl.rsl``): configs and checkpoints name them
as ``omninet_rl.adapter:EstimatorPPO`` / ``omninet_rl.adapter:EstimatorActorModel``, so this module re-exports
the package. New code imports from :mod:`omninet_rl.rsl`."""

from .rsl import (
    PPO_UPDATE_SHA256,
    RSL_RL_VERSION,
    EstimatorActorModel,
    EstimatorPPO,
    OmniNetRunner,
    OmniNetVecEnv,
    build_actor,
    load_actor,
    load_policy,
    make_metadata,
    upstream_update_hash,
)

__all__ = [
    "PPO_UPDATE_SHA256",
    "RSL_RL_VERSION",
    "EstimatorActorModel",
    "EstimatorPPO",
    "OmniNetRunner",
    "OmniNetVecEnv",
    "build_actor",
    "load_actor",
    "load_policy",
    "make_metadata",
    "upstream_update_hash",
]
