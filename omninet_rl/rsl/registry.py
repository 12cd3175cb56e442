"""Registry keys of the classes a training config names: configs and checkpoints store these keys, never an import
path, so moving a module breaks no checkpoint. :func:`resolve_cfg` turns keys into the classes rsl-rl builds."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

from rsl_rl.models import MLPModel

from omninet_rl.config import ACTOR_CLASS, ALGORITHM_CLASS, CRITIC_CLASS, SYMMETRY_FUNC
from omninet_rl.modules.symmetry import mirror_augment
from omninet_rl.rsl.actor import EstimatorActorModel
from omninet_rl.rsl.ppo import EstimatorPPO

CLASSES: dict[str, Callable[..., Any]] = {
    ALGORITHM_CLASS: EstimatorPPO,
    ACTOR_CLASS: EstimatorActorModel,
    CRITIC_CLASS: MLPModel,
    SYMMETRY_FUNC: mirror_augment,
}
"""Registry key -> the class or function it names."""

LEGACY_NAMES: dict[str, str] = {
    "omninet_rl.adapter:EstimatorPPO": ALGORITHM_CLASS,
    "omninet_rl.adapter:EstimatorActorModel": ACTOR_CLASS,
    "omninet_rl.symmetry:mirror_augment": SYMMETRY_FUNC,
    "rsl_rl.models:MLPModel": CRITIC_CLASS,
}
"""Import paths a checkpoint may store instead of a registry key -> that key (read, never written)."""

_KEYS = ("class_name", "data_augmentation_func")


def registry_key(name: str) -> str:
    """``name`` as a registry key (import paths of :data:`LEGACY_NAMES` mapped; other strings, such as rsl-rl's own
    simple class names like ``GaussianDistribution``, unchanged)."""
    return LEGACY_NAMES.get(name, name)


def resolve_cfg(cfg: Any) -> Any:
    """A deep copy of an rsl-rl config dict whose ``class_name`` / ``data_augmentation_func`` registry keys are
    replaced by the classes and functions they name (rsl-rl accepts callables there)."""
    if isinstance(cfg, dict):
        out = {}
        for k, v in cfg.items():
            key = registry_key(v) if k in _KEYS and isinstance(v, str) else None
            out[k] = CLASSES[key] if key in CLASSES else resolve_cfg(v)
        return out
    if isinstance(cfg, list):
        return [resolve_cfg(v) for v in cfg]
    return copy.deepcopy(cfg)


def canonical_cfg(cfg: Any) -> Any:
    """A deep copy of a stored config with the import paths of :data:`LEGACY_NAMES` replaced by registry keys (what
    is compared and stored again)."""
    if isinstance(cfg, dict):
        return {k: registry_key(v) if k in _KEYS and isinstance(v, str) else canonical_cfg(v) for k, v in cfg.items()}
    if isinstance(cfg, list):
        return [canonical_cfg(v) for v in cfg]
    return copy.deepcopy(cfg)


__all__ = ["CLASSES", "LEGACY_NAMES", "canonical_cfg", "registry_key", "resolve_cfg"]
