"""Evaluation: K trials per command, the paper's jump metrics (Table III/IV), ``eval.json`` + ``eval.md`` + PNGs.

    python -m omninet_rl.evaluate --checkpoint latest                 # default command set, 5 trials each
    python -m omninet_rl.evaluate --policy exported/policy.onnx --trials 10 --out eval/run1
    python -m omninet_rl.evaluate --agent zero --trials 2 --duration 1  # smoke test without a policy

A trial is one robot of a batched env: it stands for ``settle_s`` with the stand command, then holds the command
for ``duration_s``; every jump (flight) it completes in that time is measured. Trials of command ``j`` use env seed
``seed + j`` (the K robots of that env draw different initial states and, with ``randomize``, different Table II
parameters), far from the training seeds (train.py uses seed 1 + rank). Per trial, each metric is the mean over its
jumps; the summary is the mean and sample std over trials (the paper's "mean (std)" of 5 experiments).

Metric definitions follow docs/sources.md §S8 (simulation, per jump):

* take-off = last step with any foot in raw contact (vertical force > 1 N) before the flight, touch-down = the
  first contact step after it (the env's ``JumpTracker``); the jump window runs from the start of the take-off
  phase (``Phase.TAKEOFF``) to ``landing_window_s`` after touch-down;
* success: apex within +-0.04 m of the height command (paper eq. 5, the env's rule);
* a flight is a jump when the base rises ``min_rise`` (2 cm) above its lift-off height;
* apex height: highest base height above ground in the flight; max base speed: max ||v_base|| (3-D, world) in the
  jump window; min feet height (body frame): the largest per-step mean of the four feet's body-frame z during the
  flight (the moment of maximum tuck, the only reading that matches the paper's -0.05 m); aerial time: steps with
  no foot in raw contact x control dt;
* forward / lateral distance: base displacement take-off -> touch-down in the heading frame at take-off; jump length
  = its norm, also divided by the body length (Table III) and by the leg length (thigh + calf);
* yaw per jump: unwrapped heading change take-off -> touch-down [deg];
* per jump cycle (this lift-off to the next): forward / lateral displacement in the heading frame at lift-off, the
  heading change, and the direction error between the displacement and the commanded planar velocity [deg];
* peak torques: max |tau| per joint in the jump window, reported per joint type (max over legs) and as a fraction
  of the actuator limit;
* estimator RMSE of base height, the 4 foot heights and the body velocity over all steps after settling.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import os
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from .controller import ControlLoop, DirectLoop, SwitchCfg
from .policy import Agent, PolicyError, load_agent, require_compatible, trained_ranges

JOINT_TYPES: tuple[str, ...] = ("hip", "thigh", "calf")
LEG_NAMES: tuple[str, ...] = ("FL", "FR", "RL", "RR")
TAKEOFF_PHASE = 1
"""``omninet_gym.jump.Phase.TAKEOFF`` (kept numeric so this module imports without the env)."""

TRAINING_SEEDS_HINT = "train.py seeds rank r with seed + r (default seed 1)"

WIDE_COMMAND_RANGES: dict[str, tuple[float, float]] = {
    "lin_vel_x": (-5.0, 5.0),
    "lin_vel_y": (-5.0, 5.0),
    "yaw_rate": (-20.0, 20.0),
    "height": (0.0, 2.0),
}
"""Command ranges of play/eval envs: wide, so the env never clips; leaving the *trained* ranges is warned about
as extrapolation by :class:`CommandChecker` instead."""

COMMAND_COLUMNS: tuple[str, ...] = ("lin_vel_x", "lin_vel_y", "yaw_rate", "height")


@dataclass(frozen=True)
class EvalCommand:
    """One evaluation command."""

    name: str
    """Label used in tables and file names."""
    vx: float = 0.0
    """Forward velocity [m/s]."""
    vy: float = 0.0
    """Lateral velocity [m/s]."""
    yaw_rate: float = 0.0
    """Yaw rate [rad/s]."""
    height: float = 0.66
    """Height command [m] (apex of the base)."""

    def array(self) -> np.ndarray:
        return np.array([self.vx, self.vy, self.yaw_rate, self.height], np.float64)


DEFAULT_COMMANDS: tuple[EvalCommand, ...] = (
    EvalCommand("up-0.66", height=0.66),  # Fig. 3A / 5 left
    EvalCommand("up-0.52", height=0.52),  # Fig. 3B / 5 right
    EvalCommand("forward-0.65", vx=1.0, height=0.65),  # Table IV: "0.65 m forward-jump task"
    EvalCommand("side-0.55", vy=0.5, height=0.55),  # versatile jump (III-C-2)
    EvalCommand("yaw-0.60", yaw_rate=0.8, height=0.60),  # yaw-turning jump within the trained yaw range
)
"""The default command set: the paper's up-jumps, its Table IV forward jump, a side and a yaw jump."""


