"""Test doubles and tools for the play/evaluate/controller tests: tiny ONNX policies exported from a random torch MLP,
an open-loop hopping agent, and the rerun CLI (``rrd verify``, entity listing)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omninet_robots import get_robot
from torch import nn


class TinyDeploy(nn.Module):
    """(policy [B,46], history [B,920]) -> (actions [B,12], estimates [B,10]), like the learner's export."""

    def __init__(self, seed: int = 0, height_bias: float = 0.32, hidden: int = 16):
        super().__init__()
        g = torch.Generator().manual_seed(seed)
        self.estimator = nn.Sequential(nn.Linear(920, hidden), nn.ReLU(), nn.Linear(hidden, 10))
        self.actor = nn.Sequential(nn.Linear(56, hidden), nn.ELU(), nn.Linear(hidden, 12))
        with torch.no_grad():
            for p in self.parameters():
                p.copy_(torch.randn(p.shape, generator=g) * 0.05)
            self.estimator[-1].bias[0] = height_bias

    def forward(self, policy: torch.Tensor, history: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        est = self.estimator(history)
        return self.actor(torch.cat([est, policy], dim=-1)), est


def write_random_onnx(path: str | Path, seed: int = 0, height_bias: float = 0.32, info: dict[str, Any] | None = None
                      ) -> Path:
    """Export a :class:`TinyDeploy` to ``path`` (dynamic batch); with ``info`` also write ``path.json`` beside it."""
    path = Path(path)
    model = TinyDeploy(seed, height_bias).eval()
    batch = {0: "batch"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            model,
            (torch.zeros(2, 46), torch.zeros(2, 920)),
            str(path),
            input_names=["policy", "history"],
            output_names=["actions", "estimates"],
            dynamic_axes={"policy": batch, "history": batch, "actions": batch, "estimates": batch},
            opset_version=17,
            dynamo=False,
        )
    if info is not None:
        path.with_suffix(".json").write_text(json.dumps(info, indent=2))
    return path


class HopAgent:
    """Crouch, extend, stand, repeat, whenever the command in its observation asks for a jump (obs column 9 is
    h_cmd x 2); zero actions otherwise. ``oracle`` (an env) makes its estimates the env's ground truth."""

    has_estimator = True

    def __init__(self, robot: str = "go2", action_scale: float = 0.25, period: int = 100, oracle=None):
        self.name, self.info = "hop", {}
        self.period = period
        self.oracle = oracle
        q0 = np.array(get_robot(robot).default_joint_pos)

        def pose(thigh: float, calf: float) -> np.ndarray:
            q = q0.copy()
            q[1::3], q[2::3] = thigh, calf
            return ((q - q0) / action_scale).astype(np.float32)

        self.crouch, self.extend = pose(1.1, -2.0), pose(0.6, -1.0)
        self.calls: np.ndarray | None = None

    def __call__(self, policy: np.ndarray, history: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        b = policy.shape[0]
        if self.calls is None or len(self.calls) != b:
            self.calls = np.zeros(b, np.int64)
        jump = policy[:, 9] / 2.0 >= 0.38
        self.calls = np.where(jump, self.calls + 1, 0)
        k = self.calls % self.period
        a = np.zeros((b, 12), np.float32)
        a[jump & (k < 15)] = self.crouch
        a[jump & (k >= 15) & (k < 22)] = self.extend
        if self.oracle is not None:
            est = self.oracle.get_observations()["estimator_target"].numpy().astype(np.float32)
        else:
            est = np.full((b, 10), 0.3, np.float32)
        return a, est


def rerun_cli() -> list[str]:
    """The rerun command line of this venv (the console script, else ``python -m rerun``)."""
    exe = shutil.which("rerun", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-m", "rerun"]


def rrd_verify(path: str | Path) -> subprocess.CompletedProcess:
    """``rerun rrd verify PATH``."""
    return subprocess.run([*rerun_cli(), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60)


def rrd_entities(path: str | Path) -> set[str]:
    """Entity paths in a recording (from ``rerun rrd stats``)."""
    res = subprocess.run([*rerun_cli(), "rrd", "stats", str(path)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.split("Num chunks per entity", 1)[1].splitlines()
    return {ln.split(":")[0].strip() for ln in lines if ln.startswith("/")}
