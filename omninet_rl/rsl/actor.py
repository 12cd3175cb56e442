"""The actor: rsl-rl's ``MLPModel`` with the height estimator inside (paper eq. 1: actor input [estimates, o_t],
the estimate not detached, so the policy gradient reaches the estimator)."""

from __future__ import annotations

import copy
from typing import Any

import torch
from rsl_rl.models import MLPModel
from rsl_rl.modules import EmpiricalNormalization
from tensordict import TensorDict
from torch import nn

from omninet_rl.modules.estimator import (
    NUM_ESTIMATES,
    HeightEstimator,
    OwnHeightEstimator,
    compose_actor_input,
    regression_loss,
)
from omninet_rl.modules.policy import DeployPolicy


# ---------------------------------------------------------------------------------------------------------------
# actor with the estimator inside
# ---------------------------------------------------------------------------------------------------------------
class EstimatorActorModel(MLPModel):
    """Gaussian MLP actor on p_t = [estimate[index], o_t] with the history estimator as a sub-module.

    The estimator (and its history normaliser) are parameters of the actor, so the single optimizer, the
    checkpoint's ``actor_state_dict``, gradient clipping, multi-GPU broadcast/all-reduce and export cover it.
    Each forward stores the estimate in :attr:`last_estimate` for :class:`EstimatorPPO`'s regression loss.

    With a height network of its own (:meth:`attach_height_network`, ``height_network=True``) the base height comes
    from :attr:`height_estimator` (:class:`OwnHeightEstimator`) and enters the actor detached: only L_reg trains it.
    """

    estimate_index: torch.Tensor  # registered buffer (non-persistent), long [num_actor_estimates]

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] = (512, 256, 128),
        activation: str = "elu",
        obs_normalization: bool = False,
        distribution_cfg: dict | None = None,
        estimator_hidden_dims: tuple[int, ...] | list[int] = (258, 128),
        estimator_activation: str = "relu",
        history_normalization: bool = False,
        estimate_index: list[int] | None = None,
        obs_variant: str = "ours",
        estimator_obs_set: str = "estimator",
        estimator_target_set: str = "estimator_target",
        height_network: bool = False,
    ) -> None:
        if estimator_obs_set not in obs_groups or estimator_target_set not in obs_groups:
            raise ValueError(f"obs_groups needs the sets {estimator_obs_set!r} and {estimator_target_set!r}")
        self.history_groups = list(obs_groups[estimator_obs_set])
        self.target_groups = list(obs_groups[estimator_target_set])
        self.history_dim = sum(int(obs[g].shape[-1]) for g in self.history_groups)
        target_dim = sum(int(obs[g].shape[-1]) for g in self.target_groups)
        if target_dim != NUM_ESTIMATES:
            raise ValueError(f"estimator target groups {self.target_groups} have {target_dim} dims, need 10")
        index = list(range(NUM_ESTIMATES)) if estimate_index is None else [int(i) for i in estimate_index]
        if any(i < 0 or i >= NUM_ESTIMATES for i in index):
            raise ValueError(f"estimate_index {index} out of range 0..9")
        self.num_actor_estimates = len(index)  # read by _get_latent_dim during super().__init__
        self.obs_variant = obs_variant
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation, obs_normalization,
                         distribution_cfg)
        self.estimator = HeightEstimator(self.history_dim, NUM_ESTIMATES, estimator_hidden_dims, estimator_activation)
        self.history_normalization = history_normalization
        self.history_normalizer: nn.Module = (
            EmpiricalNormalization(self.history_dim) if history_normalization else nn.Identity()
        )
        self.register_buffer("estimate_index", torch.tensor(index, dtype=torch.long), persistent=False)
        self.last_estimate: torch.Tensor | None = None
        self.height_estimator: HeightEstimator | None = None
        """The base height's own network (None: the estimator's channel 0 is the base height, as in the paper)."""
        if height_network:  # the env-free rebuild of a checkpoint that has one (no optimizer: in training it is
            # attached through EstimatorPPO.enable_height_network, which puts its parameters last in the optimizer)
            self.attach_height_network()

    def attach_height_network(self) -> list[nn.Parameter]:
        """Give the base height a network of its own, a copy of the estimator (the output is unchanged now).

        Returns:
            The new parameters (for the optimizer).

        Raises:
            ValueError: the actor already has one.
        """
        if self.height_estimator is not None:
            raise ValueError("the actor already has a height network of its own")
        device = next(self.estimator.parameters()).device
        self.height_estimator = OwnHeightEstimator.height_copy(self.estimator).to(device)
        return list(self.height_estimator.parameters())

    def estimator_parameters(self) -> list[nn.Parameter]:
        """The estimator's parameters, the height network's after them."""
        own = [] if self.height_estimator is None else list(self.height_estimator.parameters())
        return [*self.estimator.parameters(), *own]

    def _get_latent_dim(self) -> int:
        return self.num_actor_estimates + self.obs_dim  # 10 + 46 = 56 for "ours"

    @property
    def feeds_estimate(self) -> bool:
        """Whether the estimate reaches the actor MLP (False for the pure-PPO ablation)."""
        return self.num_actor_estimates > 0

    def history(self, obs: TensorDict) -> torch.Tensor:
        """The estimator input (concatenated history groups)."""
        return torch.cat([obs[g] for g in self.history_groups], dim=-1)

    def target(self, obs: TensorDict) -> torch.Tensor:
        """The ground-truth estimate (concatenated target groups)."""
        return torch.cat([obs[g] for g in self.target_groups], dim=-1)

    def estimate(self, obs: TensorDict) -> torch.Tensor:
        """Estimator output [B, 10] for a batch of observations (channel 0 from the height network, if any)."""
        history = self.history_normalizer(self.history(obs))
        est = self.estimator(history)
        if self.height_estimator is None:
            return est
        return OwnHeightEstimator.combine(self.height_estimator(history), est)

    def get_latent(self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state: Any = None) -> torch.Tensor:
        proprio = super().get_latent(obs, masks, hidden_state)  # o_t, normalised
        est = self.estimate(obs)
        self.last_estimate = est
        if self.height_estimator is not None:  # the policy gradient stops at the height network's output
            est = torch.cat([est[..., :1].detach(), est[..., 1:]], dim=-1)
        return compose_actor_input(est, proprio, self.estimate_index if self.feeds_estimate else None)

    def estimator_loss(self, obs: TensorDict, estimate: torch.Tensor) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """L_reg (eq. 4) of ``estimate`` against the targets in ``obs``."""
        return regression_loss(estimate, self.target(obs))

    def update_normalization(self, obs: TensorDict) -> None:
        super().update_normalization(obs)
        self.update_history_normalization(obs)

    def update_history_normalization(self, obs: TensorDict) -> None:
        """Update the estimator's input normaliser alone (the estimator refit leaves the policy's as it is)."""
        if self.history_normalization:
            self.history_normalizer.update(self.history(obs))  # type: ignore[operator]

    def as_deploy(self) -> DeployPolicy:
        """Deterministic (policy [B,46], history [B,920]) -> (actions [B,12], estimates [B,10]) copy on CPU."""
        index = self.estimate_index.tolist() if self.feeds_estimate else []
        head = self.distribution.as_deterministic_output_module() if self.distribution is not None else nn.Identity()
        return DeployPolicy(
            obs_normalizer=copy.deepcopy(self.obs_normalizer),
            history_normalizer=copy.deepcopy(self.history_normalizer),
            estimator=copy.deepcopy(self.estimator if self.height_estimator is None
                                    else OwnHeightEstimator(self.estimator, self.height_estimator)),
            actor_mlp=copy.deepcopy(self.mlp),
            output_head=head,
            estimate_index=index,
        ).cpu().eval()

    def as_jit(self) -> nn.Module:
        return self.as_deploy()

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        return self.as_deploy()