@dataclass
class EvalCfg:
    """How the evaluation runs."""

    trials: int = 5
    """Trials K per command (paper: 5 experiments)."""
    duration_s: float = 4.0
    """Seconds each trial holds the command (after settling)."""
    settle_s: float = 0.6
    """Seconds of stand command first, so every trial starts standing."""
    seed: int = 10_000
    """Env seed of the first command; command j uses seed + j (far from the training seeds)."""
    randomize: bool = True
    """Apply the training domain randomisation (Table II) and initial-state noise, so trials differ."""
    terrain: str = "flat"
    """``flat`` or ``rough``."""
    motor: str = "dcmotor"
    """Motor model of the evaluation env (``omninet_robots.MOTORS``); a policy may be scored on another than its own."""
    terminations: str = "paper"
    """Contact set that ends a trial as a fall: ``paper`` (trunk, hip, thigh, calf) or ``authors`` (no calf)."""
    controller: bool = False
    """Run each trial through :class:`~omninet_rl.controller.ControlLoop` (jump -> stand switching)."""
    landing_window_s: float = 0.2
    """Seconds after touch-down that still belong to a jump (landing phase; max speed and peak torques)."""
    min_rise: float = 0.02
    """A flight is a jump when the base rises at least this much [m] above its lift-off height (a stumble or a
    sag with all feet briefly off the ground is not)."""
    plots: bool = True
    """Write the PNGs (height over a jump, angles and torques with phase bands)."""

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> EvalCfg:
        """From the flags of :func:`add_eval_args` (plus ``--terrain`` and ``--controller``)."""
        return cls(trials=args.trials, duration_s=args.duration, seed=args.eval_seed, randomize=not args.no_randomize,
                   terrain=args.terrain, controller=args.controller, plots=not args.no_plots,
                   terminations=args.terminations, motor=args.motor)


# -- recording ----------------------------------------------------------------------------------------------
class Trace:
    """Per-step arrays of N robots, recorded right before each ``env.step`` (state s_k, estimate of s_k)."""

    FIELDS = ("base_height", "base_xy", "speed", "yaw", "feet_z_body", "feet_height", "lin_vel_b", "q", "qd", "tau",
              "at_limit",
              "phase", "contact", "touchdown", "success", "apex", "command", "user_command", "est", "target",
              "active", "mode", "net", "switched")

    def __init__(self, num_envs: int, dt: float):
        self.num_envs = num_envs
        self.dt = dt
        self._rows: dict[str, list[np.ndarray]] = {k: [] for k in self.FIELDS}
        self._arrays: dict[str, np.ndarray] | None = None

    def record(self, env: Any, decision: Any, user_cmd: np.ndarray, active: np.ndarray) -> None:
        """Append one step: the env's state and jump flags, the decision's estimate/command, the user command."""
        s, j = env.state, env.jump
        n = self.num_envs
        mode = decision.mode if decision.mode is not None else np.full(n, -1)
        net = decision.net if decision.net is not None else np.full(n, -1)
        switched = decision.switched if decision.switched is not None else np.zeros(n, bool)
        row = {
            "base_height": s.base_height,
            "base_xy": s.base_pos[:, :2],
            "speed": s.base_lin_vel_w.norm(dim=-1),
            "yaw": s.yaw,
            "feet_z_body": s.foot_pos_b[..., 2].mean(dim=-1),
            "feet_height": s.foot_height,
            "lin_vel_b": s.base_lin_vel_b,
            "q": s.joint_pos,
            "qd": s.joint_vel,
            "tau": s.joint_torque,
            # delivering the most the motor allows at this speed (3 % of stall: the torque was computed at the
            # last substep's start, the speed is read at its end)
            "at_limit": env.motor_limits.at_limit(s.joint_vel, s.joint_torque, env.randomizer.motor_strength, 0.03),
            "phase": j.phase,
            "contact": j.contact,
            "touchdown": j.touchdown,
            "success": j.success,
            "apex": j.apex,
            "command": env.commands.command,
            "user_command": user_cmd,
            "est": decision.estimates,
            "target": env.get_observations()["estimator_target"],
            "active": active,
            "mode": mode,
            "net": net,
            "switched": switched,
        }
        for k, v in row.items():
            arr = v.detach().cpu().numpy() if isinstance(v, torch.Tensor) else np.asarray(v)
            self._rows[k].append(np.array(arr, copy=True))
        self._arrays = None

    def __len__(self) -> int:
        return len(self._rows["active"])

    @property
    def arrays(self) -> dict[str, np.ndarray]:
        """Each field stacked to (T, N, ...)."""
        if self._arrays is None:
            self._arrays = {k: np.stack(v) if v else np.zeros((0, self.num_envs)) for k, v in self._rows.items()}
        return self._arrays

    def env(self, i: int) -> dict[str, np.ndarray]:
        """Robot ``i``'s arrays (T_i, ...), cut at its first inactive step (fall or end)."""
        a = self.arrays
        active = a["active"][:, i].astype(bool)
        stop = int(np.argmin(active)) if not active.all() else len(active)
        return {k: v[:stop, i] for k, v in a.items()}


