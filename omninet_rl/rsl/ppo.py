"""PPO whose per-mini-batch loss is β·L_reg + (1−β)·L_policy (paper eq. 4); the only re-implemented part of
rsl-rl, guarded by a hash of the upstream ``PPO.update`` it follows."""

from __future__ import annotations

import hashlib
import inspect
import math
import warnings
from typing import Any, cast

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.models import MLPModel
from torch import nn

from omninet_rl.rsl.actor import EstimatorActorModel

RSL_RL_VERSION = "5.5.1"
"""The rsl-rl-lib version whose ``PPO.update`` :meth:`EstimatorPPO.update` re-implements."""

PPO_UPDATE_SHA256 = "70ae0e38b5fc39e2"
"""First 16 hex digits of sha256(inspect.getsource(rsl_rl PPO.update)) in 5.5.1; a test guards it."""


ESTIMATOR_GROUP = "estimator"
"""Name of the optimizer parameter group holding the estimator when it has its own learning rate."""

HEIGHT_GROUP = "height_estimator"
"""Name of the optimizer parameter group holding the base height's own network when it has its own learning rate."""


def upstream_update_hash() -> str:
    """Hash of the installed rsl-rl ``PPO.update`` source (see :data:`PPO_UPDATE_SHA256`)."""
    return hashlib.sha256(inspect.getsource(PPO.update).encode()).hexdigest()[:16]




