"""The height estimator of OmniNet and its regression loss (paper Sec. II-B-3, eq. 1, 2, 4). Pure torch.

The estimator maps the flattened proprioceptive history o_t^H (20 frames x 46, oldest first = 920) to the
10 estimates [P_CoM = (z, x, y), H_feet (FL, FR, RL, RR), v (body lin-vel)]. Its loss lives here, in one place:

    L_reg = MSE(P_CoM) + MSE(H_feet) + MSE(v)            (eq. 4, each MSE a mean over its components)

The actor input is [selected estimates, o_t] (eq. 1); which estimates are selected is the observation variant
of the paper's ablation (Fig. 9), see :data:`OBS_VARIANTS`.
"""

from __future__ import annotations

import copy

import torch
import torch.nn.functional as F
from torch import nn

ESTIMATE_TERMS: dict[str, tuple[int, int]] = {"com": (0, 3), "feet": (3, 7), "vel": (7, 10)}
"""Slices [start, stop) of the three estimate blocks inside the 10-vector (paper eq. 2: P_CoM = {z, x, y})."""

ESTIMATE_NAMES: tuple[str, ...] = (
    "base_z",
    "base_x",
    "base_y",
    "foot_z_FL",
    "foot_z_FR",
    "foot_z_RL",
    "foot_z_RR",
    "lin_vel_x",
    "lin_vel_y",
    "lin_vel_z",
)
"""Name of each estimate channel, in output order (the env's ``estimator_target`` order)."""

NUM_ESTIMATES = len(ESTIMATE_NAMES)

OBS_VARIANTS: dict[str, tuple[str, ...]] = {
    "ours": ("com", "feet", "vel"),
    "no-vel": ("com", "feet"),
    "only-vel": ("vel",),
    "pure-ppo": (),
}
"""Paper Fig. 9: which estimate blocks enter the actor. The estimator always predicts all 10 (so deployment and
the trot/jump switch, which needs h_est, see the same outputs); only the actor input changes."""


def estimate_index(variant: str) -> list[int]:
    """Channels of the estimate fed to the actor for an observation variant, in estimate order."""
    if variant not in OBS_VARIANTS:
        raise ValueError(f"unknown obs variant {variant!r}; valid variants: {list(OBS_VARIANTS)}")
    out: list[int] = []
    for term in OBS_VARIANTS[variant]:
        start, stop = ESTIMATE_TERMS[term]
        out.extend(range(start, stop))
    return out


def _activation(name: str) -> nn.Module:
    acts = {"relu": nn.ReLU, "elu": nn.ELU, "tanh": nn.Tanh, "identity": nn.Identity}
    if name not in acts:
        raise ValueError(f"unknown activation {name!r}; valid: {list(acts)}")
    return acts[name]()


class HeightEstimator(nn.Sequential):
    """MLP history(920) -> [258, 128] (ReLU) -> 10, with a linear head (docs/notes/sources.md §S11 #9: no Tanh
    bound)."""

    def __init__(
        self,
        input_dim: int = 920,
        output_dim: int = NUM_ESTIMATES,
        hidden_dims: tuple[int, ...] | list[int] = (258, 128),
        activation: str = "relu",
    ) -> None:
        layers: list[nn.Module] = []
        last = input_dim
        for h in hidden_dims:
            layers += [nn.Linear(last, h), _activation(activation)]
            last = h
        layers.append(nn.Linear(last, output_dim))
        super().__init__(*layers)
        self.input_dim = input_dim
        self.output_dim = output_dim


class OwnHeightEstimator(nn.Module):
    """The 10 estimates with the base height (channel 0, ``base_z``) from a network of its own.

    ``main`` predicts the 10 estimates and ``height`` (the same MLP shape, one output) the base height, which
    replaces ``main``'s channel 0. Built by :meth:`from_estimator`, the height network starts as a copy of the
    estimator (its hidden layers and its channel-0 row), so the output is unchanged at that moment.

    Shape: history [B, input_dim] -> estimates [B, 10].
    """

    def __init__(self, main: HeightEstimator, height: HeightEstimator) -> None:
        super().__init__()
        if height.output_dim != 1 or height.input_dim != main.input_dim:
            raise ValueError(f"the height network must map {main.input_dim} inputs to 1 output, got "
                             f"{height.input_dim} -> {height.output_dim}")
        self.main = main
        self.height = height
        self.input_dim = main.input_dim
        self.output_dim = main.output_dim

    @staticmethod
    def height_copy(estimator: HeightEstimator) -> HeightEstimator:
        """A one-output copy of ``estimator``: its hidden layers, and its channel-0 row as the output layer."""
        height = copy.deepcopy(estimator)
        last = height[-1]
        if not isinstance(last, nn.Linear):
            raise TypeError(f"the estimator must end in an nn.Linear layer, got {type(last).__name__}")
        head = nn.Linear(last.in_features, 1)
        with torch.no_grad():
            head.weight.copy_(last.weight[:1])
            head.bias.copy_(last.bias[:1])
        height[-1] = head
        height.output_dim = 1
        return height

    @staticmethod
    def combine(height: torch.Tensor, estimates: torch.Tensor) -> torch.Tensor:
        """The 10 estimates with channel 0 taken from ``height`` [B, 1]."""
        return torch.cat([height, estimates[..., 1:]], dim=-1)

    def forward(self, history: torch.Tensor) -> torch.Tensor:
        return self.combine(self.height(history), self.main(history))


def regression_loss(estimate: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """L_reg of eq. 4: the sum of the three block MSEs; also returns each block's MSE (for logging).

    Computed in float32 even under bf16 autocast, so the logged terms are comparable across precisions.
    """
    if estimate.shape != target.shape or estimate.shape[-1] != NUM_ESTIMATES:
        raise ValueError(f"estimate {tuple(estimate.shape)} and target {tuple(target.shape)} must both be [B, 10]")
    terms = {
        name: F.mse_loss(estimate[..., a:b].float(), target[..., a:b].float())
        for name, (a, b) in ESTIMATE_TERMS.items()
    }
    return terms["com"] + terms["feet"] + terms["vel"], terms


def compose_actor_input(estimate: torch.Tensor, proprio: torch.Tensor, index: torch.Tensor | None) -> torch.Tensor:
    """p_t = [selected estimates, o_t] (eq. 1); ``index`` None means the estimate is not used (pure PPO).

    The estimate is NOT detached: the policy gradient reaches the estimator through it (paper Sec. II-B-3).
    """
    if index is None:
        return proprio
    return torch.cat([estimate.index_select(-1, index), proprio], dim=-1)