# -- per-jump metrics ---------------------------------------------------------------------------------------
@dataclass
class JumpRecord:
    """One measured jump of one robot (definitions in the module docstring)."""

    env: int
    takeoff_start: int
    """Step where the take-off phase began."""
    liftoff: int
    """Last step with foot contact before the flight."""
    touchdown: int
    """First contact step after the flight."""
    window_end: int
    """Last step of the jump window (touch-down + landing window)."""
    command: list[float]
    success: bool
    apex_height: float
    max_base_speed: float
    min_feet_height_body: float
    aerial_time: float
    forward_distance: float
    lateral_distance: float
    jump_length: float
    jump_length_over_body: float
    jump_length_over_leg: float
    yaw_per_jump_deg: float
    cycle_forward_distance: float
    """Heading-frame base displacement from this lift-off to the next one (a whole jump cycle) [m]; NaN for the
    last jump of a trial."""
    cycle_lateral_distance: float
    cycle_yaw_deg: float
    """Heading change over the whole cycle [deg]."""
    direction_error_deg: float
    """Angle between the commanded planar velocity and the cycle's displacement [deg]; NaN without a planar
    command or a next jump."""
    peak_torque: list[float]
    """Max |tau| per joint (12, policy order) in the jump window."""
    peak_joint_speed: list[float]
    """Max |qdot| per joint (12) in the jump window [rad/s]."""
    motor_limit_share: list[float]
    """Share of the jump window's steps each joint (12) spends on its motor's torque-speed limit."""


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def find_jumps(tr: dict[str, np.ndarray], env: int, dt: float, body_length: float, leg_length: float,
               landing_window_s: float = 0.2, start_step: int = 0, min_rise: float = 0.02) -> list[JumpRecord]:
    """Segment one robot's trace (``Trace.env(i)``) into jumps; flights lifting off before ``start_step``
    (settling) or rising less than ``min_rise`` above the lift-off height are skipped."""
    contact_any = np.asarray(np.any(np.asarray(tr["contact"]).reshape(len(tr["contact"]), -1), axis=1), dtype=bool)
    t_len = len(contact_any)
    landing = max(0, round(landing_window_s / dt))
    out: list[JumpRecord] = []
    prev_td = -1
    liftoffs: list[int] = []
    for td in np.flatnonzero(tr["touchdown"]):
        td = int(td)
        f0 = td
        while f0 - 1 >= 0 and not contact_any[f0 - 1]:
            f0 -= 1
        lo = f0 - 1
        if f0 == td or lo < 0 or lo < start_step:
            prev_td = td
            continue
        apex = float(tr["base_height"][f0 : td + 1].max())
        if apex < tr["base_height"][lo] + min_rise:
            prev_td = td
            continue
        ts = lo
        while ts - 1 > prev_td and tr["phase"][ts - 1] == TAKEOFF_PHASE:
            ts -= 1
        we = min(td + landing, t_len - 1)
        yaw0 = float(tr["yaw"][lo])
        d = tr["base_xy"][td] - tr["base_xy"][lo]
        fwd = math.cos(yaw0) * d[0] + math.sin(yaw0) * d[1]
        lat = -math.sin(yaw0) * d[0] + math.cos(yaw0) * d[1]
        length = float(np.hypot(d[0], d[1]))
        yaw_turn = float(np.sum(_wrap(np.diff(tr["yaw"][lo : td + 1]))))
        flight = slice(f0, td)
        liftoffs.append(lo)
        out.append(JumpRecord(
            env=env, takeoff_start=ts, liftoff=lo, touchdown=td, window_end=we,
            command=[float(x) for x in tr["command"][lo]],
            success=bool(tr["success"][td]),
            apex_height=apex,
            max_base_speed=float(tr["speed"][ts : we + 1].max()),
            min_feet_height_body=float(tr["feet_z_body"][flight].max()),
            aerial_time=(td - f0) * dt,
            forward_distance=float(fwd),
            lateral_distance=float(lat),
            jump_length=length,
            jump_length_over_body=length / body_length,
            jump_length_over_leg=length / leg_length,
            yaw_per_jump_deg=math.degrees(yaw_turn),
            cycle_forward_distance=float("nan"), cycle_lateral_distance=float("nan"), cycle_yaw_deg=float("nan"),
            direction_error_deg=float("nan"),
            peak_torque=[float(x) for x in np.abs(tr["tau"][ts : we + 1]).max(axis=0)],
            peak_joint_speed=[float(x) for x in np.abs(tr["qd"][ts : we + 1]).max(axis=0)],
            motor_limit_share=[float(x) for x in np.asarray(tr["at_limit"][ts : we + 1], np.float64).mean(axis=0)],
        ))
        prev_td = td
    for j, nxt in zip(out[:-1], liftoffs[1:]):  # a cycle: this lift-off to the next
        lo = j.liftoff
        yaw0 = float(tr["yaw"][lo])
        d = tr["base_xy"][nxt] - tr["base_xy"][lo]
        fwd = math.cos(yaw0) * d[0] + math.sin(yaw0) * d[1]
        lat = -math.sin(yaw0) * d[0] + math.cos(yaw0) * d[1]
        j.cycle_forward_distance, j.cycle_lateral_distance = float(fwd), float(lat)
        j.cycle_yaw_deg = math.degrees(float(np.sum(_wrap(np.diff(tr["yaw"][lo : nxt + 1])))))
        vx, vy = j.command[0], j.command[1]
        if math.hypot(vx, vy) > 1e-6 and math.hypot(fwd, lat) > 1e-6:
            err = math.atan2(lat, fwd) - math.atan2(vy, vx)
            j.direction_error_deg = abs(math.degrees((err + math.pi) % (2 * math.pi) - math.pi))
    return out


