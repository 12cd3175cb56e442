"""The deployable policy: the inference graph every export and every evaluation runs,
``(policy [B, 46], history [B, 920]) -> (actions [B, 12], estimates [B, 10])``. Pure torch."""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import torch
from torch import nn

from omninet_rl.modules.estimator import compose_actor_input


def _in_features(net: nn.Sequential, name: str) -> int:
    """Input width of ``net``, an MLP whose first layer is an ``nn.Linear``."""
    first = net[0]
    if not isinstance(first, nn.Linear):
        raise TypeError(f"{name} must start with an nn.Linear layer, got {type(first).__name__}")
    return int(first.in_features)


class DeployPolicy(nn.Module):
    """Inference graph: estimator on the normalised history, actor MLP on [estimate[index], normalised o_t]."""

    if TYPE_CHECKING:  # for the type checker only: torch.jit.script rejects the string annotation that
        # `from __future__ import annotations` would leave in __annotations__ ('Unknown type annotation')
        estimate_index: torch.Tensor  # registered buffer, long [number of estimates fed to the actor]

    def __init__(
        self,
        obs_normalizer: nn.Module,
        history_normalizer: nn.Module,
        estimator: nn.Module,
        actor_mlp: nn.Sequential,
        output_head: nn.Module,
        estimate_index: list[int],
    ) -> None:
        super().__init__()
        self.obs_normalizer = obs_normalizer
        self.history_normalizer = history_normalizer
        self.estimator = estimator
        self.actor_mlp = actor_mlp
        self.output_head = output_head
        self.use_estimate = len(estimate_index) > 0
        self.register_buffer("estimate_index", torch.tensor(estimate_index, dtype=torch.long))
        self.policy_dim = _in_features(actor_mlp, "actor_mlp") - len(estimate_index)
        dim = getattr(estimator, "input_dim", None)  # HeightEstimator and OwnHeightEstimator carry it
        self.history_dim = int(dim) if dim is not None else _in_features(cast(nn.Sequential, estimator), "estimator")

    def forward(self, policy: torch.Tensor, history: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        estimates = self.estimator(self.history_normalizer(history))
        proprio = self.obs_normalizer(policy)
        index = self.estimate_index if self.use_estimate else None
        actions = self.output_head(self.actor_mlp(compose_actor_input(estimates, proprio, index)))
        return actions, estimates

    def dummy_inputs(self, batch: int = 2) -> tuple[torch.Tensor, torch.Tensor]:
        """Zero inputs of the right shapes (batch 2 so the exporter does not specialise a size-1 batch)."""
        return torch.zeros(batch, self.policy_dim), torch.zeros(batch, self.history_dim)


__all__ = ["DeployPolicy"]
