"""The evaluation's trials: its settings (``EvalCfg``), the env a trial runs in, and one command's K trials."""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from omninet_gym import make_env
from omninet_gym.mdp.jump import MIN_RISE
from omninet_gym.tasks.presets import make_eval_cfg
from omninet_rl.deploy.controller import ControlLoop, DirectLoop, SwitchCfg
from omninet_rl.deploy.policy import (
    Agent,
    motor_for,
    require_compatible,
)
from omninet_rl.evaluation.commands import (
    CommandChecker,
    EvalCommand,
)
from omninet_rl.evaluation.metrics import (
    find_jumps,
    leg_length,
    torque_limits,
    trial_metrics,
)
from omninet_rl.evaluation.rollout import rollout
from omninet_rl.evaluation.trace import Trace
from omninet_rl.overrides import apply_overrides
from omninet_rl.overrides.flags import config_overrides

TRAINING_SEEDS_HINT = "train.py seeds rank r with seed + r (default seed 1)"

@dataclass
class EvalCfg:
    """How the evaluation runs."""

    trials: int = 5
    """Trials K per command (paper: 5 experiments)."""
    duration_s: float = 4.0
    """Seconds each trial holds the command (after settling)."""
    settle_s: float = 0.6
    """Seconds of stand command first, so every trial starts standing (at 0.6 s a robot dropped from the randomised
    initial state may still bounce: see docs/evaluation.md)."""
    seed: int = 10_000
    """Env seed of the first command; command j uses seed + j (far from the training seeds)."""
    randomize: bool = True
    """Apply the training domain randomisation (Table II) and initial-state noise, so trials differ."""
    terrain: str = "flat"
    """``flat`` or ``rough``."""
    roughness: float | None = None
    """Peak-to-peak bump height [m] of the rough terrain (None: the env's, 0.04)."""
    device: str = "cpu"
    """Torch device of the evaluation env (policies run on the CPU; observations and actions are moved)."""
    env_fields: dict[str, Any] = dataclasses.field(default_factory=dict)
    """``EnvCfg`` fields by dotted path (``--env.<path> VALUE``), set last on the evaluation env."""
    motor: str | None = None
    """Motor model of the evaluation env (``omninet_robots.MOTORS``; None: the one the policy was trained on, the
    robot's default for an agent without a contract); a policy may be scored on another than its own."""
    terminations: str = "paper"
    """Contact set that ends a trial as a fall: ``paper`` (trunk, hip, thigh, calf) or ``authors`` (no calf)."""
    controller: bool = False
    """Run each trial through :class:`~omninet_rl.deploy.controller.ControlLoop` (jump -> stand switching)."""
    landing_window_s: float = 0.2
    """Seconds after touch-down that still belong to a jump (landing phase; max speed and peak torques)."""
    min_rise: float = MIN_RISE
    """A flight is a jump when the base rises at least this much [m] above its lift-off height (a stumble or a
    sag with all feet briefly off the ground is not); the training's rule (``omninet_gym.mdp.jump.MIN_RISE``)."""
    plots: bool = True
    """Write the PNGs (height over a jump, angles and torques with phase bands)."""

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> EvalCfg:
        """From the flags of :func:`add_eval_args` (plus ``--terrain`` and ``--controller``)."""
        return cls(trials=args.trials, duration_s=args.duration, settle_s=args.settle, seed=args.eval_seed,
                   randomize=not args.no_randomize,
                   terrain=args.terrain, controller=args.controller, plots=not args.no_plots,
                   terminations=args.terminations, motor=args.motor, device=args.device,
                   roughness=getattr(args, "roughness", None), env_fields=config_overrides(args, "env"))