# ---------------------------------------------------------------------------------------------------------------
# PPO with the β-weighted regression loss
# ---------------------------------------------------------------------------------------------------------------
class EstimatorPPO(PPO):
    """PPO with Loss = β·L_reg + (1−β)·L_policy per mini-batch (paper eq. 4); one Adam over everything.

    :meth:`update` re-implements rsl-rl 5.5.1 ``PPO.update`` (guarded by :data:`PPO_UPDATE_SHA256`) with the
    mini-batch loss factored into :meth:`compute_loss`. Symmetry as data augmentation only; RND and recurrent
    models are not supported.
    """

    actor: EstimatorActorModel

    def __init__(self, actor: MLPModel, critic: MLPModel, storage: Any, estimator_beta: float = 0.5,
                 fused_optimizer: bool = False, rollout_mixed_precision: bool = False,
                 estimator_learning_rate: float | None = None, estimator_height_network: bool = False,
                 height_network_learning_rate: float | None = None, policy_std_max: float | None = None,
                 **kwargs: Any) -> None:
        if not isinstance(actor, EstimatorActorModel):
            raise TypeError(f"EstimatorPPO needs an EstimatorActorModel actor, got {type(actor).__name__}")
        if kwargs.get("rnd_cfg"):
            raise ValueError("EstimatorPPO does not support rnd_cfg")
        sym = kwargs.get("symmetry_cfg")
        if sym and (sym.get("use_mirror_loss") or not sym.get("use_data_augmentation")):
            raise ValueError("EstimatorPPO supports symmetry as data augmentation only (use_data_augmentation=True, "
                             "no mirror loss)")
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
        self.rollout_mixed_precision = bool(rollout_mixed_precision)
        self.estimator_learning_rate: float | None = None
        """The estimator's own fixed learning rate (None: it shares the KL-adapted one)."""
        self._one_group_order: list[torch.Tensor] = []
        self.height_network_pending = bool(estimator_height_network)
        """Attach the base height's own network before the first rollout step, i.e. after a checkpoint or an
        export is loaded, so it starts as a copy of the loaded estimator (a loaded one that has it is kept)."""
        if estimator_learning_rate is not None:
            self.set_estimator_learning_rate(estimator_learning_rate)
        self.height_network_learning_rate: float | None = None
        """The height network's own fixed learning rate (None: it trains in the estimator's group)."""
        self.set_height_network_learning_rate(height_network_learning_rate)
        self.policy_std_max: float | None = None
        """Upper bound on the policy's std, enforced after every optimizer step (None: unbounded)."""
        self.set_policy_std_max(policy_std_max)

    def act(self, obs: Any) -> torch.Tensor:
        """rsl-rl's ``act``, under bf16 autocast with ``rollout_mixed_precision`` (what it stores is fp32)."""
        if self.height_network_pending:
            self.enable_height_network()
        if not self.rollout_mixed_precision:
            return super().act(obs)
        with torch.amp.autocast(device_type=torch.device(self.device).type, dtype=torch.bfloat16):  # type: ignore[attr-defined]
            super().act(obs)
        t = self.transition
        t.actions = t.actions.float()  # type: ignore[union-attr]
        t.values = t.values.float()  # type: ignore[union-attr]
        t.actions_log_prob = t.actions_log_prob.float()  # type: ignore[union-attr]
        t.distribution_params = tuple(p.float() for p in t.distribution_params)  # type: ignore[union-attr]
        return t.actions  # type: ignore[return-value]

    def _std_parameter(self) -> tuple[torch.Tensor, bool]:
        """The Gaussian's state-independent std parameter and whether it holds log(std)."""
        dist: Any = self.actor.distribution
        if dist is None:
            raise ValueError("the actor has no output distribution")
        if hasattr(dist, "std_param"):
            return dist.std_param, False
        if hasattr(dist, "log_std_param"):
            return dist.log_std_param, True
        raise ValueError(f"{type(dist).__name__} has no state-independent std to set or bound")

    def set_policy_std(self, std: float) -> None:
        """Set the Gaussian policy's std (every action dimension), at most :attr:`policy_std_max`."""
        param, log = self._std_parameter()
        with torch.no_grad():
            param.fill_(math.log(std) if log else std)
        self._clamp_policy_std()

    def set_policy_std_max(self, std_max: float | None) -> None:
        """Bound the Gaussian policy's std to at most ``std_max`` from now on (None: unbounded); a larger std is
        clamped at once, and again after every optimizer step, checkpoint load and :meth:`set_policy_std`."""
        if std_max is not None and not float(std_max) > 0.0:
            raise ValueError(f"policy_std_max must be > 0 or None, got {std_max}")
        self.policy_std_max = None if std_max is None else float(std_max)
        self._clamp_policy_std()

    def _clamp_policy_std(self) -> None:
        if self.policy_std_max is None:
            return
        param, log = self._std_parameter()
        with torch.no_grad():
            param.clamp_(max=math.log(self.policy_std_max) if log else self.policy_std_max)

    def set_learning_rate(self, lr: float) -> None:
        """Set the learning rate (the adaptive schedule continues from it)."""
        self.learning_rate = lr
        self._set_shared_lr(lr)

    def _set_shared_lr(self, lr: float) -> None:
        for group in self.optimizer.param_groups:
            if group.get("name") not in (ESTIMATOR_GROUP, HEIGHT_GROUP):
                group["lr"] = lr

    def _group(self, name: str) -> dict | None:
        return next((g for g in self.optimizer.param_groups if g.get("name") == name), None)

    def set_estimator_learning_rate(self, lr: float | None) -> None:
        """Give the estimator its own fixed Adam learning rate, or (None) the shared KL-adapted one again.

        The estimator's parameters move to a second parameter group (their Adam moments stay); the KL schedule
        then adapts the policy's and critic's rate only. With the shared rate, a schedule that has settled at
        ~1e-5 for the policy leaves the estimator too slow to follow flights the policy changes.
        """
        if lr is not None and not 0.0 < float(lr) < 1.0:
            raise ValueError(f"estimator_learning_rate must be in (0, 1) or None, got {lr}")
        groups = self.optimizer.param_groups
        split = self._group(ESTIMATOR_GROUP) is not None
        if lr is None:
            if split:  # back to one group, in the original parameter order (the optimizer state's indexing)
                groups[:] = [g for g in groups if g.get("name") != ESTIMATOR_GROUP]
                groups[0]["params"] = list(self._one_group_order)
            self.estimator_learning_rate = None
            return
        if not split:
            own = self._group(HEIGHT_GROUP)  # the height network keeps a group of its own
            ids = {id(p) for p in self.actor.estimator_parameters()} - {id(p) for p in (own["params"] if own else ())}
            params = [p for p in groups[0]["params"] if id(p) in ids]
            if len(groups) != 1 + (own is not None) or len(params) != len(ids):
                raise ValueError("the optimizer's parameter groups do not hold the estimator as expected")
            self._one_group_order = list(groups[0]["params"])
            groups[0]["params"] = [p for p in groups[0]["params"] if id(p) not in ids]
            self.optimizer.add_param_group({"params": params, "lr": float(lr), "name": ESTIMATOR_GROUP})
        for g in groups:
            if g.get("name") == ESTIMATOR_GROUP:
                g["lr"] = float(lr)
        self.estimator_learning_rate = float(lr)

    def enable_height_network(self) -> bool:
        """Give the base height a network of its own (``EstimatorActorModel.attach_height_network``), trained by
        the estimator's optimizer group; a no-op where the actor has one. Returns whether one was attached.

        The new parameters go last into the group that holds the estimator, so a checkpoint's optimizer state
        lines up whenever the network is attached (at a stage start, or before loading that checkpoint).
        """
        self.height_network_pending = False
        if self.actor.height_estimator is not None:
            return False
        with torch.inference_mode(False):  # also from act(), which the rollout runs in inference mode
            params = self.actor.attach_height_network()
        groups = self.optimizer.param_groups
        if self.height_network_learning_rate is not None:
            self.optimizer.add_param_group({"params": params, "lr": self.height_network_learning_rate,
                                            "name": HEIGHT_GROUP})
            return True
        (self._group(ESTIMATOR_GROUP) or groups[0])["params"].extend(params)
        if self._one_group_order:
            self._one_group_order.extend(params)
        return True

    def set_height_network_learning_rate(self, lr: float | None) -> None:
        """Give the base height's own network (:meth:`enable_height_network`) its own fixed Adam learning rate, or
        (None) train it in the estimator's group again; set before the network is attached, it applies from then.

        Only L_reg reaches that network, so a fast rate there fits the height without moving the policy's other
        inputs: the estimator's other outputs carry the policy gradient and stay at the estimator's rate.
        """
        if lr is not None and not 0.0 < float(lr) < 1.0:
            raise ValueError(f"height_network_learning_rate must be in (0, 1) or None, got {lr}")
        self.height_network_learning_rate = None if lr is None else float(lr)
        if self.actor.height_estimator is None:
            return
        params = list(self.actor.height_estimator.parameters())
        ids = {id(p) for p in params}
        own = self._group(HEIGHT_GROUP)
        if lr is not None and own is not None:
            own["lr"] = float(lr)
        elif lr is not None:  # out of the group holding it, into its own (the Adam moments stay)
            for g in self.optimizer.param_groups:
                g["params"] = [p for p in g["params"] if id(p) not in ids]
            self._one_group_order = [p for p in self._one_group_order if id(p) not in ids]
            self.optimizer.add_param_group({"params": params, "lr": float(lr), "name": HEIGHT_GROUP})
        elif own is not None:  # back where enable_height_network puts it without a rate of its own
            self.optimizer.param_groups[:] = [g for g in self.optimizer.param_groups if g is not own]
            (self._group(ESTIMATOR_GROUP) or self.optimizer.param_groups[0])["params"].extend(params)
            if self._one_group_order:
                self._one_group_order.extend(params)

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        """rsl-rl's ``load``, with the optimizer's groups shaped as saved first: a checkpoint whose actor has a
        height network of its own gets one attached; a saved estimator or height-network group that this run
        lacks is created (a saved group keeps its saved rate); one this run has but the checkpoint lacks is merged
        for the load and split again after it, at this run's rate. A loaded std above :attr:`policy_std_max` is clamped."""
        if any(k.startswith("height_estimator.") for k in loaded_dict.get("actor_state_dict", {})):
            self.enable_height_network()
        saved = loaded_dict.get("optimizer_state_dict")
        later: list[tuple[Any, float]] = []
        if saved is not None and (load_cfg is None or load_cfg.get("optimizer")):
            rates = {g.get("name"): float(g["lr"]) for g in saved["param_groups"]}
            for name, setter, rate in ((HEIGHT_GROUP, self.set_height_network_learning_rate,
                                        self.height_network_learning_rate),
                                       (ESTIMATOR_GROUP, self.set_estimator_learning_rate, self.estimator_learning_rate)):
                if name in rates and rate is None:
                    setter(rates[name])
                elif name not in rates and rate is not None:
                    setter(None)
                    later.append((setter, rate))
            order = list(rates)
            self.optimizer.param_groups.sort(key=lambda g: order.index(g.get("name")) if g.get("name") in order
                                             else len(order))
        out = super().load(loaded_dict, load_cfg, strict)
        for setter, rate in reversed(later):
            setter(rate)
        self._clamp_policy_std()
        return out

    def get_policy(self) -> EstimatorActorModel:
        """The (uncompiled) actor; ``__init__`` checked it is an :class:`EstimatorActorModel`."""
        return cast(EstimatorActorModel, super().get_policy())

    def compute_loss(self, batch: Any, adapt_lr: bool = True) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Loss of one mini-batch and its parts (detached); adapts the lr from the KL when ``adapt_lr``.

        With symmetry augmentation the batch gets its mirrored copy first (rsl-rl's ``Symmetry.augment_batch``):
        surrogate, value and estimator losses cover both halves, the KL and the entropy the original samples only,
        as in rsl-rl's PPO."""
        n = int(batch.observations.batch_size[0])
        if self.normalize_advantage_per_mini_batch:
            with torch.no_grad():
                batch.advantages = (batch.advantages - batch.advantages.mean()) / (batch.advantages.std() + 1e-8)
        if self.symmetry is not None:
            self.symmetry.augment_batch(batch, n)
        with torch.amp.autocast(  # type: ignore[attr-defined]
            device_type=torch.device(self.device).type, enabled=self.use_mixed_precision, dtype=torch.bfloat16
        ):
            self.actor(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[0],
                       stochastic_output=True)
            estimate = self.actor.last_estimate
            assert estimate is not None
            actions_log_prob = self.actor.get_output_log_prob(batch.actions)
            values = self.critic(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[1])
            distribution_params = tuple(p[:n] for p in self.actor.output_distribution_params)
            entropy = self.actor.output_entropy[:n]

            if (adapt_lr and self.desired_kl is not None and self.schedule == "adaptive"
                    and not self.critic_warmup_updates):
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
            self._set_shared_lr(self.learning_rate)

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
            self._clamp_policy_std()
            for key, value in zip(stats, torch.stack(list(stats.values())).tolist()):  # one device sync
                sums[key] = sums.get(key, 0.0) + value

        obs = self.storage.observations.flatten(0, 1)
        self.actor.update_normalization(obs)
        self.critic.update_normalization(obs)

        num_updates = self.num_learning_epochs * self.num_mini_batches
        self.critic_warmup_updates = max(0, self.critic_warmup_updates - 1)
        self.storage.clear()
        return {key: value / num_updates for key, value in sums.items()}
