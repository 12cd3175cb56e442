"""Everything that touches rsl-rl-lib (pinned 5.5.1) lives in this one module.

* :class:`OmniNetVecEnv` — the env's gymnasium 5-tuple ``step`` seen as rsl-rl's ``(obs, rew, dones, extras)``.
* :class:`EstimatorActorModel` — rsl-rl ``MLPModel`` with the height estimator inside: actor input
  [estimates, o_t] (eq. 1), the estimate NOT detached, so the policy gradient reaches the estimator.
* :class:`EstimatorPPO` — PPO whose per-mini-batch loss is β·L_reg + (1−β)·L_policy (eq. 4); logs
  ``Loss/estimator``, ``Loss/estimator_com``, ``Loss/estimator_feet``, ``Loss/estimator_vel``.
* :class:`OmniNetRunner` — ``OnPolicyRunner`` with atomic checkpoints carrying metadata (robot, task, obs
  variant, obs layout, motor model, deployment info), checked on load, and an ONNX/TorchScript/JSON export on every save.

Design and its checks against rsl-rl-lib 5.5.1: ``docs/learner.md`` and ``docs/sources.md``.
"""

from __future__ import annotations

import copy
import hashlib
import inspect
import os
import traceback
import warnings
from pathlib import Path
from typing import Any, cast

import torch
from omninet_robots import DEFAULT_MOTOR
from rsl_rl.algorithms import PPO
from rsl_rl.env import VecEnv
from rsl_rl.models import MLPModel
from rsl_rl.modules import EmpiricalNormalization
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.utils import resolve_callable
from tensordict import TensorDict
from torch import nn

from .checkpoints import (
    CHECKPOINT_FORMAT,
    CHECKPOINT_KEY,
    CheckpointMismatchError,
    atomic_torch_save,
    atomic_write,
    check_metadata,
    read_checkpoint,
    to_plain,
)
from .config import TrainCfg
from .estimator import NUM_ESTIMATES, HeightEstimator, compose_actor_input, regression_loss
from .export import DeployPolicy, export_actor, to_onnx_bytes, to_torchscript_bytes

RSL_RL_VERSION = "5.5.1"
"""The rsl-rl-lib version :meth:`EstimatorPPO.update` was re-implemented from."""

PPO_UPDATE_SHA256 = "70ae0e38b5fc39e2"
"""First 16 hex digits of sha256(inspect.getsource(rsl_rl PPO.update)) in 5.5.1; a test guards it."""


