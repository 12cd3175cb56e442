"""Deployment export: one ONNX file, one TorchScript module, one JSON, from a live actor (``omninet_rl.cli.export``
exports a checkpoint file).

Both models take ``(policy [B,46], history [B,920])`` and return ``(actions [B,12], estimates [B,10])``,
deterministic (the Gaussian mean), batch size dynamic. The ONNX file is self-contained (no external data),
opset 18. The JSON holds the env's ``deployment_info()`` (joint order, default pose, Kp/Kd, action scale,
control dt, observation layout and scales, history length, estimate layout) plus the network description.

    python -m omninet_rl.cli.export logs/jump-go2/<run>/model_2.pt [--out DIR]

Needs no MuJoCo env: everything comes from the checkpoint's metadata.
"""

from __future__ import annotations

import io
import json
import logging
import os
import warnings
from pathlib import Path
from typing import Any

import torch

from omninet_rl.checkpoints import atomic_write
from omninet_rl.modules.estimator import ESTIMATE_NAMES, ESTIMATE_TERMS, OwnHeightEstimator
from omninet_rl.modules.policy import DeployPolicy

ONNX_OPSET = 18
INPUT_NAMES = ("policy", "history")
OUTPUT_NAMES = ("actions", "estimates")
ONNX_NAME, TORCHSCRIPT_NAME, JSON_NAME = "policy.onnx", "policy.pt", "policy.json"


def to_onnx_bytes(model: DeployPolicy) -> bytes:
    """Self-contained ONNX (opset 18) with a dynamic batch dimension on every input and output."""
    batch = torch.export.Dim("batch")
    onnx_log = logging.getLogger("torch.onnx")
    level = onnx_log.level
    onnx_log.setLevel(logging.ERROR)  # hides "torchvision is not installed. Skipping torchvision::nms" noise
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            program = torch.onnx.export(
                model,
                model.dummy_inputs(),
                input_names=list(INPUT_NAMES),
                output_names=list(OUTPUT_NAMES),
                opset_version=ONNX_OPSET,
                dynamo=True,
                external_data=False,
                dynamic_shapes=({0: batch}, {0: batch}),
                verbose=False,
            )
    finally:
        onnx_log.setLevel(level)
    assert program is not None
    return program.model_proto.SerializeToString()


def to_torchscript_bytes(model: DeployPolicy) -> bytes:
    """Scripted module (``torch.jit.load`` it; forward(policy, history) -> (actions, estimates))."""
    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # torch.jit is deprecated in recent torch but still works
        torch.jit.save(torch.jit.script(model), buf)
    return buf.getvalue()


def network_info(model: DeployPolicy, metadata: dict, iteration: int | None, checkpoint: str | None) -> dict:
    """The learner's half of the deployment JSON."""
    index = model.estimate_index.tolist() if model.use_estimate else []
    actor_cfg = metadata.get("actor_cfg", {})
    return {
        "onnx": ONNX_NAME,
        "torchscript": TORCHSCRIPT_NAME,
        "onnx_opset": ONNX_OPSET,
        "inputs": {"policy": [-1, model.policy_dim], "history": [-1, model.history_dim]},
        "outputs": {"actions": [-1, int(metadata.get("num_actions", 12))], "estimates": [-1, len(ESTIMATE_NAMES)]},
        "deterministic": True,
        "obs_variant": metadata.get("obs_variant"),
        "actor_input": [ESTIMATE_NAMES[i] for i in index] + ["policy"],
        "estimate_names": list(ESTIMATE_NAMES),
        "estimate_terms": {k: list(v) for k, v in ESTIMATE_TERMS.items()},
        "actor_hidden_dims": actor_cfg.get("hidden_dims"),
        "estimator_hidden_dims": actor_cfg.get("estimator_hidden_dims"),
        "height_network": isinstance(model.estimator, OwnHeightEstimator),
        "iteration": iteration,
        "checkpoint": checkpoint,
        "robot": metadata.get("robot"),
        "task": metadata.get("task"),
        "versions": metadata.get("versions"),
    }


def export_deploy(model: DeployPolicy, metadata: dict, out_dir: str | os.PathLike, iteration: int | None = None,
                  checkpoint: str | None = None) -> dict[str, Path]:
    """Write ``policy.onnx``, ``policy.pt`` and ``policy.json`` atomically into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    model = model.cpu().eval()
    paths = {"onnx": out / ONNX_NAME, "torchscript": out / TORCHSCRIPT_NAME, "json": out / JSON_NAME}
    onnx_bytes, ts_bytes = to_onnx_bytes(model), to_torchscript_bytes(model)
    info: dict[str, Any] = dict(metadata.get("deployment_info") or {})
    info["network"] = network_info(model, metadata, iteration, checkpoint)
    atomic_write(paths["onnx"], lambda f: f.write(onnx_bytes))
    atomic_write(paths["torchscript"], lambda f: f.write(ts_bytes))
    atomic_write(paths["json"], lambda f: f.write((json.dumps(info, indent=2) + "\n").encode()))
    return paths


def export_actor(actor: Any, metadata: dict, out_dir: str | os.PathLike, iteration: int | None = None,
                 checkpoint: str | None = None) -> dict[str, Path]:
    """Export a live :class:`~omninet_rl.rsl.EstimatorActorModel` (a deep copy; training is unaffected)."""
    return export_deploy(actor.as_deploy(), metadata, out_dir, iteration, checkpoint)