JUMP_METRICS: tuple[str, ...] = (
    "apex_height", "max_base_speed", "min_feet_height_body", "aerial_time", "forward_distance", "lateral_distance",
    "jump_length", "jump_length_over_body", "jump_length_over_leg", "yaw_per_jump_deg", "cycle_forward_distance",
    "cycle_lateral_distance", "cycle_yaw_deg", "direction_error_deg",
)
TORQUE_METRICS: tuple[str, ...] = tuple(f"peak_torque_{j}" for j in JOINT_TYPES) + tuple(
    f"peak_torque_ratio_{j}" for j in JOINT_TYPES)
MOTOR_METRICS: tuple[str, ...] = tuple(f"peak_joint_speed_{j}" for j in JOINT_TYPES) + tuple(
    f"motor_limit_share_{j}" for j in JOINT_TYPES)
RMSE_METRICS: tuple[str, ...] = ("estimator_rmse_height", "estimator_rmse_feet", "estimator_rmse_vel")
ALL_METRICS: tuple[str, ...] = ("success_rate", *JUMP_METRICS, *TORQUE_METRICS, *MOTOR_METRICS, *RMSE_METRICS)
"""Every per-trial metric of ``eval.json`` (summarised as mean/std over trials)."""

METRIC_LABELS: dict[str, str] = {
    "success_rate": "Success",
    "apex_height": "Max Height [m]",
    "max_base_speed": "Max Velocity [m/s]",
    "min_feet_height_body": "Min Feet Height [m]",
    "aerial_time": "Aerial Time [s]",
    "forward_distance": "Forward [m]",
    "lateral_distance": "Lateral [m]",
    "jump_length": "Length [m]",
    "jump_length_over_body": "Length / body",
    "jump_length_over_leg": "Length / leg",
    "yaw_per_jump_deg": "Yaw / jump [deg]",
    "cycle_forward_distance": "Forward / cycle [m]",
    "cycle_lateral_distance": "Lateral / cycle [m]",
    "cycle_yaw_deg": "Yaw / cycle [deg]",
    "direction_error_deg": "Direction error [deg]",
    "peak_torque_hip": "Hip [N m]",
    "peak_torque_thigh": "Thigh [N m]",
    "peak_torque_calf": "Calf [N m]",
    "peak_torque_ratio_hip": "Hip / limit",
    "peak_torque_ratio_thigh": "Thigh / limit",
    "peak_torque_ratio_calf": "Calf / limit",
    "peak_joint_speed_hip": "Hip speed [rad/s]",
    "peak_joint_speed_thigh": "Thigh speed [rad/s]",
    "peak_joint_speed_calf": "Calf speed [rad/s]",
    "motor_limit_share_hip": "Hip on limit",
    "motor_limit_share_thigh": "Thigh on limit",
    "motor_limit_share_calf": "Calf on limit",
    "estimator_rmse_height": "Height RMSE [m]",
    "estimator_rmse_feet": "Feet RMSE [m]",
    "estimator_rmse_vel": "Velocity RMSE [m/s]",
}


def _rmse(err: np.ndarray) -> float:
    if err.size == 0 or not np.isfinite(err).all():
        return float("nan")
    return float(np.sqrt(np.mean(err**2)))


