"""Starting a training run: where its ranks sit, its env, its seeds, its run folder, its signals.

The pieces ``train.py`` (``omninet_rl.cli.train``) puts together; each usable on its own.
"""

from __future__ import annotations

import dataclasses
import datetime
import os
import random
import signal
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import yaml

import omninet_gym
from omninet_gym.factory import make_env_cfg, override_cfg
from omninet_rl.checkpoints import atomic_write, to_plain
from omninet_rl.config import TrainCfg
from omninet_rl.overrides import apply_overrides

EnvFactory = Callable[..., Any]
"""``factory(task=, robot=, num_envs=, device=, seed=, [cfg=]) -> env`` with the omninet_gym env contract."""


@dataclasses.dataclass(frozen=True)
class DistInfo:
    """Where this process sits in a torchrun job (world_size 1 when not distributed)."""

    device: str
    """Torch device of this rank (``cuda:<LOCAL_RANK>`` under torchrun)."""
    seed: int
    """Seed of this rank: base seed + global rank, so ranks explore differently."""
    rank: int
    """Global rank; only rank 0 writes logs and checkpoints."""
    local_rank: int
    """Rank on this node (selects the GPU)."""
    world_size: int
    """Number of processes."""


def resolve_distributed(device: str, seed: int, environ: Mapping[str, str] | None = None) -> DistInfo:
    """Per-rank device and seed from torchrun's WORLD_SIZE / RANK / LOCAL_RANK (rsl-rl reads the same vars).

    On CUDA rsl-rl requires ``device == f"cuda:{LOCAL_RANK}"`` (NCCL); on the CPU every rank uses ``cpu`` and the
    gradients are all-reduced over gloo (``OmniNetRunner``), the same code path otherwise.
    """
    env = os.environ if environ is None else environ
    world_size = int(env.get("WORLD_SIZE", "1"))
    if world_size <= 1:
        return DistInfo(device=device, seed=seed, rank=0, local_rank=0, world_size=1)
    rank, local_rank = int(env.get("RANK", "0")), int(env.get("LOCAL_RANK", "0"))
    if not (device.startswith("cuda") or device == "cpu"):
        raise SystemExit(f"error: torchrun with WORLD_SIZE={world_size} needs --device cuda or cpu, got {device}")
    if not 0 <= local_rank < world_size or not 0 <= rank < world_size:
        raise SystemExit(f"error: bad torchrun ranks RANK={rank} LOCAL_RANK={local_rank} WORLD_SIZE={world_size}")
    rank_device = "cpu" if device == "cpu" else f"cuda:{local_rank}"
    return DistInfo(device=rank_device, seed=seed + rank, rank=rank, local_rank=local_rank, world_size=world_size)


def make_gym_env(task: str, robot: str, num_envs: int, device: str, seed: int, rewards: str | None = None,
                 backend: str | None = None, estimator_xy: str | None = None, terminations: str | None = None,
                 commands: str | None = None, motor: str | None = None, terrain: str | None = None,
                 cfg: Any = None, env_fields: Mapping[str, Any] | None = None) -> Any:
    """The registered MuJoCo env, ``gym.make(omninet_gym.task_id(task, robot), ...)``; ``cfg`` (an ``EnvCfg``, a
    recipe stage's) replaces the registered config; ``env_fields`` (dotted ``EnvCfg`` paths, ``--env.*``) are set
    last, on top of the named options."""
    if env_fields:
        base = cfg if cfg is not None else make_env_cfg(task, robot, rewards=rewards, commands=commands)
        base = override_cfg(base, backend=backend, terrain=terrain, estimator_xy=estimator_xy,
                            terminations=terminations, motor=motor)
        return gym.make(omninet_gym.task_id(task, robot), num_envs=num_envs, device=device, seed=seed,
                        cfg=apply_overrides(base, env_fields))
    return gym.make(omninet_gym.task_id(task, robot), num_envs=num_envs, device=device, seed=seed, rewards=rewards,
                    backend=backend, estimator_xy=estimator_xy, terminations=terminations, commands=commands,
                    motor=motor, terrain=terrain, cfg=cfg)


def seed_everything(seed: int) -> None:
    """Seed python, numpy and torch (the env gets its own ``seed`` argument)."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def experiment_dir(log_root: str | os.PathLike, task: str, robot: str) -> Path:
    """``<log_root>/<task>-<robot>``."""
    return Path(log_root) / f"{task}-{robot}"


def new_run_dir(log_root: str | os.PathLike, task: str, robot: str, run_name: str,
                now: datetime.datetime | None = None) -> Path:
    """A fresh ``<log_root>/<task>-<robot>/<YYYY-mm-dd_HH-MM-SS>_<name>`` (suffixed if it exists)."""
    stamp = (now or datetime.datetime.now()).strftime("%Y-%m-%d_%H-%M-%S")
    base = experiment_dir(log_root, task, robot) / (f"{stamp}_{run_name}" if run_name else stamp)
    path, n = base, 1
    while path.exists():
        path, n = base.with_name(f"{base.name}-{n}"), n + 1
    path.mkdir(parents=True)
    return path


def write_config(path: Path, cfg: TrainCfg, runner: Any, env: Any, resume: Path | None, dist: DistInfo,
                 argv: list[str]) -> None:
    """``config.yaml``: everything resolved (train cfg, rsl-rl dict after obs-group resolution, env cfg)."""
    doc = {
        "command": ["train.py", *argv],
        "train": cfg.to_dict(),
        "rsl_rl": to_plain(runner.cfg),
        "env": to_plain(getattr(env, "cfg", None)),
        "resumed_from": str(resume) if resume else None,
        "start_iteration": runner.current_learning_iteration,
        "distributed": dataclasses.asdict(dist),
        "versions": runner.metadata["versions"],
    }
    text = yaml.safe_dump(doc, sort_keys=False)
    atomic_write(path, lambda f: f.write(text.encode()))


class StopOnSignal:
    """SIGINT / SIGTERM while training: the first asks the runner to stop after the iteration in progress (it saves
    and exports it), a second SIGINT interrupts at once. :meth:`restore` puts the previous handlers back."""

    def __init__(self, runner: Any) -> None:
        self.runner = runner
        self.signum: int | None = None
        self._previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        for s in self._previous:
            signal.signal(s, self._handle)

    def _handle(self, signum: int, frame: Any) -> None:
        if self.signum is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.signum = signum
        name = signal.Signals(signum).name
        print(f"\n[omninet] {name}: finishing the current iteration, then saving (Ctrl-C again to abort)",
              flush=True)
        self.runner.request_stop(name)

    def restore(self) -> None:
        for s, h in self._previous.items():
            signal.signal(s, h)


def save_warm_start(run_dir: Path, runner: Any, summary: dict) -> None:
    """The warm start's summary and the cloned policy itself (resumable with ``--resume <run>/model_warmstart.pt``)."""
    text = yaml.safe_dump(to_plain(summary), sort_keys=False)
    atomic_write(run_dir / "warm_start.yaml", lambda f: f.write(text.encode()))
    runner.save(str(run_dir / "model_warmstart.pt"))


