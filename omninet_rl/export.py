"""Deployment export: one ONNX file, one TorchScript module, one JSON, from a live actor or a checkpoint.

Both models take ``(policy [B,46], history [B,920])`` and return ``(actions [B,12], estimates [B,10])``,
deterministic (the Gaussian mean), batch size dynamic. The ONNX file is self-contained (no external data),
opset 18. The JSON holds the env's ``deployment_info()`` (joint order, default pose, Kp/Kd, action scale,
control dt, observation layout and scales, history length, estimate layout) plus the network description.

    python -m omninet_rl.export logs/jump-go2/<run>/model_2.pt [--out DIR]

Needs no MuJoCo env: everything comes from the checkpoint's metadata.
"""

from __future__ import annotations

import argparse
import io
import json
import logging
import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch
from torch import nn

from .checkpoints import CheckpointError, atomic_write
from .estimator import ESTIMATE_NAMES, ESTIMATE_TERMS, compose_actor_input

ONNX_OPSET = 18
INPUT_NAMES = ("policy", "history")
OUTPUT_NAMES = ("actions", "estimates")
ONNX_NAME, TORCHSCRIPT_NAME, JSON_NAME = "policy.onnx", "policy.pt", "policy.json"


def _in_features(net: nn.Sequential, name: str) -> int:
    """Input width of ``net``, an MLP whose first layer is an ``nn.Linear``."""
    first = net[0]
    if not isinstance(first, nn.Linear):
        raise TypeError(f"{name} must start with an nn.Linear layer, got {type(first).__name__}")
    return int(first.in_features)


class DeployPolicy(nn.Module):
    """Inference graph: estimator on the normalised history, actor MLP on [estimate[index], normalised o_t]."""

    if TYPE_CHECKING:  # for the type checker only: torch.jit.script rejects the string annotation that
        # `from __future__ import annotations` would leave in __annotations__ ('Unknown type annotation')
        estimate_index: torch.Tensor  # registered buffer, long [number of estimates fed to the actor]

    def __init__(
        self,
        obs_normalizer: nn.Module,
        history_normalizer: nn.Module,
        estimator: nn.Sequential,
        actor_mlp: nn.Sequential,
        output_head: nn.Module,
        estimate_index: list[int],
    ) -> None:
        super().__init__()
        self.obs_normalizer = obs_normalizer
        self.history_normalizer = history_normalizer
        self.estimator = estimator
        self.actor_mlp = actor_mlp
        self.output_head = output_head
        self.use_estimate = len(estimate_index) > 0
        self.register_buffer("estimate_index", torch.tensor(estimate_index, dtype=torch.long))
        self.policy_dim = _in_features(actor_mlp, "actor_mlp") - len(estimate_index)
        self.history_dim = _in_features(estimator, "estimator")

    def forward(self, policy: torch.Tensor, history: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        estimates = self.estimator(self.history_normalizer(history))
        proprio = self.obs_normalizer(policy)
        index = self.estimate_index if self.use_estimate else None
        actions = self.output_head(self.actor_mlp(compose_actor_input(estimates, proprio, index)))
        return actions, estimates

    def dummy_inputs(self, batch: int = 2) -> tuple[torch.Tensor, torch.Tensor]:
        """Zero inputs of the right shapes (batch 2 so the exporter does not specialise a size-1 batch)."""
        return torch.zeros(batch, self.policy_dim), torch.zeros(batch, self.history_dim)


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
    """Export a live :class:`~omninet_rl.adapter.EstimatorActorModel` (a deep copy; training is unaffected)."""
    return export_deploy(actor.as_deploy(), metadata, out_dir, iteration, checkpoint)


def export_checkpoint(path: str | os.PathLike, out_dir: str | os.PathLike | None = None) -> dict[str, Path]:
    """Export a checkpoint file; default ``out_dir`` is ``exported/`` beside it."""
    from .adapter import load_actor  # rsl-rl-facing part

    path = Path(path)
    actor, meta, loaded = load_actor(path)
    out = Path(out_dir) if out_dir is not None else path.parent / "exported"
    return export_actor(actor, meta, out, iteration=int(loaded.get("iter", -1)), checkpoint=path.name)


def main(argv: list[str] | None = None) -> int:
    """CLI: ``python -m omninet_rl.export CHECKPOINT [--out DIR]``."""
    parser = argparse.ArgumentParser(prog="python -m omninet_rl.export", description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("checkpoint", help="model_<it>.pt written by train.py")
    parser.add_argument("--out", default=None, help="output folder (default: exported/ beside the checkpoint)")
    args = parser.parse_args(argv)
    try:
        paths = export_checkpoint(args.checkpoint, args.out)
    except CheckpointError as e:
        parser.exit(2, f"error: {e}\n")
    for kind, p in paths.items():
        print(f"{kind:12s} {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
