"""Train an OmniNet jump (or trot) policy with its height estimator: a thin CLI over :mod:`omninet_rl`.

    python train.py --task jump --robot go2                        # the jump recipe from nothing to the policy
    python train.py --task jump --num-envs 64 --max-iterations 3   # smoke run
    python train.py --task jump --resume latest                    # continue the newest jump-go2 run
    python train.py --task jump --recipe paper                     # Table I, one stage (reference)
    python train.py --task jump --init-policy shipped --recipe none  # fine-tune the shipped policy
    python train.py --task trot --preset trot                      # the trot partner
    torchrun --nproc_per_node=4 train.py --task jump --device cuda # multi-GPU (rsl-rl's own NCCL support)
    torchrun --nproc_per_node=2 train.py --task jump --device cpu  # the same all-reduce path on CPU processes (gloo)

Each run writes ``logs/<task>-<robot>/<timestamp>_<name>/``: ``config.yaml`` (the resolved configuration),
TensorBoard events, ``model_<it>.pt`` checkpoints (atomic) and ``exported/policy.{onnx,pt,json}`` after each save.
"""

from __future__ import annotations

import os

# Idle torch threads sleep instead of spinning: on a shared 2-core machine spinning threads steal the cores from
# MuJoCo's threads and from other processes (docs/learner.md, "Torch threads"). Set it yourself to override.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse
import dataclasses
import datetime
import importlib.util
import random
import signal
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from omninet_robots import MOTORS

from omninet_gym.tasks import REWARD_PRESETS
from omninet_rl.checkpoints import CheckpointError, atomic_write, remove_stale_temp_files, resolve_checkpoint, to_plain
from omninet_rl.config import LOGGERS, PRESET_TASKS, PRESETS, ROBOTS, TASKS, TrainCfg, make_train_cfg
from omninet_rl.estimator import OBS_VARIANTS
from omninet_rl.recipe_runner import RECIPE_KEY, check_algorithm_deltas
from omninet_rl.rsl.runner import TrainingInterrupted

DEFAULT_LOG_ROOT = Path("logs")

