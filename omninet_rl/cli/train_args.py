"""``train.py``'s command line: its flags, the generated ``--env.*`` / ``--train.*`` config flags, and the
resolution of a parsed command line into a validated :class:`~omninet_rl.config.TrainCfg`."""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence

import torch
from omninet_robots import MOTORS

from omninet_gym.registry import DEFAULT_RECIPE, TASK_IDS, get_recipe
from omninet_gym.tasks.presets import REWARD_PRESETS, make_cfg
from omninet_rl.config import LOGGERS, PRESET_TASKS, PRESETS, ROBOTS, TASKS, TrainCfg, make_train_cfg
from omninet_rl.modules.estimator import OBS_VARIANTS
from omninet_rl.overrides import apply_overrides
from omninet_rl.overrides.flags import add_config_args, config_overrides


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


def peek_task(argv: Sequence[str] | None) -> tuple[str, str]:
    """The (task, robot) ``argv`` names (``--task``, ``--robot``, ``--preset``; defaults jump, go2), so that the
    ``--env.*`` flags are those of that task's config. A name that is not a task is left for :func:`resolve_task`
    to report."""
    pre = argparse.ArgumentParser(add_help=False)
    for flag in ("--task", "--robot", "--preset"):
        pre.add_argument(flag, default=None)
    known, _ = pre.parse_known_args(list(argv or []))
    task = known.task or PRESET_TASKS.get(known.preset or "", "jump")
    robot = known.robot if known.robot in ROBOTS else "go2"
    if task in TASK_IDS:
        task, robot = TASK_IDS[task].task, TASK_IDS[task].robot
    return (task if task in TASKS else "jump"), robot


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The CLI; every flag documented (``python train.py --help``); ``--help-config`` lists the generated
    ``--env.<path>`` flags of the task ``argv`` names and the ``--train.<path>`` flags."""
    p = argparse.ArgumentParser(
        allow_abbrev=False,  # a mistyped --env.* / --train.* path must not silently match a longer one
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
                   "under torchrun cuda becomes cuda:<LOCAL_RANK> (NCCL); cpu runs every rank on the CPU (gloo)")
    p.add_argument("--seed", type=int, default=None, metavar="S", help="base seed (default 1); rank r uses S+r")
    p.add_argument("--resume", default=None, metavar="PATH|latest",
                   help="continue from a checkpoint file, a run folder (its last checkpoint) or 'latest' (the newest "
                   "checkpoint of this task-robot); restores weights, optimizer, normalisers, learning rate and "
                   "continues at the next iteration, in a new run folder")
    p.add_argument("--save-interval", type=_positive_int, default=None, metavar="K",
                   help="checkpoint (and export) every K iterations (default: from the preset, 50; 25 with a recipe)")
    p.add_argument("--run-name", default="", metavar="NAME",
                   help="suffix of the run folder <timestamp>_<NAME> (with --resume: the resumed run's name unless "
                   "given)")
    p.add_argument("--logger", choices=LOGGERS, default="tensorboard",
                   help="tensorboard (default) or wandb (needs `pip install wandb`; project from WANDB_PROJECT, "
                   "default 'omninet')")
    p.add_argument("--preset", choices=PRESETS, default=None,
                   help="paper: 4096 envs, 5000 iterations, fp32; cpu: sized for a 2-core machine "
                   "(docs/notes/design.md), bf16 update; trot: the trot "
                   "partner (--task trot) (default: cpu on a CPU device, paper on CUDA)")
    p.add_argument("--recipe", default=None, metavar="NAME",
                   help="training recipe (omninet_gym.tasks.<task>.config.<robot>): the stages the run goes through, "
                        "from nothing to the exported policy. Jump: omni (default; the omnidirectional, "
                        "height-commanded jump), athletic (Go2: omni, then long and half-turn jumps) or paper "
                        "(Table I, one stage); none: the preset alone. The trot task has no recipe")
    p.add_argument("--rewards", default=None, choices=list(REWARD_PRESETS), metavar="PRESET",
                   help="env reward preset: " + ", ".join(REWARD_PRESETS) + " (omninet_gym.tasks.presets; default: "
                        "paper for jump, trot for trot; the shipped jump policies use flight_authors)")
    p.add_argument("--terrain", choices=["flat", "rough"], default=None,
                   help="ground to train on: flat (default) or rough (height field)")
    p.add_argument("--backend", choices=["cpu", "warp"], default=None,
                   help="simulation backend: cpu (MuJoCo batch, default) or warp (MuJoCo Warp, for --device cuda)")
    p.add_argument("--estimator-xy", choices=["spawn", "window"], default=None,
                   help="frame of the estimator's base x, y target: spawn (displacement from the spawn point, default) "
                        "or window (displacement over the 20-frame history, heading frame); docs/tasks.md")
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
                   help="demos: clone scripted hops into actor, estimator and critic before PPO "
                        "(omninet_rl.training.start; ignored with --resume)")
    p.add_argument("--init-policy", default=None, metavar="X.onnx|shipped",
                   help="start from an exported policy's actor and estimator (a critic warm-up first); 'shipped' = the "
                        "robot's shipped policy of the task (a fine-tune: it replaces a recipe's warm start; ignored "
                        "with --resume)")
    p.add_argument("--epochs", type=_positive_int, default=None, metavar="E",
                   help="PPO epochs over each rollout (default: from the preset, 5 as the authors; fewer = faster "
                        "iterations, less reuse per sample: docs/notes/benchmarks.md)")
    p.add_argument("--mini-batches", type=_positive_int, default=None, metavar="M",
                   help="PPO mini-batches per epoch (default: from the preset, 4)")
    p.add_argument("--desired-kl", type=_positive_float, default=None, metavar="KL",
                   help="target KL of the adaptive learning rate (default: from the preset, 0.01 as the authors; "
                        "larger = larger steps per update)")
    p.add_argument("--symmetry", action="store_true",
                   help="rsl-rl's left/right mirror data augmentation (omninet_rl.modules.symmetry): every mini-batch "
                        "also trains on its mirror image")
    p.add_argument("--obs-variant", choices=list(OBS_VARIANTS), default="ours",
                   help="actor input, paper Fig. 9: ours [P,H,v,o], no-vel [P,H,o], only-vel [v,o], pure-ppo [o]")
    task, robot = peek_task(argv)
    add_config_args(p, "env", make_cfg(task, robot), f"env config ({task} on {robot}; set on every env of the run)")
    add_config_args(p, "train", TrainCfg(), "training config (applied after the preset and the flags above)")
    return p


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """``argv`` parsed; a mistyped ``--env.*`` / ``--train.*`` flag is refused naming the closest valid ones."""
    parser = build_parser(argv)
    args, unknown = parser.parse_known_args(argv)
    for token in unknown:
        path = token[2:].split("=", 1)[0]
        root = {"env": make_cfg(*peek_task(argv)), "train": TrainCfg()}.get(path.split(".", 1)[0])
        if token.startswith("--") and "." in path and root is not None:
            try:
                apply_overrides(root, {path.split(".", 1)[1]: None})
            except ValueError as e:
                parser.error(f"{token}: {e}")
    if unknown:
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    return args


def resolve_task(args: argparse.Namespace) -> None:
    """``--task`` as a task name or a registered id (which also names the robot); fills in ``args.robot``. No
    ``--task``: the preset's own (``trot`` for ``--preset trot``), else ``jump``."""
    if args.task is None:
        args.task = PRESET_TASKS.get(getattr(args, "preset", None) or "", "jump")
    if args.task in TASKS:
        args.robot = args.robot or "go2"
        return

    if args.task not in TASK_IDS:
        raise SystemExit(f"error: --task {args.task!r}: not a task ({', '.join(TASKS)}) or a registered id "
                         f"({', '.join(sorted(TASK_IDS))})")
    entry = TASK_IDS[args.task]
    task, robot = entry.task, entry.robot
    if entry.play:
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
        apply_recipe_choice(cfg, args.recipe, args.max_iterations, args.save_interval)
        cfg = apply_overrides(cfg, config_overrides(args, "train"))
        cfg.env_fields = config_overrides(args, "env")
        apply_overrides(make_cfg(cfg.task, cfg.robot), cfg.env_fields)  # an unknown path or bad value fails here
        return cfg.validate()
    except ValueError as e:  # a preset/task pair that does not fit, a bad value
        raise SystemExit(f"error: {e}") from None


def apply_recipe_choice(cfg: TrainCfg, name: str | None, max_iterations: int | None,
                        save_interval: int | None = None) -> None:
    """Set ``cfg.recipe`` from ``--recipe`` (None: the task's default recipe, unless the preset trains without one;
    ``none``: no recipe) and, with a recipe, the run length (the recipe's total unless ``--max-iterations``) and a
    checkpoint every 25 iterations (unless ``--save-interval``)."""

    if name == "none" or (name is None and (cfg.preset in PRESET_TASKS or (cfg.task, cfg.robot) not in DEFAULT_RECIPE)):
        cfg.recipe = None
        return
    if cfg.preset in PRESET_TASKS:
        raise ValueError(f"--recipe {name} and --preset {cfg.preset} both define the run; choose one")
    recipe = get_recipe(cfg.task, cfg.robot, name)
    cfg.recipe = recipe.name
    if max_iterations is None:
        cfg.max_iterations, cfg.chain_total = recipe.total, True
    if save_interval is None:
        cfg.save_interval = 25


__all__ = ["apply_recipe_choice", "build_parser", "parse_args", "peek_task", "resolve_cfg", "resolve_task"]
