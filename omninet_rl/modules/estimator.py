"""The height estimator of OmniNet and its regression loss (paper Sec. II-B-3, eq. 1, 2, 4). Pure torch.

The estimator maps the flattened proprioceptive history o_t^H (20 frames x 46, oldest first = 920) to the
10 estimates [P_CoM = (z, x, y), H_feet (FL, FR, RL, RR), v (body lin-vel)]. Its loss lives here, in one place:

    L_reg = MSE(P_CoM) + MSE(H_feet) + MSE(v)            (eq. 4, each MSE a mean over its components)

The actor input is [selected estimates, o_t] (eq. 1); which estimates are selected is the observation variant
of the paper's ablation (Fig. 9), see :data:`OBS_VARIANTS`.
"""

from __future__ import annotations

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
