"""The estimator network, its loss and the ablation variants (pure torch; no rsl-rl)."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F
from torch import nn

from omninet_rl.modules.estimator import (
    ESTIMATE_NAMES,
    OBS_VARIANTS,
    HeightEstimator,
    compose_actor_input,
    estimate_index,
    regression_loss,
)


def test_estimator_shape_matches_paper():
    est = HeightEstimator()
    linears = [m for m in est if isinstance(m, nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linears] == [(920, 258), (258, 128), (128, 10)]
    assert [type(m) for m in est][1::2][:2] == [nn.ReLU, nn.ReLU]
    assert isinstance(est[-1], nn.Linear)  # linear head: estimates are not bounded
    assert est(torch.randn(5, 920)).shape == (5, 10)
    assert len(ESTIMATE_NAMES) == 10 and ESTIMATE_NAMES[0] == "base_z"


def test_regression_loss_is_sum_of_three_block_mses():
    est, tgt = torch.randn(64, 10), torch.randn(64, 10)
    total, terms = regression_loss(est, tgt)
    expected = {
        "com": F.mse_loss(est[:, 0:3], tgt[:, 0:3]),
        "feet": F.mse_loss(est[:, 3:7], tgt[:, 3:7]),
        "vel": F.mse_loss(est[:, 7:10], tgt[:, 7:10]),
    }
    for key, value in expected.items():
        torch.testing.assert_close(terms[key], value)
    torch.testing.assert_close(total, sum(expected.values()))
    assert regression_loss(tgt, tgt)[0] == 0
    with pytest.raises(ValueError, match=r"\[B, 10\]"):
        regression_loss(torch.zeros(3, 9), torch.zeros(3, 9))


@pytest.mark.parametrize(
    ("variant", "index", "actor_dim"),
    [("ours", list(range(10)), 56), ("no-vel", list(range(7)), 53), ("only-vel", [7, 8, 9], 49), ("pure-ppo", [], 46)],
)
def test_variants_select_estimate_blocks(variant, index, actor_dim):
    assert estimate_index(variant) == index
    est, proprio = torch.randn(4, 10), torch.randn(4, 46)
    idx = torch.tensor(index, dtype=torch.long) if index else None
    p = compose_actor_input(est, proprio, idx)
    assert p.shape == (4, actor_dim)
    torch.testing.assert_close(p[:, len(index):], proprio)  # eq. 1: estimates first, then o_t
    if index:
        torch.testing.assert_close(p[:, : len(index)], est[:, index])


def test_unknown_variant_lists_valid_ones():
    with pytest.raises(ValueError, match="ours"):
        estimate_index("nope")
    assert set(OBS_VARIANTS) == {"ours", "no-vel", "only-vel", "pure-ppo"}


def test_estimate_is_not_detached_in_actor_input():
    est = torch.randn(3, 10, requires_grad=True)
    compose_actor_input(est, torch.randn(3, 46), torch.arange(10)).sum().backward()
    assert est.grad is not None and torch.all(est.grad == 1)