EnvFactory = Callable[..., Any]
"""``factory(task=, robot=, num_envs=, device=, seed=) -> env`` with the omninet_gym env contract."""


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


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The CLI; every flag documented (``python train.py --help``)."""
    p = argparse.ArgumentParser(
        description="Train an OmniNet policy (PPO + concurrent height estimator, paper eq. 4) on rsl-rl.",
        epilog="Logs: logs/<task>-<robot>/<timestamp>_<name>/ (config.yaml, TensorBoard, model_<it>.pt, exported/). "
        "Multi-GPU: torchrun --nproc_per_node=G train.py ... --device cuda (one env per rank, seed+rank).",
    )
    p.add_argument("--task", default=None, metavar="TASK|ID",
                   help="jump (paper; the default) or trot (the gait-switch partner; the default of --preset trot), or "
                        "a registered id such as OmniJump-Go2-v0 (then it also sets --robot)")
    p.add_argument("--robot", choices=ROBOTS, default=None, help="robot model (default go2)")
    p.add_argument("--num-envs", type=_positive_int, default=None, metavar="N",
                   help="parallel envs per process (default: from the preset, paper 4096, cpu 1024)")
    p.add_argument("--max-iterations", type=_positive_int, default=None, metavar="K",
                   help="PPO iterations to run in this invocation; with --resume, iterations added after the "
                   "checkpoint (default: from the preset, paper 5000, cpu 1500)")
    p.add_argument("--device", default=None,
                   help="cpu | cuda | cuda:<i> for env and learner (default: cuda if available, else cpu); "
                   "under torchrun it must be cuda and becomes cuda:<LOCAL_RANK>")
    p.add_argument("--seed", type=int, default=None, metavar="S", help="base seed (default 1); rank r uses S+r")
    p.add_argument("--resume", default=None, metavar="PATH|latest",
                   help="continue from a checkpoint file, a run folder (its last checkpoint) or 'latest' (the newest "
                   "checkpoint of this task-robot); restores weights, optimizer, normalisers, learning rate and "
                   "continues at the next iteration, in a new run folder")
    p.add_argument("--save-interval", type=_positive_int, default=None, metavar="K",
                   help="checkpoint (and export) every K iterations (default: from the preset, 50; 25 with a recipe)")
    p.add_argument("--run-name", default="", metavar="NAME", help="suffix of the run folder <timestamp>_<NAME>")
    p.add_argument("--logger", choices=LOGGERS, default="tensorboard",
                   help="tensorboard (default) or wandb (needs `pip install wandb`; project from WANDB_PROJECT, "
                   "default 'omninet')")
    p.add_argument("--preset", choices=PRESETS, default=None,
                   help="paper: 4096 envs, 5000 iterations, fp32; cpu: sized for a 2-core machine (docs/learner.md), "
                   "bf16 update; trot: the trot "
                   "partner (--task trot) (default: cpu on a CPU device, paper on CUDA)")
    p.add_argument("--recipe", default=None, metavar="NAME",
                   help="training recipe (omninet_gym.recipes): the stages the run goes through, from nothing to the "
                        "exported policy. Jump: omni (default; the omnidirectional, height-commanded jump) or paper "
                        "(Table I, one stage); none: the preset alone. The trot task has no recipe")
    p.add_argument("--rewards", default=None, choices=list(REWARD_PRESETS), metavar="PRESET",
                   help="env reward preset: " + ", ".join(REWARD_PRESETS) + " (omninet_gym.tasks; default: paper for "
                        "jump, trot for trot; the shipped jump policies use flight_authors)")
    p.add_argument("--terrain", choices=["flat", "rough"], default=None,
                   help="ground to train on: flat (default) or rough (height field)")
    p.add_argument("--backend", choices=["cpu", "warp"], default=None,
                   help="simulation backend: cpu (MuJoCo batch, default) or warp (MuJoCo Warp, for --device cuda)")
    p.add_argument("--estimator-xy", choices=["spawn", "window"], default=None,
                   help="frame of the estimator's base x, y target: spawn (displacement from the spawn point, default) "
                        "or window (displacement over the 20-frame history, heading frame); docs/env.md")
    p.add_argument("--terminations", choices=["paper", "authors"], default=None,
                   help="contact terminations: paper (trunk, hip, thigh, calf; default) or authors (calf contacts only "
                        "penalised, as in the authors' release)")
    p.add_argument("--commands", choices=["full", "in_place"], default=None,
                   help="command stage: full (default ranges) or in_place (heights only); a recipe's stages widen "
                        "them")
    p.add_argument("--motor", choices=list(MOTORS), default=None,
                   help="motor model (default: the robot's own; Go2: unitree, the vendor's torque-speed curve): "
                        "unitree, dcmotor (the pure motor line) or ideal (full torque at any speed); recorded in "
                        "checkpoints and exports")
    p.add_argument("--allow-motor-change", action="store_true",
                   help="with --resume: accept a checkpoint trained under another motor model (fine-tuning it onto "
                        "this one); without it such a resume is refused")
    p.add_argument("--warm-start", choices=["none", "demos"], default="none",
                   help="demos: clone scripted hops into actor, estimator and critic before PPO (omninet_rl.warmstart; "
                        "ignored with --resume)")
    p.add_argument("--init-policy", default=None, metavar="X.onnx|shipped",
                   help="start from an exported policy's actor and estimator (a critic warm-up first); 'shipped' = the "
                        "robot's shipped policy of the task (a fine-tune: it replaces a recipe's warm start; ignored with "
                        "--resume)")
    p.add_argument("--epochs", type=_positive_int, default=None, metavar="E",
                   help="PPO epochs over each rollout (default: from the preset, 5 as the authors; fewer = faster "
                        "iterations, less reuse per sample: docs/benchmarks.md)")
    p.add_argument("--mini-batches", type=_positive_int, default=None, metavar="M",
                   help="PPO mini-batches per epoch (default: from the preset, 4)")
    p.add_argument("--desired-kl", type=_positive_float, default=None, metavar="KL",
                   help="target KL of the adaptive learning rate (default: from the preset, 0.01 as the authors; "
                        "larger = larger steps per update)")
    p.add_argument("--symmetry", action="store_true",
                   help="rsl-rl's left/right mirror data augmentation (omninet_rl.symmetry): every mini-batch also "
                        "trains on its mirror image")
    p.add_argument("--obs-variant", choices=list(OBS_VARIANTS), default="ours",
                   help="actor input, paper Fig. 9: ours [P,H,v,o], no-vel [P,H,o], only-vel [v,o], pure-ppo [o]")
    return p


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
                 cfg: Any = None) -> Any:
    """The registered MuJoCo env, ``gym.make(omninet_gym.task_id(task, robot), ...)``; ``cfg`` (an ``EnvCfg``, a
    recipe stage's) replaces the registered config."""
    import gymnasium as gym

    import omninet_gym

    return gym.make(omninet_gym.task_id(task, robot), num_envs=num_envs, device=device, seed=seed, rewards=rewards,
                    backend=backend, estimator_xy=estimator_xy, terminations=terminations, commands=commands,
                    motor=motor, terrain=terrain, cfg=cfg)


def start_from_policy(runner: Any, cfg: TrainCfg) -> dict:
    """Load ``cfg.init_policy`` (an ONNX export, or ``shipped``) into the runner; schedule the critic warm-up."""
    from omninet_rl.init_policy import init_from_onnx
    from omninet_rl.policy import PolicyError, find_shipped

    spec = cfg.init_policy
    path = find_shipped(cfg.robot, cfg.task) if spec == "shipped" else Path(str(spec))
    if path is None:  # a robot without its own policy starts from another robot's (the obs and actions match)
        others = [(r, p) for r in ROBOTS if r != cfg.robot and (p := find_shipped(r, cfg.task)) is not None]
        if not others:
            raise SystemExit(f"error: --init-policy shipped: no shipped {cfg.task} policy for {cfg.robot}")
        donor, path = others[0]
        print(f"[omninet] no shipped {cfg.task} policy for {cfg.robot}: starting from {donor}'s (a cross-robot "
              "start; actions are offsets from each robot's own default pose)", flush=True)
    try:
        summary = init_from_onnx(runner, path, cfg.init_policy_std, cfg.init_policy_learning_rate)
    except PolicyError as e:
        raise SystemExit(f"error: {e}") from None
    runner.alg.critic_warmup_updates = cfg.critic_warmup_iterations
    summary["critic_warmup_iterations"] = cfg.critic_warmup_iterations
    print(f"[omninet] started from {path} (actor + estimator; max |diff| vs ONNX {summary['max_abs_error']:.1e}); "
          f"{cfg.critic_warmup_iterations} critic warm-up iterations", flush=True)
    return summary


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


def resolve_task(args: argparse.Namespace) -> None:
    """``--task`` as a task name or a registered id (which also names the robot); fills in ``args.robot``. No
    ``--task``: the preset's own (``trot`` for ``--preset trot``), else ``jump``."""
    if args.task is None:
        args.task = PRESET_TASKS.get(getattr(args, "preset", None) or "", "jump")
    if args.task in TASKS:
        args.robot = args.robot or "go2"
        return
    from omninet_gym.registry import TASK_IDS

    if args.task not in TASK_IDS:
        raise SystemExit(f"error: --task {args.task!r}: not a task ({', '.join(TASKS)}) or a registered id "
                         f"({', '.join(sorted(TASK_IDS))})")
    task, robot, play = TASK_IDS[args.task]
    if play:
        raise SystemExit(f"error: --task {args.task}: a -Play variant is for play.py / evaluate, not training")
    if args.robot not in (None, robot):
        raise SystemExit(f"error: --task {args.task} is a {robot} task, but --robot {args.robot} was given")
    args.task, args.robot = task, robot


def resolve_cfg(args: argparse.Namespace) -> TrainCfg:
    """TrainCfg from the preset and the flags given."""
    resolve_task(args)
    device = args.device or ("cuda" if torch.cuda.is_available() else "cpu")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise SystemExit(f"error: --device {device}: CUDA is not available here (torch {torch.__version__}); "
                         "use --device cpu")
    preset = args.preset or ("cpu" if device == "cpu" else "paper")
    try:
        cfg = make_train_cfg(
            preset,
            task=args.task,
            robot=args.robot,
            num_envs=args.num_envs,
            max_iterations=args.max_iterations,
            device=device,
            seed=args.seed,
            run_name=args.run_name,
            logger=args.logger,
            obs_variant=args.obs_variant,
            init_policy=args.init_policy,
            save_interval=args.save_interval,
            wandb_project=os.environ.get("WANDB_PROJECT"),
        )
        ppo = {"num_learning_epochs": args.epochs, "num_mini_batches": args.mini_batches,
               "desired_kl": args.desired_kl, "symmetry": True if args.symmetry else None}
        for key, value in ppo.items():  # the PPO flags given override the preset's AlgorithmCfg
            if value is not None:
                setattr(cfg.algorithm, key, value)
        apply_recipe_choice(cfg, args.recipe, args.max_iterations)
        return cfg.validate()
    except ValueError as e:  # a preset/task pair that does not fit, a bad value
        raise SystemExit(f"error: {e}") from None


def apply_recipe_choice(cfg: TrainCfg, name: str | None, max_iterations: int | None) -> None:
    """Set ``cfg.recipe`` from ``--recipe`` (None: the task's default recipe, unless the preset trains without one;
    ``none``: no recipe) and, with a recipe, the run length: the recipe's total unless ``--max-iterations``."""
    from omninet_gym.recipes import DEFAULT_RECIPE, get_recipe

    if name == "none" or (name is None and (cfg.preset in PRESET_TASKS or cfg.task not in DEFAULT_RECIPE)):
        cfg.recipe = None
        return
    if cfg.preset in PRESET_TASKS:
        raise ValueError(f"--recipe {name} and --preset {cfg.preset} both define the run; choose one")
    recipe = get_recipe(cfg.task, cfg.robot, name)
    cfg.recipe = recipe.name
    if max_iterations is None:
        cfg.max_iterations, cfg.chain_total = recipe.total, True
    cfg.save_interval = min(cfg.save_interval, 25)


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


def main(argv: list[str] | None = None, *, log_root: str | os.PathLike = DEFAULT_LOG_ROOT,
         env_factory: EnvFactory | None = None) -> Path | None:
    """Run training; returns the run folder (None on ranks other than 0). ``env_factory`` is for tests."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    cfg = resolve_cfg(args)
    dist = resolve_distributed(cfg.device, cfg.seed)
    cfg.device, cfg.seed = dist.device, dist.seed
    if cfg.logger == "wandb" and importlib.util.find_spec("wandb") is None:
        raise SystemExit("error: --logger wandb needs the wandb package (pip install wandb)")
    if cfg.torch_threads:
        torch.set_num_threads(cfg.torch_threads)

    resume: Path | None = None
    if args.resume:
        try:
            resume = resolve_checkpoint(args.resume, experiment_dir(log_root, cfg.task, cfg.robot))
        except CheckpointError as e:
            raise SystemExit(f"error: --resume {args.resume}: {e}") from None
        remove_stale_temp_files(resume.parent)  # what a killed save left behind
    from omninet_rl.adapter import OmniNetRunner  # imports rsl_rl; after argument errors are reported

    seed_everything(cfg.seed)
    factory = env_factory or make_gym_env
    env_kwargs = dict(cfg.env_overrides)  # the preset's env options, then the flags given
    flags = {k: getattr(args, k) for k in ("rewards", "backend", "estimator_xy", "terminations", "commands", "motor",
                                           "terrain") if getattr(args, k) is not None}
    env_kwargs.update(flags)
    plan = None if cfg.recipe is None else plan_recipe(cfg, flags, resume)
    if plan is None:
        env = factory(task=cfg.task, robot=cfg.robot, num_envs=cfg.num_envs, device=cfg.device, seed=cfg.seed,
                      **env_kwargs)
    else:
        env = factory(task=cfg.task, robot=cfg.robot, num_envs=cfg.num_envs, device=cfg.device, seed=cfg.seed,
                      cfg=plan.first_env_cfg)
    try:
        run_dir = new_run_dir(log_root, cfg.task, cfg.robot, cfg.run_name) if dist.rank == 0 else None
        runner = OmniNetRunner(env, cfg, log_dir=run_dir, device=cfg.device)
        if plan is not None:
            runner.metadata[RECIPE_KEY] = plan.recipe.to_dict()
        if resume is not None:
            try:
                runner.load(str(resume), allow_motor_change=args.allow_motor_change)
            except CheckpointError as e:
                raise SystemExit(f"error: cannot resume: {e}") from None
        unwrapped = getattr(env, "unwrapped", env)
        if resume is not None and hasattr(unwrapped, "set_training_step"):  # schedules continue where they stopped
            unwrapped.set_training_step(runner.current_learning_iteration * cfg.num_steps_per_env)
        if resume is not None and cfg.chain_total and args.max_iterations is None:  # the rest of the chain
            left = cfg.max_iterations - runner.current_learning_iteration
            if left <= 0:
                print(f"[omninet] {resume} is at iteration {runner.current_learning_iteration - 1}, at or past the "
                      f"end of the {cfg.recipe or cfg.preset} run ({cfg.max_iterations} iterations): nothing left to "
                      "run; pass --max-iterations K to train K more", flush=True)
            cfg.max_iterations = max(0, left)
        init = None
        if cfg.init_policy and resume is None:
            init = start_from_policy(runner, cfg)
        warm = None
        warm_by_recipe = plan is not None and plan.recipe.stages[0].warm_start and init is None
        if args.warm_start == "demos" and resume is None and not warm_by_recipe:
            from omninet_rl.warmstart import warm_start

            warm = warm_start(runner)
        start = runner.current_learning_iteration
        if run_dir is not None:
            if init is not None:
                text = yaml.safe_dump(init, sort_keys=False)
                atomic_write(run_dir / "init_policy.yaml", lambda f: f.write(text.encode()))
            if warm is not None:  # the cloned policy itself, resumable with --resume <run>/model_warmstart.pt
                save_warm_start(run_dir, runner, warm)
            write_config(run_dir / "config.yaml", cfg, runner, env, resume, dist, argv)
            print(
                f"[omninet] {cfg.task}-{cfg.robot} | "
                + (f"recipe {cfg.recipe} | " if cfg.recipe else f"preset {cfg.preset} | ")
                + f"obs variant {cfg.obs_variant} | {cfg.num_envs} envs x {dist.world_size} rank(s) | device "
                f"{cfg.device} | iterations {start}..{start + cfg.max_iterations - 1}"
                + (f" | resumed from {resume}" if resume else "")
                + f"\n[omninet] logging to {run_dir}",
                flush=True,
            )
        stops = StopOnSignal(runner)
        try:
            last = train_loop(runner, cfg, plan, factory, run_dir, warm_by_recipe, start)
        except TrainingInterrupted as e:
            env = runner.env
            where = (f"saved {e.path}; exported to {Path(e.path).parent / 'exported'}" if e.path
                     else "nothing saved (no log folder)")
            print(f"[omninet] {e.reason}: stopped after iteration {e.iteration}: {where}; continue with --resume "
                  f"{e.path or 'latest'}", flush=True)
            raise SystemExit(128 + int(stops.signum or signal.SIGINT)) from None
        finally:
            stops.restore()
        env = runner.env
        if run_dir is not None and cfg.max_iterations > 0:
            print(f"[omninet] saved {run_dir / f'model_{last}.pt'}; exported to {run_dir / 'exported'} "
                  "(policy.onnx, policy.pt, policy.json)", flush=True)
    finally:
        env.close()
    return run_dir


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


def train_loop(runner: Any, cfg: TrainCfg, plan: RecipePlan | None, factory: EnvFactory, run_dir: Path | None,
               warm_by_recipe: bool, start: int) -> int:
    """Run the iterations of this invocation (a recipe's stages, or the preset's loop); returns the last one."""
    if plan is None:
        runner.learn(cfg.max_iterations, init_at_random_ep_len=cfg.init_at_random_ep_len)
        return runner.current_learning_iteration
    from omninet_rl.recipe_runner import run_recipe

    def build_env(env_cfg: Any, stage: int) -> Any:
        return factory(task=cfg.task, robot=cfg.robot, num_envs=cfg.num_envs, device=cfg.device,
                       seed=cfg.seed + 1000 * stage, cfg=env_cfg)

    def recipe_warm_start(r: Any) -> None:
        from omninet_rl.warmstart import warm_start

        summary = warm_start(r)
        if run_dir is not None:
            save_warm_start(run_dir, r, summary)

    def record(segments: list[dict]) -> None:  # after every stage, so an interrupted run keeps its timings
        if run_dir is not None and segments:
            text = yaml.safe_dump({"recipe": plan.recipe.name, "segments": segments}, sort_keys=False)
            atomic_write(run_dir / "stages.yaml", lambda f: f.write(text.encode()))

    run_recipe(runner, plan.recipe, plan.base, build_env, start + cfg.max_iterations, env_cfg=plan.first_env_cfg,
               warm_start=recipe_warm_start if warm_by_recipe else None,
               init_at_random_ep_len=cfg.init_at_random_ep_len, on_segment=record)
    return runner.current_learning_iteration - 1


@dataclasses.dataclass(frozen=True)
class RecipePlan:
    """A recipe resolved for one invocation: the recipe (the checkpoint's own on a resume), its starting env config
    and the env config of the first iteration this invocation runs."""

    recipe: Any
    base: Any
    first_env_cfg: Any


def plan_recipe(cfg: TrainCfg, flags: dict[str, Any], resume: Path | None) -> RecipePlan:
    """The recipe this run follows: on a resume the one stored in the checkpoint (its whole state), else the declared
    ``cfg.recipe``; the env flags given override the recipe's starting options."""
    from omninet_gym.recipe import Recipe, env_cfg_at, ineffective_deltas
    from omninet_gym.recipes import get_recipe
    from omninet_gym.registry import make_env_cfg

    recipe = get_recipe(cfg.task, cfg.robot, cfg.recipe)
    start = 0
    if resume is not None:
        from omninet_rl.checkpoints import CHECKPOINT_KEY, read_checkpoint

        loaded = read_checkpoint(resume)
        stored = loaded.get(CHECKPOINT_KEY, {}).get(RECIPE_KEY)
        if stored is not None:
            recipe = Recipe.from_dict(stored)
            if recipe != get_recipe(cfg.task, cfg.robot, recipe.name):
                print(f"[omninet] {resume} carries its own version of recipe {recipe.name!r}, which differs from "
                      "the declared one: continuing the checkpoint's", flush=True)
        start = int(loaded["iter"]) + 1
    base = make_env_cfg(cfg.task, cfg.robot, **{**recipe.env_options, **flags})
    try:
        check_algorithm_deltas(recipe)
    except ValueError as e:
        raise SystemExit(f"error: {e}") from None
    idle = ineffective_deltas(recipe, base)
    if idle:
        raise SystemExit(f"error: recipe {recipe.name}: stage deltas that change nothing: {'; '.join(idle)}")
    return RecipePlan(recipe, base, env_cfg_at(recipe, base, start, cfg.num_steps_per_env))


def save_warm_start(run_dir: Path, runner: Any, summary: dict) -> None:
    """The warm start's summary and the cloned policy itself (resumable with ``--resume <run>/model_warmstart.pt``)."""
    text = yaml.safe_dump(to_plain(summary), sort_keys=False)
    atomic_write(run_dir / "warm_start.yaml", lambda f: f.write(text.encode()))
    runner.save(str(run_dir / "model_warmstart.pt"))


def cli() -> int:
    """The ``omninet-train`` console script: :func:`main`, exit status 0 on success."""
    main()
    return 0


if __name__ == "__main__":
    main()