def upstream_update_hash() -> str:
    """Hash of the installed rsl-rl ``PPO.update`` source (see :data:`PPO_UPDATE_SHA256`)."""
    return hashlib.sha256(inspect.getsource(PPO.update).encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------------------------------------------
# env adapter
# ---------------------------------------------------------------------------------------------------------------
class OmniNetVecEnv(VecEnv):
    """rsl-rl ``VecEnv`` view of an OmniNet env (5-tuple step, auto-reset inside step, fresh tensors).

    ``episode_length_buf`` is forwarded to the wrapped env, because the runner replaces it
    (``init_at_random_ep_len``) and the env must see the replacement.
    """

    def __init__(self, env: Any) -> None:
        self.env = env
        self.num_envs = int(env.num_envs)
        self.num_actions = int(env.num_actions)
        self.max_episode_length = int(env.max_episode_length)
        self.device = env.device
        self.cfg = env.cfg

    @property
    def episode_length_buf(self) -> torch.Tensor:  # type: ignore[override]
        return self.env.episode_length_buf

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        self.env.episode_length_buf = value

    def get_observations(self) -> TensorDict:
        return self.env.get_observations()

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        obs, reward, terminated, truncated, extras = self.env.step(actions)
        extras = dict(extras)
        extras["time_outs"] = truncated  # truncation only: PPO bootstraps r += γ·V(s)·time_outs
        return obs, reward, terminated | truncated, extras

    def reset(self) -> tuple[TensorDict, dict]:
        return self.env.reset()

    def deployment_info(self) -> dict | None:
        fn = getattr(self.env, "deployment_info", None)
        return cast("dict | None", fn()) if callable(fn) else None  # the env's optional deployment_info() -> dict

    def close(self) -> None:
        self.env.close()


# ---------------------------------------------------------------------------------------------------------------
# actor with the estimator inside
# ---------------------------------------------------------------------------------------------------------------
class EstimatorActorModel(MLPModel):
    """Gaussian MLP actor on p_t = [estimate[index], o_t] with the history estimator as a sub-module.

    The estimator (and its history normaliser) are parameters of the actor, so the single optimizer, the
    checkpoint's ``actor_state_dict``, gradient clipping, multi-GPU broadcast/all-reduce and export cover it.
    Each forward stores the estimate in :attr:`last_estimate` for :class:`EstimatorPPO`'s regression loss.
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
        """Estimator output [B, 10] for a batch of observations."""
        return self.estimator(self.history_normalizer(self.history(obs)))

    def get_latent(self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state: Any = None) -> torch.Tensor:
        proprio = super().get_latent(obs, masks, hidden_state)  # o_t, normalised
        est = self.estimate(obs)
        self.last_estimate = est
        return compose_actor_input(est, proprio, self.estimate_index if self.feeds_estimate else None)

    def estimator_loss(self, obs: TensorDict, estimate: torch.Tensor) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """L_reg (eq. 4) of ``estimate`` against the targets in ``obs``."""
        return regression_loss(estimate, self.target(obs))

    def update_normalization(self, obs: TensorDict) -> None:
        super().update_normalization(obs)
        if self.history_normalization:
            self.history_normalizer.update(self.history(obs))  # type: ignore[operator]

    def as_deploy(self) -> DeployPolicy:
        """Deterministic (policy [B,46], history [B,920]) -> (actions [B,12], estimates [B,10]) copy on CPU."""
        index = self.estimate_index.tolist() if self.feeds_estimate else []
        head = self.distribution.as_deterministic_output_module() if self.distribution is not None else nn.Identity()
        return DeployPolicy(
            obs_normalizer=copy.deepcopy(self.obs_normalizer),
            history_normalizer=copy.deepcopy(self.history_normalizer),
            estimator=copy.deepcopy(self.estimator),
            actor_mlp=copy.deepcopy(self.mlp),
            output_head=head,
            estimate_index=index,
        ).cpu().eval()

    def as_jit(self) -> nn.Module:
        return self.as_deploy()

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        return self.as_deploy()


# ---------------------------------------------------------------------------------------------------------------
# PPO with the β-weighted regression loss
# ---------------------------------------------------------------------------------------------------------------
class EstimatorPPO(PPO):
    """PPO with Loss = β·L_reg + (1−β)·L_policy per mini-batch (paper eq. 4); one Adam over everything.

    :meth:`update` re-implements rsl-rl 5.5.1 ``PPO.update`` (guarded by :data:`PPO_UPDATE_SHA256`) with the
    mini-batch loss factored into :meth:`compute_loss`. RND, symmetry and recurrent models are not supported.
    """

    actor: EstimatorActorModel

    def __init__(self, actor: MLPModel, critic: MLPModel, storage: Any, estimator_beta: float = 0.5,
                 fused_optimizer: bool = False, **kwargs: Any) -> None:
        if not isinstance(actor, EstimatorActorModel):
            raise TypeError(f"EstimatorPPO needs an EstimatorActorModel actor, got {type(actor).__name__}")
        if kwargs.get("rnd_cfg") or kwargs.get("symmetry_cfg"):
            raise ValueError("EstimatorPPO does not support rnd_cfg or symmetry_cfg")
        if actor.is_recurrent or critic.is_recurrent:
            raise ValueError("EstimatorPPO supports feed-forward models only")
        if not 0.0 <= estimator_beta <= 1.0:
            raise ValueError(f"estimator_beta must be in [0, 1], got {estimator_beta}")
        if upstream_update_hash() != PPO_UPDATE_SHA256:
            warnings.warn(
                f"rsl-rl PPO.update differs from {RSL_RL_VERSION} (hash {upstream_update_hash()}); "
                "EstimatorPPO.update is a re-implementation of that version — review it against the new one",
                stacklevel=2,
            )
        super().__init__(actor, critic, storage, **kwargs)
        self.estimator_beta = float(estimator_beta)
        if fused_optimizer and kwargs.get("optimizer", "adam") == "adam":  # same rule, one kernel per step
            params = list(self.actor.parameters()) + list(self.critic.parameters())
            self.optimizer = torch.optim.Adam(params, lr=self.learning_rate, fused=True)
        self.critic_warmup_updates = 0
        """Updates left that train only the value function (a critic fitted to a policy loaded without one)."""

    def set_policy_std(self, std: float) -> None:
        """Set the Gaussian policy's std (every action dimension)."""
        dist: Any = self.actor.distribution
        if dist is None:
            raise ValueError("the actor has no output distribution")
        with torch.no_grad():
            if hasattr(dist, "std_param"):
                dist.std_param.fill_(std)
            else:
                dist.log_std_param.fill_(float(torch.log(torch.tensor(std))))

    def set_learning_rate(self, lr: float) -> None:
        """Set the learning rate (the adaptive schedule continues from it)."""
        self.learning_rate = lr
        for group in self.optimizer.param_groups:
            group["lr"] = lr

    def get_policy(self) -> EstimatorActorModel:
        """The (uncompiled) actor; ``__init__`` checked it is an :class:`EstimatorActorModel`."""
        return cast(EstimatorActorModel, super().get_policy())

    def compute_loss(self, batch: Any, adapt_lr: bool = True) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Loss of one mini-batch and its parts (detached); adapts the lr from the KL when ``adapt_lr``."""
        if self.normalize_advantage_per_mini_batch:
            with torch.no_grad():
                batch.advantages = (batch.advantages - batch.advantages.mean()) / (batch.advantages.std() + 1e-8)
        with torch.amp.autocast(  # type: ignore[attr-defined]
            device_type=torch.device(self.device).type, enabled=self.use_mixed_precision, dtype=torch.bfloat16
        ):
            self.actor(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[0],
                       stochastic_output=True)
            estimate = self.actor.last_estimate
            assert estimate is not None
            actions_log_prob = self.actor.get_output_log_prob(batch.actions)
            values = self.critic(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[1])
            distribution_params = tuple(self.actor.output_distribution_params)
            entropy = self.actor.output_entropy

            if adapt_lr and self.desired_kl is not None and self.schedule == "adaptive" and not self.critic_warmup_updates:
                self._adapt_learning_rate(batch.old_distribution_params, distribution_params)

            ratio = torch.exp(actions_log_prob - torch.squeeze(batch.old_actions_log_prob))
            advantages = torch.squeeze(batch.advantages)
            surrogate = -advantages * ratio
            surrogate_clipped = -advantages * torch.clamp(ratio, 1.0 - self.clip_param, 1.0 + self.clip_param)
            surrogate_loss = torch.max(surrogate, surrogate_clipped).mean()

            if self.use_clipped_value_loss:
                value_clipped = batch.values + (values - batch.values).clamp(-self.clip_param, self.clip_param)
                value_loss = torch.max((values - batch.returns).pow(2), (value_clipped - batch.returns).pow(2)).mean()
            else:
                value_loss = (batch.returns - values).pow(2).mean()

            policy_loss = surrogate_loss + self.value_loss_coef * value_loss - self.entropy_coef * entropy.mean()
            reg_loss, terms = self.actor.estimator_loss(batch.observations, estimate)
            beta = self.estimator_beta
            loss = beta * reg_loss + (1.0 - beta) * policy_loss  # eq. 4
            if self.critic_warmup_updates > 0:  # the actor and estimator stay as loaded
                loss = self.value_loss_coef * value_loss

        stats = {
            "value": value_loss.detach(),
            "surrogate": surrogate_loss.detach(),
            "entropy": entropy.mean().detach(),
            "estimator": reg_loss.detach(),
            "estimator_com": terms["com"].detach(),
            "estimator_feet": terms["feet"].detach(),
            "estimator_vel": terms["vel"].detach(),
        }
        return loss, stats

    def _adapt_learning_rate(self, old_params: tuple[torch.Tensor, ...], new_params: tuple[torch.Tensor, ...]) -> None:
        """rsl-rl 5.5.1's KL-adaptive learning rate (decided on rank 0, broadcast to the others)."""
        with torch.inference_mode():
            kl_mean = torch.mean(self.actor.get_kl_divergence(old_params, new_params))
            if self.is_multi_gpu:
                torch.distributed.all_reduce(kl_mean, op=torch.distributed.ReduceOp.SUM)
                kl_mean /= self.gpu_world_size
            if self.gpu_global_rank == 0:
                if kl_mean > self.desired_kl * 2.0:
                    self.learning_rate = max(1e-5, self.learning_rate / 1.5)
                elif kl_mean < self.desired_kl / 2.0 and kl_mean > 0.0:
                    self.learning_rate = min(1e-2, self.learning_rate * 1.5)
            if self.is_multi_gpu:
                lr_tensor = torch.tensor(self.learning_rate, device=self.device)
                torch.distributed.broadcast(lr_tensor, src=0)
                self.learning_rate = lr_tensor.item()
            for param_group in self.optimizer.param_groups:
                param_group["lr"] = self.learning_rate

    def update(self) -> dict[str, float]:
        """Epochs x mini-batches of β-weighted PPO steps; returns the mean of every loss term."""
        sums: dict[str, float] = {}
        generator = self.storage.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs)
        for batch in generator:
            loss, stats = self.compute_loss(batch)
            self.optimizer.zero_grad()
            loss.backward()
            if self.is_multi_gpu:
                self.reduce_parameters()
            nn.utils.clip_grad_norm_(self.actor.parameters(), self.max_grad_norm)
            nn.utils.clip_grad_norm_(self.critic.parameters(), self.max_grad_norm)
            self.optimizer.step()
            for key, value in zip(stats, torch.stack(list(stats.values())).tolist()):  # one device sync
                sums[key] = sums.get(key, 0.0) + value

        obs = self.storage.observations.flatten(0, 1)
        self.actor.update_normalization(obs)
        self.critic.update_normalization(obs)

        num_updates = self.num_learning_epochs * self.num_mini_batches
        self.critic_warmup_updates = max(0, self.critic_warmup_updates - 1)
        self.storage.clear()
        return {key: value / num_updates for key, value in sums.items()}


