"""Deployed policies for play, evaluation and the controller: exported ONNX, checkpoints, zero and random agents.

Every agent has the interface of the exported model, ``agent(policy [B,46], history [B,920]) -> (actions [B,12],
estimates [B,10])`` on float32 numpy arrays, plus ``info`` (the deployment JSON: robot, task, joint order, command
ranges, ...). Agents without an estimator (zero, random) return NaN estimates, so nothing downstream mistakes them
for a height estimate.

Where a trained policy comes from (:func:`load_agent`): ``--policy x.onnx`` (with ``x.json`` or ``policy.json``
beside it), ``--checkpoint PATH|latest`` (rebuilt with the learner's :func:`omninet_rl.rsl.load_actor`, no
export needed), or, with neither, a policy shipped in the robot package (``robots/<robot>/policies/*.onnx`` +
``.json``, picked by the JSON's task).
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import onnxruntime as ort
import torch
from omninet_robots import get_robot

from omninet_rl.checkpoints import CheckpointError, resolve_checkpoint
from omninet_rl.rsl import load_actor

AGENTS: tuple[str, ...] = ("trained", "zero", "random")
"""Agent kinds of ``--agent``."""

NUM_ACTIONS = 12
NUM_ESTIMATES = 10


class PolicyError(RuntimeError):
    """A policy that cannot be used here: missing, unreadable, or made for another robot or observation layout."""


class Agent(Protocol):
    """What play, evaluate and the controller call."""

    name: str
    """Short label for logs and reports."""
    info: dict[str, Any]
    """Deployment info (``env.deployment_info()`` as exported, plus ``network``); ``{}`` for zero/random."""
    has_estimator: bool
    """Whether ``estimates`` are real estimator outputs (False: NaN)."""

    def __call__(self, policy: np.ndarray, history: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


class OnnxAgent:
    """An exported ONNX policy run with onnxruntime (CPU, one intra-op thread: the nets are tiny)."""

    has_estimator = True

    def __init__(self, onnx_path: str | os.PathLike, info: dict[str, Any], name: str | None = None):

        self.path = Path(onnx_path)
        if not self.path.is_file():
            raise PolicyError(f"policy file {self.path} does not exist")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1
        opts.inter_op_num_threads = 1
        opts.log_severity_level = 3
        try:
            self.session = ort.InferenceSession(str(self.path), opts, providers=["CPUExecutionProvider"])
        except Exception as e:  # onnxruntime raises its own exception types
            raise PolicyError(f"{self.path} is not a loadable ONNX model: {type(e).__name__}: {e}") from e
        inputs = [i.name for i in self.session.get_inputs()]
        outputs = [o.name for o in self.session.get_outputs()]
        if inputs != ["policy", "history"] or outputs != ["actions", "estimates"]:
            raise PolicyError(
                f"{self.path} has inputs {inputs} and outputs {outputs}; an omninet export has "
                "inputs ['policy', 'history'] and outputs ['actions', 'estimates']"
            )
        obs_dim = int(info.get("policy_obs_dim", 46))
        expected = {"policy": obs_dim, "history": obs_dim * int(info.get("history_length", 20)), "actions": 12,
                    "estimates": 10}
        for v in [*self.session.get_inputs(), *self.session.get_outputs()]:
            width = v.shape[-1] if v.shape else None
            if len(v.shape) != 2 or width != expected[v.name]:
                raise PolicyError(f"{self.path}: {v.name} has shape {v.shape}, an omninet export (and its JSON) has "
                                  f"[batch, {expected[v.name]}]")
        self.info = info
        self.name = name or self.path.stem

    def __call__(self, policy: np.ndarray, history: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        feeds = {"policy": np.ascontiguousarray(policy, np.float32),
                 "history": np.ascontiguousarray(history, np.float32)}
        actions, estimates = self.session.run(["actions", "estimates"], feeds)
        return np.asarray(actions), np.asarray(estimates)


class TorchAgent:
    """A deploy module (``policy, history -> actions, estimates``) in torch, e.g. rebuilt from a checkpoint."""

    has_estimator = True

    def __init__(self, module: Any, info: dict[str, Any], name: str):
        self.module = module.eval()
        self.info = info
        self.name = name

    def __call__(self, policy: np.ndarray, history: np.ndarray) -> tuple[np.ndarray, np.ndarray]:

        with torch.inference_mode():
            a, e = self.module(torch.as_tensor(policy, dtype=torch.float32),
                               torch.as_tensor(history, dtype=torch.float32))
        return a.numpy(), e.numpy()


class ZeroAgent:
    """Zero actions: the PD controller holds the nominal pose (checks an MDP with no policy at all)."""

    has_estimator = False

    def __init__(self) -> None:
        self.name = "zero"
        self.info: dict[str, Any] = {}

    def __call__(self, policy: np.ndarray, history: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        b = policy.shape[0]
        return np.zeros((b, NUM_ACTIONS), np.float32), np.full((b, NUM_ESTIMATES), np.nan, np.float32)


class RandomAgent:
    """Uniform actions in [-scale, scale] (before the env's 0.25 rad action scale); seeded."""

    has_estimator = False

    def __init__(self, scale: float = 1.0, seed: int = 0):
        self.name = "random"
        self.info: dict[str, Any] = {}
        self.scale = float(scale)
        self.rng = np.random.default_rng(seed)

    def __call__(self, policy: np.ndarray, history: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        b = policy.shape[0]
        a = self.rng.uniform(-self.scale, self.scale, (b, NUM_ACTIONS)).astype(np.float32)
        return a, np.full((b, NUM_ESTIMATES), np.nan, np.float32)


# -- finding and loading ------------------------------------------------------------------------------------
def json_beside(onnx_path: Path) -> Path | None:
    """The deployment JSON of an ONNX file: ``x.json`` beside ``x.onnx``, else ``policy.json`` in its folder."""
    for cand in (onnx_path.with_suffix(".json"), onnx_path.parent / "policy.json"):
        if cand.is_file():
            return cand
    return None


def read_info(path: Path) -> dict[str, Any]:
    """Read a deployment JSON with a clear error."""
    try:
        info = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise PolicyError(f"cannot read deployment JSON {path}: {e}") from e
    if not isinstance(info, dict) or "robot" not in info:
        raise PolicyError(f"{path} is not an omninet deployment JSON (no 'robot' field)")
    return info


def load_onnx(path: str | os.PathLike) -> OnnxAgent:
    """An exported policy; its JSON must sit beside it (robot, observation layout and ranges are checked)."""
    p = Path(path)
    if not p.is_file():
        raise PolicyError(f"policy file {p} does not exist")
    if p.suffix != ".onnx":
        raise PolicyError(f"--policy expects an exported .onnx file, got {p} (checkpoints go to --checkpoint)")
    info_path = json_beside(p)
    if info_path is None:
        raise PolicyError(
            f"no deployment JSON beside {p} (looked for {p.with_suffix('.json').name} and policy.json); "
            "export writes it (python -m omninet_rl.cli.export CHECKPOINT)"
        )
    return OnnxAgent(p, read_info(info_path), name=f"{p.parent.name}/{p.name}")


def load_checkpoint(spec: str, task: str, robot: str, log_root: str | os.PathLike = "logs") -> TorchAgent:
    """A checkpoint (file, run folder or ``latest`` under ``<log_root>/<task>-<robot>``) as a torch deploy model."""

    try:
        path = resolve_checkpoint(spec, Path(log_root) / f"{task}-{robot}")
    except CheckpointError as e:
        raise PolicyError(f"--checkpoint {spec}: {e}") from None
    if path.suffix == ".onnx":
        raise PolicyError(f"{path} is an exported ONNX policy; pass it with --policy")

    try:
        actor, meta, loaded = load_actor(path)
    except CheckpointError as e:
        raise PolicyError(str(e)) from None
    info = dict(meta.get("deployment_info") or {})
    info.setdefault("robot", meta.get("robot"))
    info.setdefault("task", meta.get("task"))
    info["network"] = {"obs_variant": meta.get("obs_variant"), "iteration": loaded.get("iter"), "checkpoint": str(path),
                       "train_seed": (meta.get("train_cfg") or {}).get("seed")}
    return TorchAgent(actor.as_deploy(), info, name=f"{path.parent.name}/{path.name}")


def policies_dir(robot: str) -> Path:
    """``robots/<robot>/policies`` inside the installed ``omninet_robots`` package."""

    return get_robot(robot).model_dir / "policies"


def find_shipped(robot: str, task: str) -> Path | None:
    """The shipped ONNX policy of ``robot`` for ``task`` (JSON ``task`` field), or None."""
    d = policies_dir(robot)
    if not d.is_dir():
        return None
    for onnx in sorted(d.glob("*.onnx")):
        info_path = json_beside(onnx)
        if info_path is None:
            continue
        try:
            info = read_info(info_path)
        except PolicyError:
            continue
        if info.get("task", task) == task and info.get("robot", robot) == robot:
            return onnx
    return None


def load_agent(
    agent: str = "trained",
    *,
    robot: str = "go2",
    task: str = "jump",
    checkpoint: str | None = None,
    policy: str | None = None,
    seed: int = 0,
    log_root: str | os.PathLike = "logs",
) -> Agent:
    """Resolve ``--agent`` / ``--checkpoint`` / ``--policy`` into an agent (raises :class:`PolicyError`)."""
    if agent not in AGENTS:
        raise PolicyError(f"unknown agent {agent!r}; valid: {list(AGENTS)}")
    if agent != "trained":
        if checkpoint or policy:
            raise PolicyError(f"--agent {agent} takes no --checkpoint/--policy")
        return ZeroAgent() if agent == "zero" else RandomAgent(seed=seed)
    if checkpoint and policy:
        raise PolicyError("pass either --checkpoint or --policy, not both")
    if policy:
        return load_onnx(policy)
    if checkpoint:
        return load_checkpoint(checkpoint, task, robot, log_root)
    shipped = find_shipped(robot, task)
    if shipped is None:
        raise PolicyError(
            f"no trained {task} policy for {robot}: none shipped in {policies_dir(robot)} and no --checkpoint or "
            f"--policy given. Pass --checkpoint PATH|latest (train.py writes logs/{task}-{robot}/), "
            "--policy exported.onnx, or run without a policy: --agent zero | --agent random"
        )
    return load_onnx(shipped)


# -- compatibility ------------------------------------------------------------------------------------------
@dataclass
class Compatibility:
    """Result of :func:`check_compatible`: fatal problems and warnings."""

    errors: list[str]
    warnings: list[str]


def motor_for(agent: Any, motor: str | None) -> str | None:
    """The motor model to evaluate ``agent`` on: ``motor`` if given, else the one the policy was trained on (None for
    an agent without a deployment contract: the robot's default)."""
    if motor is not None:
        return motor
    info = getattr(agent, "info", None) or {}
    return policy_motor(info) if info else None


def policy_motor(info: dict[str, Any]) -> str:
    """The motor model a deployment JSON names (``ideal`` for a JSON without a ``motor`` entry)."""
    motor = info.get("motor")
    return str(motor.get("model")) if isinstance(motor, dict) else "ideal"


def check_compatible(info: dict[str, Any], env_info: dict[str, Any], task: str | None = None) -> Compatibility:
    """Compare a policy's deployment info with the env's; robot, joints, layout and timing must agree."""
    errs: list[str] = []
    warns: list[str] = []
    if not info:
        return Compatibility(errs, warns)
    if info.get("robot") != env_info.get("robot"):
        errs.append(
            f"the policy was exported for robot {info.get('robot')!r}, this env is {env_info.get('robot')!r} "
            f"(use --robot {info.get('robot')})"
        )
    for key in ("joint_names", "policy_obs_dim", "history_length", "control_dt", "action_scale"):
        if key in info and info[key] != env_info.get(key):
            errs.append(f"{key}: policy has {info[key]!r}, env has {env_info.get(key)!r}")
    if "default_joint_pos" in info and not np.allclose(info["default_joint_pos"], env_info["default_joint_pos"]):
        errs.append("default_joint_pos of the policy differs from the env's")
    if task is not None and info.get("task") not in (None, task):
        warns.append(f"the policy was trained on task {info.get('task')!r}, running it on {task!r}")
    p_motor, e_motor = policy_motor(info), policy_motor(env_info)
    if p_motor != e_motor:
        warns.append(f"the policy was trained with {p_motor!r} motors, this env has {e_motor!r} motors (--motor "
                     f"{p_motor} to match); expect a different behaviour")
    return Compatibility(errs, warns)


def require_compatible(agent: Agent, env_info: dict[str, Any], task: str | None = None, role: str = "policy") -> None:
    """Raise :class:`PolicyError` on a mismatch; print warnings."""
    c = check_compatible(agent.info, env_info, task)
    for w in c.warnings:
        warnings.warn(f"{role} {agent.name}: {w}", stacklevel=2)
    if c.errors:
        raise PolicyError(f"{role} {agent.name} does not fit this env:\n  " + "\n  ".join(c.errors))


def trained_ranges(agent: Agent, fallback: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """(4, 2) command ranges the policy was trained on (its JSON), else ``fallback`` (the env preset's)."""
    r = agent.info.get("command_ranges") if agent.info else None
    return np.asarray(r if r is not None else fallback, dtype=np.float64).reshape(4, 2)