def trial_metrics(tr: dict[str, np.ndarray], jumps: list[JumpRecord], torque_limits: np.ndarray,
                  start_step: int = 0) -> dict[str, float]:
    """One trial's metrics: means over its jumps, its success rate, its estimator RMSE."""
    m: dict[str, float] = {}
    m["success_rate"] = sum(j.success for j in jumps) / len(jumps) if jumps else 0.0
    for k in JUMP_METRICS:
        vals = [getattr(j, k) for j in jumps if math.isfinite(getattr(j, k))]
        m[k] = float(np.mean(vals)) if vals else float("nan")
    for t, name in enumerate(JOINT_TYPES):
        if jumps:
            peaks = np.array([j.peak_torque for j in jumps])[:, t::3]  # (jumps, 4 legs)
            per_jump = peaks.max(axis=1)
            m[f"peak_torque_{name}"] = float(per_jump.mean())
            m[f"peak_torque_ratio_{name}"] = float((peaks / torque_limits[t::3]).max(axis=1).mean())
            speeds = np.array([j.peak_joint_speed for j in jumps])[:, t::3]
            m[f"peak_joint_speed_{name}"] = float(speeds.max(axis=1).mean())
            shares = np.array([j.motor_limit_share for j in jumps])[:, t::3]
            m[f"motor_limit_share_{name}"] = float(shares.mean())  # over jumps and the four legs
        else:
            for k in ("peak_torque_", "peak_torque_ratio_", "peak_joint_speed_", "motor_limit_share_"):
                m[k + name] = float("nan")
    est, tgt = tr["est"][start_step:], tr["target"][start_step:]
    m["estimator_rmse_height"] = _rmse(est[:, 0] - tgt[:, 0])
    m["estimator_rmse_feet"] = _rmse(est[:, 3:7] - tgt[:, 3:7])
    m["estimator_rmse_vel"] = _rmse(est[:, 7:10] - tgt[:, 7:10])
    return m


def summarize(trials: Sequence[dict[str, float]]) -> dict[str, dict[str, float | int | None]]:
    """Mean and sample std over trials of every metric (NaN trials left out; ``n`` = trials counted)."""
    out: dict[str, dict[str, float | int | None]] = {}
    for k in ALL_METRICS:
        vals = np.array([t[k] for t in trials if k in t], dtype=np.float64)
        vals = vals[np.isfinite(vals)]
        n = int(vals.size)
        out[k] = {
            "mean": float(vals.mean()) if n else None,
            "std": float(vals.std(ddof=1)) if n > 1 else (0.0 if n == 1 else None),
            "n": n,
        }
    return out


def leg_length(model: Any) -> float:
    """Thigh + calf length of the FL leg [m] from the model (calf joint and foot offsets)."""
    return float(np.linalg.norm(model.body("FL_calf").pos) + np.linalg.norm(model.body("FL_foot").pos))


def torque_limits(model: Any) -> np.ndarray:
    """(12,) actuator torque limits [N m], policy order."""
    return np.abs(np.asarray(model.actuator_forcerange)[:, 1]).astype(np.float64)


# -- commands and extrapolation -----------------------------------------------------------------------------
class CommandChecker:
    """Warns once per command column when a command leaves the range the policy was trained on."""

    def __init__(self, ranges: np.ndarray, jump_min_height: float, stand_height: float):
        self.ranges = np.asarray(ranges, np.float64).reshape(4, 2)
        self.jump_min_height = jump_min_height
        self.stand_height = stand_height
        self.warned: set[str] = set()
        self.messages: list[str] = []

    def outside(self, cmd: np.ndarray) -> list[str]:
        """Messages for every column of ``cmd`` (4,) outside the trained ranges."""
        msgs = []
        for c, name in enumerate(COMMAND_COLUMNS):
            v = float(cmd[c])
            lo, hi = self.ranges[c]
            if c == 3 and v < self.jump_min_height:  # any stand/trot height is the stand class
                continue
            if c == 3:
                lo = max(lo, self.jump_min_height)
            if v < lo - 1e-6 or v > hi + 1e-6:
                msgs.append(f"command {name}={v:g} is outside the trained range [{lo:g}, {hi:g}]: extrapolation, "
                            "the policy never saw it in training")
        return msgs

    def check(self, cmd: np.ndarray, warn: bool = True) -> list[str]:
        """Messages (once per command column) about out-of-range values in commands (n, 4) or (4,); with ``warn``
        also issued as ``UserWarning``. The commands still run: out of range is extrapolation, not an error."""
        new = []
        for row in np.atleast_2d(cmd):
            for msg in self.outside(row):
                key = msg.split("=")[0]
                if key not in self.warned:
                    self.warned.add(key)
                    new.append(msg)
                    if warn:
                        warnings.warn(msg, stacklevel=2)
        self.messages += new
        return new


def eval_env_cfg(task: str, robot: str, terrain: str = "flat", randomize: bool = False,
                 terminations: str = "paper", motor: str = "dcmotor") -> Any:
    """The play config (long episodes, no command resampling) with wide command ranges (extrapolation is
    warned about, never clipped) and optionally the training randomisation."""
    from omninet_gym import make_cfg
    from omninet_gym.tasks import with_terminations

    cfg = make_cfg(task, robot, play=True)
    cfg.motor = motor
    if randomize:
        cfg.randomization = make_cfg(task, robot).randomization
    c = cfg.commands
    c.lin_vel_x, c.lin_vel_y = WIDE_COMMAND_RANGES["lin_vel_x"], WIDE_COMMAND_RANGES["lin_vel_y"]
    c.yaw_rate, c.height = WIDE_COMMAND_RANGES["yaw_rate"], WIDE_COMMAND_RANGES["height"]
    c.height_levels = None
    cfg.terrain = dataclasses.replace(cfg.terrain, type=terrain)
    return with_terminations(cfg, terminations)


