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
# MuJoCo's threads and from other processes (docs/notes/benchmarks.md, "The `cpu` preset, sized"). Set it yourself to
# override.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import importlib.util
import signal
import sys
from pathlib import Path
from typing import Any

import torch
import yaml

from omninet_rl.checkpoints import (
    CheckpointError,
    atomic_write,
    checkpoint_run_name,
    remove_stale_temp_files,
    resolve_checkpoint,
)
from omninet_rl.cli.train_args import parse_args, resolve_cfg
from omninet_rl.config import TrainCfg, make_train_cfg
from omninet_rl.rsl import OmniNetRunner
from omninet_rl.rsl.runner import TrainingInterrupted
from omninet_rl.training.launch import (
    EnvFactory,
    StopOnSignal,
    experiment_dir,
    make_gym_env,
    new_run_dir,
    resolve_distributed,
    save_warm_start,
    seed_everything,
    write_config,
)
from omninet_rl.training.recipe import RECIPE_KEY, RecipePlan, plan_recipe, run_recipe
from omninet_rl.training.start import start_from_policy, warm_start

DEFAULT_LOG_ROOT = Path("logs")



def main(argv: list[str] | None = None, *, log_root: str | os.PathLike = DEFAULT_LOG_ROOT,
         env_factory: EnvFactory | None = None) -> Path | None:
    """Run training; returns the run folder (None on ranks other than 0). ``env_factory`` is for tests."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_args(argv)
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
            if not args.run_name:  # the resumed piece keeps the run's name: <timestamp>_<name> again
                cfg.run_name = checkpoint_run_name(resume)
        except CheckpointError as e:
            raise SystemExit(f"error: --resume {args.resume}: {e}") from None
        remove_stale_temp_files(resume.parent)  # what a killed save left behind

    seed_everything(cfg.seed)
    factory = env_factory or make_gym_env
    flags = {k: getattr(args, k) for k in ("rewards", "backend", "estimator_xy", "terminations", "commands", "motor",
                                           "terrain") if getattr(args, k) is not None}
    fields: dict[str, Any] = {"env_fields": cfg.env_fields} if cfg.env_fields else {}  # --env.<path> VALUE
    try:
        named = args.recipe if args.recipe is not None else (None if resume is not None else cfg.recipe)
        plan = None
        if cfg.recipe is not None:  # the stages' algorithm deltas are checked against the preset, not the flags
            plan = plan_recipe(cfg.task, cfg.robot, named, flags, resume, cfg.num_steps_per_env,
                               algorithm=make_train_cfg(cfg.preset, robot=cfg.robot).algorithm)
    except ValueError as e:
        raise SystemExit(f"error: {e}") from None
    if plan is not None:
        cfg.recipe = plan.recipe.name  # a resume may continue the checkpoint's recipe
    if plan is None:
        env = factory(task=cfg.task, robot=cfg.robot, num_envs=cfg.num_envs, device=cfg.device, seed=cfg.seed,
                      **flags, **fields)
    else:
        env = factory(task=cfg.task, robot=cfg.robot, num_envs=cfg.num_envs, device=cfg.device, seed=cfg.seed,
                      cfg=plan.first_env_cfg, **fields)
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
            total = plan.recipe.total if plan is not None else cfg.max_iterations
            left = total - runner.current_learning_iteration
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
        env.close()  # pyright: ignore[reportAttributeAccessIssue]  (OmniNetVecEnv closes its env)
    return run_dir


def train_loop(runner: Any, cfg: TrainCfg, plan: RecipePlan | None, factory: EnvFactory, run_dir: Path | None,
               warm_by_recipe: bool, start: int) -> int:
    """Run the iterations of this invocation (a recipe's stages, or the preset's loop); returns the last one."""
    if plan is None:
        runner.learn(cfg.max_iterations, init_at_random_ep_len=cfg.init_at_random_ep_len)
        return runner.current_learning_iteration

    def build_env(env_cfg: Any, stage: int) -> Any:
        fields: dict[str, Any] = {"env_fields": cfg.env_fields} if cfg.env_fields else {}
        return factory(task=cfg.task, robot=cfg.robot, num_envs=cfg.num_envs, device=cfg.device,
                       seed=cfg.seed + 1000 * stage, cfg=env_cfg, **fields)

    def recipe_warm_start(r: Any) -> None:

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


def cli() -> int:
    """The ``omninet-train`` console script: :func:`main`, exit status 0 on success."""
    main()
    return 0


if __name__ == "__main__":
    main()