# ---------------------------------------------------------------------------------------------------------------
# checkpoint metadata and env-free actor rebuild
# ---------------------------------------------------------------------------------------------------------------
def make_metadata(env: OmniNetVecEnv, cfg: TrainCfg, rsl_cfg: dict, obs: TensorDict) -> dict:
    """What a checkpoint must carry to be checked on load and exported without building an env."""
    env_cfg = env.cfg
    return {
        "format": CHECKPOINT_FORMAT,
        "robot": getattr(env_cfg, "robot", cfg.robot),
        "task": getattr(env_cfg, "task", cfg.task),
        "motor": getattr(env_cfg, "motor", DEFAULT_MOTOR),
        "obs_variant": cfg.obs_variant,
        "num_actions": env.num_actions,
        "obs_layout": {str(k): int(v.shape[-1]) for k, v in obs.items()},
        "obs_groups": to_plain(rsl_cfg["obs_groups"]),
        "actor_cfg": to_plain(rsl_cfg["actor"]),
        "train_cfg": cfg.to_dict(),
        "deployment_info": to_plain(env.deployment_info()),
        "versions": {"rsl_rl": RSL_RL_VERSION, "torch": str(torch.__version__)},
    }


def build_actor(metadata: dict) -> EstimatorActorModel:
    """Rebuild the (untrained) actor from checkpoint metadata alone, without an env."""
    obs = TensorDict({g: torch.zeros(1, d) for g, d in metadata["obs_layout"].items()}, batch_size=[1])
    actor_cls, actor_cfg = _resolve(metadata["actor_cfg"])
    return actor_cls(obs, copy.deepcopy(metadata["obs_groups"]), "actor", int(metadata["num_actions"]), **actor_cfg)