def default_ranges(task: str, robot: str) -> np.ndarray:
    """(4, 2) command ranges of the training preset (when a policy's JSON has none)."""
    from omninet_gym import make_cfg

    c = make_cfg(task, robot).commands
    hs = list(c.height_levels) if c.height_levels else list(c.height)
    hs.append(c.stand_height)
    return np.array([c.lin_vel_x, c.lin_vel_y, c.yaw_rate, [min(hs), max(hs)]], np.float64)


# -- running ------------------------------------------------------------------------------------------------
def _nan_to_none(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _nan_to_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_nan_to_none(v) for v in x]
    return x


def run_command(agent: Agent, command: EvalCommand, task: str, robot: str, cfg: EvalCfg, env_seed: int,
                trot_agent: Agent | None = None, switch_cfg: SwitchCfg | None = None,
                checker: CommandChecker | None = None) -> tuple[list[dict[str, Any]], Trace, Any]:
    """K trials of one command; returns per-trial results, the trace and the (closed) env's facts."""
    from omninet_gym import make_env

    env = make_env(task, robot, num_envs=cfg.trials, seed=env_seed,
                   cfg=eval_env_cfg(task, robot, cfg.terrain, cfg.randomize, cfg.terminations, cfg.motor))
    try:
        require_compatible(agent, env.deployment_info(), task)
        if trot_agent is not None:
            require_compatible(trot_agent, env.deployment_info(), None, role="trot policy")
        loop: Any = ControlLoop(env, agent, trot_agent, switch_cfg) if cfg.controller else DirectLoop(env, agent)
        dt = env.step_dt
        settle = round(cfg.settle_s / dt)
        steps = settle + round(cfg.duration_s / dt)
        stand = np.array([0.0, 0.0, 0.0, env.cfg.commands.stand_height])
        user = np.tile(command.array(), (cfg.trials, 1))
        if checker is not None:
            checker.check(user)
        trace = Trace(cfg.trials, dt)
        active = np.ones(cfg.trials, bool)
        terminated = np.zeros(cfg.trials, bool)
        for k in range(steps):
            cmd = np.tile(stand, (cfg.trials, 1)) if k < settle else user
            d = loop.act(cmd)
            trace.record(env, d, cmd, active)
            _, _, term, trunc, _ = env.step(d.actions)
            done = (term | trunc).cpu().numpy()
            terminated |= term.cpu().numpy() & active
            active &= ~done
            if not active.any():
                break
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


def evaluate(agent: Agent, task: str = "jump", robot: str = "go2", commands: Sequence[EvalCommand] = DEFAULT_COMMANDS,
             cfg: EvalCfg | None = None, out_dir: str | os.PathLike | None = None, trot_agent: Agent | None = None,
             switch_cfg: SwitchCfg | None = None, verbose: bool = True) -> dict[str, Any]:
    """Run every command, write ``eval.json``, ``eval.md`` and PNGs into ``out_dir`` (if given); return the report."""
    cfg = cfg or EvalCfg()
    if cfg.trials < 1:
        raise ValueError(f"trials must be >= 1, got {cfg.trials}")
    from omninet_gym import make_cfg

    cc = make_cfg(task, robot).commands
    checker = CommandChecker(trained_ranges(agent, default_ranges(task, robot)), cc.jump_min_height, cc.stand_height)
    train_seed = (agent.info.get("network") or {}).get("train_seed") if agent.info else None
    seeds = [cfg.seed + j for j in range(len(commands))]
    if train_seed is not None and int(train_seed) in seeds:
        raise ValueError(f"evaluation seed {train_seed} equals the training seed; pick another --seed")
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    report: dict[str, Any] = {
        "meta": {
            "policy": agent.name,
            "has_estimator": agent.has_estimator,
            "trot_policy": trot_agent.name if trot_agent is not None else None,
            "robot": robot,
            "task": task,
            "network": (agent.info or {}).get("network"),
            "eval": dataclasses.asdict(cfg),
            "env_seeds": seeds,
            "training_seed": train_seed,
            "training_seeds_note": TRAINING_SEEDS_HINT,
            "created": datetime.datetime.now().isoformat(timespec="seconds"),
            "metrics": {k: METRIC_LABELS[k] for k in ALL_METRICS},
            "definitions": "omninet_rl/evaluate.py module docstring (docs/sources.md §S8)",
        },
        "commands": [],
    }
    for j, command in enumerate(commands):
        new_msgs = checker.outside(command.array())
        results, trace, facts = run_command(agent, command, task, robot, cfg, seeds[j], trot_agent, switch_cfg,
                                            checker)
        report["meta"].setdefault("facts", facts)
        entry = {
            "name": command.name,
            "command": dataclasses.asdict(command),
            "extrapolation": new_msgs,
            "summary": summarize([r["metrics"] for r in results]),
            "num_jumps": int(sum(r["num_jumps"] for r in results)),
            "num_success": int(sum(r["num_success"] for r in results)),
            "falls": int(sum(r["fell"] for r in results)),
            "trials": results,
        }
        report["commands"].append(entry)
        if out is not None and cfg.plots:
            entry["plots"] = _plots(trace, results, facts, command, out)
        if verbose:
            s = entry["summary"]
            print(f"[eval] {command.name:14s} jumps {entry['num_jumps']:3d}  success {_fmt(s['success_rate'])}  "
                  f"apex {_fmt(s['apex_height'])}  falls {entry['falls']}", flush=True)
    report = _nan_to_none(report)
    if out is not None:
        (out / "eval.json").write_text(json.dumps(report, indent=2) + "\n")
        (out / "eval.md").write_text(markdown_report(report))
    return report