def eval_env_cfg(task: str, robot: str, terrain: str = "flat", randomize: bool = False,
                 terminations: str = "paper", motor: str | None = None, roughness: float | None = None,
                 env_fields: Mapping[str, Any] | None = None) -> Any:
    """The evaluation env preset (``omninet_gym.tasks.presets.make_eval_cfg``) with ``env_fields`` (dotted
    ``EnvCfg`` paths) set last."""
    cfg = make_eval_cfg(task, robot, terrain=terrain, randomize=randomize, terminations=terminations, motor=motor,
                        roughness=roughness)
    return apply_overrides(cfg, env_fields) if env_fields else cfg


# -- running ------------------------------------------------------------------------------------------------
def nan_to_none(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: nan_to_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [nan_to_none(v) for v in x]
    return x


def open_trials(agent: Agent, task: str, robot: str, cfg: EvalCfg, env_seed: int, trot_agent: Agent | None = None,
                switch_cfg: SwitchCfg | None = None) -> tuple[Any, Any]:
    """The evaluation env of ``cfg`` (one robot per trial) and the control loop that drives it (the switching
    controller with ``cfg.controller``), with both policies checked against the env; the caller closes the env."""
    env = make_env(task, robot, num_envs=cfg.trials, seed=env_seed, device=cfg.device,
                   cfg=eval_env_cfg(task, robot, cfg.terrain, cfg.randomize, cfg.terminations,
                                    motor_for(agent, cfg.motor), cfg.roughness, cfg.env_fields))
    try:
        require_compatible(agent, env.deployment_info(), task)
        if trot_agent is not None:
            require_compatible(trot_agent, env.deployment_info(), None, role="trot policy")
    except BaseException:
        env.close()
        raise
    loop: Any = ControlLoop(env, agent, trot_agent, switch_cfg) if cfg.controller else DirectLoop(env, agent)
    return env, loop


def run_command(agent: Agent, command: EvalCommand, task: str, robot: str, cfg: EvalCfg, env_seed: int,
                trot_agent: Agent | None = None, switch_cfg: SwitchCfg | None = None,
                checker: CommandChecker | None = None) -> tuple[list[dict[str, Any]], Trace, Any]:
    """K trials of one command; returns per-trial results, the trace and the (closed) env's facts."""
    env, loop = open_trials(agent, task, robot, cfg, env_seed, trot_agent, switch_cfg)
    try:
        dt = env.step_dt
        settle = round(cfg.settle_s / dt)
        steps = settle + round(cfg.duration_s / dt)
        stand = np.array([0.0, 0.0, 0.0, env.cfg.commands.stand_height])
        user = np.tile(command.array(), (cfg.trials, 1))
        if checker is not None:
            checker.check(user)
        trace = Trace(cfg.trials, dt)
        settled = np.tile(stand, (cfg.trials, 1))
        result = rollout(env, loop, lambda k: settled if k < settle else user, steps, trace)
        terminated = result.terminated
        bl, ll, lim = env.robot.body_length, leg_length(env.model), torque_limits(env.model)
        results = []
        for i in range(cfg.trials):
            tr = trace.env(i)
            jumps = find_jumps(tr, i, dt, bl, ll, cfg.landing_window_s, start_step=settle, min_rise=cfg.min_rise)
            m = trial_metrics(tr, jumps, lim, start_step=settle)
            results.append({
                "env": i,
                "env_seed": env_seed,
                "fell": bool(terminated[i]),
                "steps": len(tr["active"]),
                "num_jumps": len(jumps),
                "num_success": int(sum(j.success for j in jumps)),
                "num_switches": int(tr["switched"].sum()) if cfg.controller else None,
                "metrics": m,
                "jumps": [dataclasses.asdict(j) for j in jumps],
            })
        facts = {"dt": dt, "settle_steps": settle, "body_length": bl, "leg_length": ll, "torque_limits": lim.tolist(),
                 "motor": env.motor_limits.to_dict()}
        return results, trace, facts
    finally:
        env.close()


__all__ = ["EvalCfg", "eval_env_cfg", "open_trials", "run_command"]