def _resolve(cfg: dict) -> tuple[Any, dict]:
    cfg = copy.deepcopy(cfg)
    return resolve_callable(cfg.pop("class_name")), cfg


def load_actor(path: str | os.PathLike) -> tuple[EstimatorActorModel, dict, dict]:
    """(actor with trained weights in eval mode, metadata, raw checkpoint) from a checkpoint file."""
    loaded = read_checkpoint(path)
    meta = loaded[CHECKPOINT_KEY]
    actor = build_actor(meta)
    try:
        actor.load_state_dict(loaded["actor_state_dict"])
    except RuntimeError as e:
        raise CheckpointMismatchError(f"checkpoint {path}: actor weights do not fit its own metadata: {e}") from e
    return actor.eval(), meta, loaded


def load_policy(path: str | os.PathLike, device: str | torch.device = "cpu") -> DeployPolicy:
    """Deterministic inference module from a checkpoint: (policy [B,46], history [B,920]) -> (actions, estimates).

    The same graph the ONNX/TorchScript exports contain, as a plain torch module (for evaluation and the
    controller); no env needed.
    """
    actor, _, _ = load_actor(path)
    return actor.as_deploy().to(device).eval()


# ---------------------------------------------------------------------------------------------------------------
# runner
# ---------------------------------------------------------------------------------------------------------------
class OmniNetRunner(OnPolicyRunner):
    """rsl-rl ``OnPolicyRunner`` that builds the OmniNet networks and loss from a :class:`TrainCfg`.

    Adds: atomic checkpoints with metadata, a checked :meth:`load` that continues at the iteration after the
    checkpoint's, and an export (``exported/policy.onnx``, ``policy.pt``, ``policy.json``) after every save.
    """

    alg: EstimatorPPO

    def __init__(self, env: Any, cfg: TrainCfg, log_dir: str | os.PathLike | None = None, device: str = "cpu",
                 export_on_save: bool = True) -> None:
        self.train_cfg = cfg
        vec_env = env if isinstance(env, VecEnv) else OmniNetVecEnv(env)
        super().__init__(vec_env, cfg.to_rsl_rl(), None if log_dir is None else str(log_dir), device)
        self.metadata = make_metadata(vec_env, cfg, self.cfg, vec_env.get_observations())  # type: ignore[arg-type]
        self.export_on_save = export_on_save
        self._last_export: tuple[str, int] | None = None
        self.add_git_repo_to_log(__file__)

    def _configure_multi_gpu(self) -> None:
        """rsl-rl's multi-GPU set-up, and on the CPU the same with gloo: ranks all-reduce their gradients over
        processes, so the distributed path runs (and is tested) without GPUs."""
        if int(os.getenv("WORLD_SIZE", "1")) <= 1 or str(self.device) != "cpu":
            super()._configure_multi_gpu()
            return
        self.gpu_world_size = int(os.environ["WORLD_SIZE"])
        self.is_distributed = True
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
        self.gpu_global_rank = int(os.getenv("RANK", "0"))
        if not (0 <= self.gpu_local_rank < self.gpu_world_size and 0 <= self.gpu_global_rank < self.gpu_world_size):
            raise ValueError(f"bad ranks RANK={self.gpu_global_rank} LOCAL_RANK={self.gpu_local_rank} "
                             f"WORLD_SIZE={self.gpu_world_size}")
        self.cfg["multi_gpu"] = {"global_rank": self.gpu_global_rank, "local_rank": self.gpu_local_rank,
                                 "world_size": self.gpu_world_size}
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="gloo", rank=self.gpu_global_rank,
                                                 world_size=self.gpu_world_size)

    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """rsl-rl's loop; zero iterations is a no-op (it would otherwise save a spurious checkpoint).

        The TensorBoard writer is flushed at the end, also on Ctrl-C (rsl-rl never closes it).
        """
        if num_learning_iterations <= 0:
            return
        try:
            super().learn(num_learning_iterations, init_at_random_ep_len)
        finally:
            if self.logger.writer is not None and hasattr(self.logger.writer, "flush"):
                self.logger.writer.flush()

    def save(self, path: str, infos: dict | None = None) -> None:
        """Atomic checkpoint (+ metadata), upload if W&B, then export next to it."""
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        saved["infos"] = infos
        saved[CHECKPOINT_KEY] = self.metadata
        atomic_torch_save(saved, path)
        self.logger.save_model(path, self.current_learning_iteration)
        out_dir = Path(path).parent / "exported"
        key = (str(out_dir), self.current_learning_iteration)
        if self.export_on_save and key != self._last_export:  # rsl-rl saves the last iteration twice at times
            try:
                export_actor(self.alg.get_policy(), self.metadata, out_dir,
                             iteration=self.current_learning_iteration, checkpoint=Path(path).name)
                self._last_export = key
            except Exception:  # an export bug must not kill a long training run; the checkpoint is safe
                warnings.warn(f"export after saving {path} failed:\n{traceback.format_exc()}", stacklevel=2)

    def export_policy_to_jit(self, path: str, filename: str = "policy.pt") -> None:
        """rsl-rl's hook, writing this package's TorchScript (policy, history) -> (actions, estimates)."""
        model = self.alg.get_policy().as_deploy()
        data = to_torchscript_bytes(model)
        atomic_write(Path(path) / filename, lambda f: f.write(data))

    def export_policy_to_onnx(self, path: str, filename: str = "policy.onnx", verbose: bool = False) -> None:
        """rsl-rl's hook, writing this package's single-file, dynamic-batch ONNX."""
        data = to_onnx_bytes(self.alg.get_policy().as_deploy())
        atomic_write(Path(path) / filename, lambda f: f.write(data))

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True,
             map_location: str | None = None, allow_motor_change: bool = False) -> dict:
        """Load a checked checkpoint; training continues at the iteration after the saved one. A checkpoint of
        another motor model is refused unless ``allow_motor_change`` (fine-tuning onto this motor model)."""
        loaded = read_checkpoint(path, map_location=map_location or self.device)
        check_metadata(loaded[CHECKPOINT_KEY], self.metadata, path, allow_motor_change=allow_motor_change)
        if "optimizer_state_dict" not in loaded:  # a weights-only checkpoint: fresh Adam at the saved rate
            load_cfg = {**(load_cfg or {"actor": True, "critic": True, "iteration": True}), "optimizer": False}
            if loaded.get("learning_rate"):
                self.alg.set_learning_rate(float(loaded["learning_rate"]))
        try:
            load_iteration = self.alg.load(loaded, load_cfg, strict)
        except (RuntimeError, ValueError, KeyError) as e:
            raise CheckpointMismatchError(f"checkpoint {path} does not fit this run's networks: {e}") from e
        if load_iteration:
            self.current_learning_iteration = int(loaded["iter"]) + 1
        return loaded["infos"]