def _plots(trace: Trace, results: list[dict[str, Any]], facts: dict[str, Any], command: EvalCommand,
           out: Path) -> list[str]:
    """Height and joint PNGs of the first trial that jumped (else trial 0)."""
    from . import plots

    idx = next((r["env"] for r in results if r["num_jumps"]), 0)
    tr = trace.env(idx)
    jumps = next((r["jumps"] for r in results if r["env"] == idx), [])
    written = []
    for kind, fn in (("height", plots.plot_height), ("joints", plots.plot_joints)):
        path = out / f"{command.name}_{kind}.png"
        fn(tr, facts["dt"], path, jumps=jumps, title=f"{command.name}, trial {idx}",
           torque_limits=facts["torque_limits"])
        written.append(path.name)
    return written


# -- markdown -----------------------------------------------------------------------------------------------
def _fmt(s: dict[str, Any] | None, digits: int = 3) -> str:
    if not s or s.get("mean") is None:
        return "–"
    std = s.get("std")
    return f"{s['mean']:.{digits}f} ({std:.{digits}f})" if std is not None else f"{s['mean']:.{digits}f}"


def _table(report: dict[str, Any], keys: Sequence[str], digits: int = 3) -> str:
    head = "| Command | " + " | ".join(METRIC_LABELS[k] for k in keys) + " |"
    sep = "|---|" + "---|" * len(keys)
    rows = [f"| {c['name']} | " + " | ".join(_fmt(c["summary"][k], digits) for k in keys) + " |"
            for c in report["commands"]]
    return "\n".join([head, sep, *rows])


def markdown_report(report: dict[str, Any]) -> str:
    """``eval.md``: Table IV layout (mean (std) over trials), Table III lengths, torques, estimator, counts."""
    m = report["meta"]
    facts = m.get("facts", {})
    lines = [
        f"# Evaluation: {m['policy']} ({m['task']}, {m['robot']})",
        "",
        f"{m['eval']['trials']} trials per command, {m['eval']['duration_s']} s each after {m['eval']['settle_s']} s "
        f"of standing; env seeds {m['env_seeds']} (training seed: {m['training_seed']}; {m['training_seeds_note']}); "
        f"randomisation {'on' if m['eval']['randomize'] else 'off'}, terrain {m['eval']['terrain']}, "
        f"controller {'on' if m['eval']['controller'] else 'off'}. Values are mean (sample std) over trials; "
        "a trial's value is the mean over its jumps. Definitions: omninet_rl/evaluate.py (docs/sources.md §S8).",
        "",
        "## Jumping performance (paper Table IV layout)",
        "",
        _table(report, ["success_rate", "apex_height", "max_base_speed", "min_feet_height_body", "aerial_time"], 4),
        "",
        "## Jump distance and length (paper Table III: length / body length)",
        "",
        f"Body length {facts.get('body_length', float('nan')):.3f} m, leg length (thigh + calf) "
        f"{facts.get('leg_length', float('nan')):.3f} m.",
        "",
        _table(report, ["forward_distance", "lateral_distance", "jump_length", "jump_length_over_body",
                        "jump_length_over_leg", "yaw_per_jump_deg"]),
        "",
        "Per jump cycle (one lift-off to the next: flight plus stance):",
        "",
        _table(report, ["cycle_forward_distance", "cycle_lateral_distance", "cycle_yaw_deg", "direction_error_deg"]),
        "",
        "## Peak joint torques in the jump window (max over legs) vs the actuator limits",
        "",
        "Limits [N m]: " + ", ".join(f"{n} {v:g}" for n, v in zip(JOINT_TYPES, facts.get("torque_limits", [])[:3])),
        "",
        _table(report, list(TORQUE_METRICS), 2),
        "",
        f"## Motors ({facts.get('motor', {}).get('model', '?')}): peak joint speeds and share of jump steps on the "
        "torque-speed limit",
        "",
        _table(report, list(MOTOR_METRICS), 3),
        "",
        "## Estimator RMSE (all steps after settling)",
        "",
        _table(report, list(RMSE_METRICS), 4),
        "",
        "## Counts",
        "",
        "| Command | Jumps | Successful | Falls | Extrapolation |",
        "|---|---|---|---|---|",
    ]
    for c in report["commands"]:
        extra = "; ".join(c["extrapolation"]) or "–"
        lines.append(f"| {c['name']} | {c['num_jumps']} | {c['num_success']} | {c['falls']} | {extra} |")
    return "\n".join(lines) + "\n"


