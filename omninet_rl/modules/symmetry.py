"""Left/right mirror symmetry of the OmniNet observations and actions, for rsl-rl's ``Symmetry`` extension.

A quadruped mirrored in its sagittal plane (y -> -y) is again a valid state: its left legs are the old right legs,
hip abduction angles change sign, thigh and calf angles do not; velocities along y and rotations about x and z
change sign. :func:`mirror_augment` is the ``data_augmentation_func`` of rsl-rl's symmetry data augmentation
(``AlgorithmCfg.symmetry``): every PPO mini-batch gets its mirrored copy, so each simulated step trains on two
samples (Mittal et al., ICRA 2024). The maps follow the layouts of ``omninet_gym.mdp.observations`` and the joint
order of ``omninet_robots.spec`` (FL, FR, RL, RR x hip, thigh, calf), the same for every robot.
"""

from __future__ import annotations

from typing import Any, cast

import torch
from tensordict import TensorDict

from omninet_gym.config import ObservationsCfg
from omninet_gym.mdp.observations import ESTIMATE_LAYOUT, POLICY_DIM, POLICY_LAYOUT, layout_slices

LEG_SWAP = (1, 0, 3, 2)
"""The mirror image of leg FL, FR, RL, RR is leg FR, FL, RR, RL."""


def _joint_perm_and_sign() -> tuple[list[int], list[float]]:
    perm = [3 * LEG_SWAP[leg] + part for leg in range(4) for part in range(3)]
    sign = [-1.0 if part == 0 else 1.0 for _ in range(4) for part in range(3)]  # hip abduction flips
    return perm, sign


def _layout_map(layout: tuple[tuple, ...],
                per_name: dict[str, tuple[list[int], list[float]]]) -> tuple[list[int], list[float]]:
    """Source column and sign of every column of a mirrored vector in ``layout``."""
    perm: list[int] = []
    sign: list[float] = []
    for name, (start, stop) in layout_slices(layout).items():
        p, s = per_name.get(name, (list(range(stop - start)), [1.0] * (stop - start)))
        perm += [start + i for i in p]
        sign += s
    return perm, sign


JOINTS = _joint_perm_and_sign()
POLICY_MAP = _layout_map(POLICY_LAYOUT, {
    "base_ang_vel": ([0, 1, 2], [-1.0, 1.0, -1.0]),  # an axial vector: x and z flip under y -> -y
    "projected_gravity": ([0, 1, 2], [1.0, -1.0, 1.0]),
    "lin_vel_cmd": ([0, 1], [1.0, -1.0]),
    "yaw_rate_cmd": ([0], [-1.0]),
    "joint_pos_rel": JOINTS,  # offsets from a mirror-symmetric default pose
    "joint_vel": JOINTS,
    "last_action": JOINTS,
})
"""Mirror map of o_t (46): column sources and signs."""
ESTIMATE_MAP = _layout_map(ESTIMATE_LAYOUT, {
    "base_xy": ([0, 1], [1.0, -1.0]),
    "foot_height": (list(LEG_SWAP), [1.0] * 4),
    "base_lin_vel_b": ([0, 1, 2], [1.0, -1.0, 1.0]),
})
"""Mirror map of the estimator target (10)."""


def _apply(x: torch.Tensor, mapping: tuple[list[int], list[float]]) -> torch.Tensor:
    perm, sign = mapping
    return x[..., perm] * torch.tensor(sign, dtype=x.dtype, device=x.device)


def mirror_policy(x: torch.Tensor) -> torch.Tensor:
    """Mirror o_t (..., 46)."""
    return _apply(x, POLICY_MAP)


def mirror_history(x: torch.Tensor) -> torch.Tensor:
    """Mirror the flattened history (..., H * 46), frame by frame."""
    frames = x.reshape(*x.shape[:-1], -1, POLICY_DIM)
    return mirror_policy(frames).reshape(x.shape)


def mirror_estimate(x: torch.Tensor) -> torch.Tensor:
    """Mirror an estimator target or estimate (..., 10)."""
    return _apply(x, ESTIMATE_MAP)


def mirror_height_scan(x: torch.Tensor, scan_size: tuple[int, int] = ObservationsCfg().scan_size) -> torch.Tensor:
    """Mirror the height scan (..., nx * ny), x-major with y symmetric about the base: flip the y index."""
    nx, ny = scan_size
    if x.shape[-1] != nx * ny:
        raise ValueError(f"height scan has {x.shape[-1]} points, the mirror expects {nx} x {ny}")
    return x.reshape(*x.shape[:-1], nx, ny).flip(-1).reshape(x.shape)


def mirror_actions(a: torch.Tensor) -> torch.Tensor:
    """Mirror joint-offset actions (..., 12)."""
    return _apply(a, JOINTS)


GROUP_MIRRORS = {"policy": mirror_policy, "history": mirror_history, "estimator_target": mirror_estimate,
                 "height_scan": mirror_height_scan}
"""Mirror of each observation group of the OmniNet envs."""


def mirror_obs(obs: TensorDict) -> TensorDict:
    """The mirrored observation groups (every group must have a mirror)."""
    unknown = [k for k in obs.keys() if k not in GROUP_MIRRORS]
    if unknown:
        raise ValueError(f"no mirror for observation groups {unknown}; known: {list(GROUP_MIRRORS)}")
    return TensorDict({k: GROUP_MIRRORS[k](v) for k, v in obs.items()}, batch_size=obs.batch_size, device=obs.device)


def mirror_augment(env: Any = None, obs: TensorDict | None = None,
                   actions: torch.Tensor | None = None) -> tuple[TensorDict | None, torch.Tensor | None]:
    """rsl-rl's ``data_augmentation_func``: [originals, mirrored] along the batch for whichever is given."""
    obs_aug = None if obs is None else cast(TensorDict, torch.cat([obs, mirror_obs(obs)], dim=0))  # type: ignore[arg-type]
    act_aug = None if actions is None else torch.cat([actions, mirror_actions(actions)], dim=0)
    return obs_aug, act_aug


__all__ = ["GROUP_MIRRORS", "mirror_actions", "mirror_augment", "mirror_estimate", "mirror_height_scan",
           "mirror_history", "mirror_obs", "mirror_policy"]
