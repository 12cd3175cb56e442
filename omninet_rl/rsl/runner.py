"""The runner: rsl-rl's ``OnPolicyRunner`` with checked atomic checkpoints, metadata, export on save, a CPU
multi-process path, and the env-free rebuild of a trained actor."""

from __future__ import annotations

import copy
import os
import traceback
import warnings
from pathlib import Path
from typing import Any

import torch
from omninet_robots import get_robot
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner
from tensordict import TensorDict

from omninet_rl.checkpoints import (
    CHECKPOINT_FORMAT,
    CHECKPOINT_KEY,
    CheckpointMismatchError,
    atomic_torch_save,
    atomic_write,
    check_metadata,
    read_checkpoint,
    to_plain,
)
from omninet_rl.config import TrainCfg
from omninet_rl.deploy.export import export_actor, to_onnx_bytes, to_torchscript_bytes
from omninet_rl.modules.policy import DeployPolicy
from omninet_rl.rsl.actor import EstimatorActorModel
from omninet_rl.rsl.ppo import RSL_RL_VERSION, EstimatorPPO
from omninet_rl.rsl.registry import canonical_cfg, resolve_cfg
from omninet_rl.rsl.vecenv import OmniNetVecEnv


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
        "motor": get_robot(getattr(env_cfg, "robot", cfg.robot)).motor(getattr(env_cfg, "motor", None)),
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
    actor_cfg = resolve_cfg(metadata["actor_cfg"])
    actor_cls = actor_cfg.pop("class_name")
    return actor_cls(obs, copy.deepcopy(metadata["obs_groups"]), "actor", int(metadata["num_actions"]), **actor_cfg)


def load_actor(path: str | os.PathLike) -> tuple[EstimatorActorModel, dict, dict]:
    """(actor with trained weights in eval mode, metadata, raw checkpoint) from a checkpoint file."""
    loaded = read_checkpoint(path)
    meta = loaded[CHECKPOINT_KEY]
    meta["actor_cfg"] = canonical_cfg(meta["actor_cfg"])  # a checkpoint may name import paths instead of keys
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
class TrainingInterrupted(Exception):
    """A stop was requested (:meth:`OmniNetRunner.request_stop`): the run ended after a whole iteration, whose
    checkpoint (and export) ``path`` holds."""

    def __init__(self, reason: str, iteration: int, path: str | None) -> None:
        super().__init__(f"{reason}: stopped after iteration {iteration}")
        self.reason, self.iteration, self.path = reason, iteration, path


class _StopAfterIteration(Exception):
    pass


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
        rsl_cfg = cfg.to_rsl_rl()  # registry keys; rsl-rl gets the classes they name
        super().__init__(vec_env, resolve_cfg(rsl_cfg), None if log_dir is None else str(log_dir), device)
        self.metadata = make_metadata(vec_env, cfg, rsl_cfg, vec_env.get_observations())  # type: ignore[arg-type]
        self.export_on_save = export_on_save
        self._last_export: tuple[str, int] | None = None
        self.stop_reason: str | None = None
        """Set by :meth:`request_stop`: the loop ends after the iteration in progress."""
        self.extra_scalars: dict[str, float] = {}
        """Scalars logged with every iteration besides rsl-rl's (``Recipe/stage``: the running recipe stage)."""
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

    def request_stop(self, reason: str) -> None:
        """End :meth:`learn` after the iteration in progress, with a checkpoint and export of it (a signal handler
        may call this); :meth:`learn` then raises :class:`TrainingInterrupted`."""
        self.stop_reason = reason

    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """rsl-rl's loop; zero iterations is a no-op (it would otherwise save a spurious checkpoint).

        After :meth:`request_stop` the loop ends once the current iteration is logged, saves it (checkpoint and
        export) and raises :class:`TrainingInterrupted`. The TensorBoard writer is flushed at the end, also on
        Ctrl-C (rsl-rl never closes it).
        """
        if num_learning_iterations <= 0:
            return
        log = self.logger.log

        def log_then_check(*args: Any, **kwargs: Any) -> None:
            log(*args, **kwargs)
            writer = self.logger.writer
            if writer is not None and "it" in kwargs:
                for tag, value in self.extra_scalars.items():
                    writer.add_scalar(tag, value, kwargs["it"])
            if self.stop_reason is not None:
                raise _StopAfterIteration

        self.logger.log = log_then_check  # type: ignore[method-assign]
        try:
            super().learn(num_learning_iterations, init_at_random_ep_len)
        except _StopAfterIteration:
            it = self.current_learning_iteration
            path = None
            if self.logger.writer is not None and self.logger.log_dir is not None:
                path = os.path.join(self.logger.log_dir, f"model_{it}.pt")
                self.save(path)
            raise TrainingInterrupted(self.stop_reason or "stop", it, path) from None
        finally:
            self.logger.log = log  # type: ignore[method-assign]
            if self.logger.writer is not None and hasattr(self.logger.writer, "flush"):
                self.logger.writer.flush()  # pyright: ignore[reportAttributeAccessIssue]

    def save(self, path: str, infos: dict | None = None) -> None:
        """Atomic checkpoint (+ metadata), upload if W&B, then export next to it."""
        if self.alg.actor.height_estimator is not None:  # the env-free rebuild (build_actor) needs to know
            self.metadata["actor_cfg"]["height_network"] = True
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