# -- CLI ----------------------------------------------------------------------------------------------------
def parse_commands(spec: str | None) -> list[EvalCommand]:
    """``None``/``default``: the default set; ``name,name``: a subset; a ``.json`` file: a list of command dicts."""
    if spec in (None, "", "default"):
        return list(DEFAULT_COMMANDS)
    if spec.endswith(".json"):
        try:
            items = json.loads(Path(spec).read_text())
            return [EvalCommand(**d) for d in items]
        except (OSError, json.JSONDecodeError, TypeError) as e:
            raise ValueError(f"cannot read commands from {spec}: {e}") from e
    by_name = {c.name: c for c in DEFAULT_COMMANDS}
    names = [s.strip() for s in spec.split(",") if s.strip()]
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ValueError(f"unknown commands {unknown}; valid: {list(by_name)} or a .json file")
    return [by_name[n] for n in names]


def add_eval_args(p: argparse.ArgumentParser) -> None:
    """Evaluation flags shared with ``play.py --eval``."""
    p.add_argument("--trials", type=int, default=5, metavar="K", help="trials per command (default 5)")
    p.add_argument("--duration", type=float, default=4.0, metavar="S",
                   help="seconds each trial holds its command (default 4)")
    p.add_argument("--commands", default=None, metavar="LIST|FILE.json",
                   help="default set, comma-separated names of it "
                   f"({', '.join(c.name for c in DEFAULT_COMMANDS)}), or a JSON list of "
                   "{name, vx, vy, yaw_rate, height}")
    p.add_argument("--eval-seed", type=int, default=10_000, metavar="S",
                   help="env seed of the first command, +1 per command (default 10000; training uses 1 + rank)")
    p.add_argument("--no-randomize", action="store_true",
                   help="evaluate without the training domain randomisation (then all trials are identical)")
    p.add_argument("--terminations", default="paper", choices=("paper", "authors"),
                   help="contacts that count as a fall: paper (trunk, hip, thigh, calf; default) or authors (no calf)")
    p.add_argument("--motor", default="dcmotor", choices=("dcmotor", "ideal"),
                   help="motor model of the evaluation env: dcmotor (torque-speed limited, default) or ideal")
    p.add_argument("--no-plots", action="store_true", help="skip the PNGs")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default eval/<task>-<robot>_<time>)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m omninet_rl.evaluate", description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--checkpoint", default=None, metavar="PATH|latest", help="checkpoint file, run folder or latest")
    p.add_argument("--policy", default=None, metavar="X.onnx", help="exported ONNX policy (JSON beside it)")
    p.add_argument("--agent", default="trained", choices=("trained", "zero", "random"),
                   help="trained (default; shipped policy if no --checkpoint/--policy), zero or random")
    p.add_argument("--task", default="jump", choices=("jump", "trot"))
    p.add_argument("--robot", default="go2", choices=("go2", "aliengo"))
    p.add_argument("--terrain", default="flat", choices=("flat", "rough"))
    p.add_argument("--controller", action="store_true", help="run the trials through the switching controller")
    p.add_argument("--trot-policy", default=None, metavar="X.onnx", help="trot policy for --controller")
    p.add_argument("--trot-checkpoint", default=None, metavar="PATH|latest", help="trot checkpoint for --controller")
    p.add_argument("--log-root", default="logs", metavar="DIR", help="where --checkpoint latest looks (logs)")
    add_eval_args(p)
    return p


def default_out(task: str, robot: str) -> Path:
    return Path("eval") / f"{task}-{robot}_{datetime.datetime.now().strftime('%Y-%m-%d_%H-%M-%S')}"


def main(argv: list[str] | None = None) -> int:
    """CLI entry point."""
    args = build_parser().parse_args(argv)
    try:
        commands = parse_commands(args.commands)
        agent = load_agent(args.agent, robot=args.robot, task=args.task, checkpoint=args.checkpoint,
                           policy=args.policy, log_root=args.log_root)
        trot = None
        if args.trot_policy or args.trot_checkpoint:
            trot = load_agent("trained", robot=args.robot, task="trot", checkpoint=args.trot_checkpoint,
                              policy=args.trot_policy, log_root=args.log_root)
        cfg = EvalCfg.from_args(args)
        out = Path(args.out) if args.out else default_out(args.task, args.robot)
        evaluate(agent, args.task, args.robot, commands, cfg, out, trot_agent=trot)
    except (PolicyError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"[eval] wrote {out / 'eval.json'} and {out / 'eval.md'}")
    return 0


__all__ = [
    "ALL_METRICS", "DEFAULT_COMMANDS", "CommandChecker", "EvalCfg", "EvalCommand", "JumpRecord", "Trace",
    "evaluate", "find_jumps", "summarize", "trial_metrics",
]

if __name__ == "__main__":
    raise SystemExit(main())
