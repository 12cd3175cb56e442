"""Checkpoints name their classes by registry key; every checkpoint shipped or committed still loads."""

from pathlib import Path

import pytest
import torch

from omninet_rl.config import make_train_cfg
from omninet_rl.rsl.registry import CLASSES, LEGACY_NAMES, canonical_cfg, registry_key, resolve_cfg
from omninet_rl.rsl.runner import load_actor

ROOT = Path(__file__).resolve().parents[3]
CHECKPOINTS = sorted([*ROOT.glob("robots/*/policies/*.pt"), *ROOT.glob("checkpoints/*.pt")])


def _class_names(cfg):
    if isinstance(cfg, dict):
        for k, v in cfg.items():
            if k in ("class_name", "data_augmentation_func") and isinstance(v, str):
                yield v
            else:
                yield from _class_names(v)


def test_the_rsl_config_names_registry_keys_not_import_paths():
    cfg = make_train_cfg("cpu")
    cfg.algorithm.symmetry = True
    names = set(_class_names(cfg.to_rsl_rl()))
    assert names and not any(":" in n for n in names)
    assert names - {"GaussianDistribution"} <= set(CLASSES)
    resolved = resolve_cfg(cfg.to_rsl_rl())
    assert resolved["algorithm"]["class_name"] is CLASSES["omninet.EstimatorPPO"]
    assert callable(resolved["algorithm"]["symmetry_cfg"]["data_augmentation_func"])


def test_older_import_paths_map_to_todays_keys():
    for old, key in LEGACY_NAMES.items():
        assert registry_key(old) == key and key in CLASSES
    assert canonical_cfg({"a": [{"class_name": "omninet_rl.adapter:EstimatorPPO"}]}) == {
        "a": [{"class_name": "omninet.EstimatorPPO"}]}


@pytest.mark.parametrize("path", CHECKPOINTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_shipped_and_committed_checkpoint_loads(path):
    actor, meta, _ = load_actor(path)
    assert not any(":" in n for n in _class_names(meta["actor_cfg"]))
    out = actor.as_deploy()(torch.zeros(1, 46), torch.zeros(1, 920))
    assert torch.isfinite(out[0]).all()
