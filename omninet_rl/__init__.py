"""OmniNet learner: height estimator + β-weighted PPO on rsl-rl-lib 5.5.1, checkpoints, export.

Light to import: the rsl-rl-facing names (``OmniNetRunner`` and friends, from :mod:`omninet_rl.rsl`) load on
first access, so :mod:`omninet_rl.modules.estimator` and :mod:`omninet_rl.config` work without importing rsl_rl.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from omninet_rl.config import AlgorithmCfg, NetworkCfg, TrainCfg, make_train_cfg
from omninet_rl.modules.estimator import ESTIMATE_NAMES, OBS_VARIANTS, HeightEstimator, regression_loss

if TYPE_CHECKING:  # loaded on first access (below), so the config and the estimator import without rsl-rl
    from omninet_rl.rsl import EstimatorActorModel, EstimatorPPO, OmniNetRunner, OmniNetVecEnv, load_policy

_RSL_NAMES = ("EstimatorActorModel", "EstimatorPPO", "OmniNetRunner", "OmniNetVecEnv", "load_policy")

__all__ = [
    "ESTIMATE_NAMES",
    "OBS_VARIANTS",
    "AlgorithmCfg",
    "EstimatorActorModel",
    "EstimatorPPO",
    "HeightEstimator",
    "NetworkCfg",
    "OmniNetRunner",
    "OmniNetVecEnv",
    "TrainCfg",
    "load_policy",
    "make_train_cfg",
    "regression_loss",
]


def __getattr__(name: str) -> Any:
    if name in _RSL_NAMES:
        from omninet_rl import rsl

        return getattr(rsl, name)
    raise AttributeError(f"module 'omninet_rl' has no attribute {name!r}")
