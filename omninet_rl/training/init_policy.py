"""Start a run from an exported policy (option ``--init-policy X.onnx``, preset ``omni``): fine-tuning without the
original checkpoint.

An omninet ONNX export holds the estimator, the actor MLP and both running normalisers (their means as
initialisers, ``std + eps`` folded into constants). :func:`deploy_state` reads them back into a
``DeployPolicy``-shaped state dict, :func:`init_from_onnx` loads it into a fresh runner's actor and checks that the
actor now reproduces the ONNX outputs. The critic is not in an export: the run starts it with a critic warm-up
(``TrainCfg.critic_warmup_iterations``: PPO iterations that train only the value function).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import torch

from omninet_rl.deploy.policy import PolicyError

NORMALIZER_COUNT = 10_000_000
"""Sample count given to imported normalisers, so that their statistics move slowly when training resumes."""


def _onnx_arrays(path: Path) -> dict[str, np.ndarray]:
    import onnx
    from onnx import numpy_helper

    try:
        model = onnx.load(str(path))
    except Exception as e:  # onnx raises protobuf's DecodeError and others on a foreign file
        raise PolicyError(f"{path} is not a readable ONNX file ({type(e).__name__})") from None
    out = {i.name: numpy_helper.to_array(i) for i in model.graph.initializer}
    for node in model.graph.node:  # constants folded by the exporter
        if node.op_type == "Constant":
            for attr in node.attribute:
                if attr.name == "value":
                    out[node.output[0]] = numpy_helper.to_array(attr.t)
    return out


def deploy_state(path: str | os.PathLike, policy_dim: int, history_dim: int, eps: float) -> dict[str, torch.Tensor]:
    """Estimator, actor MLP and normaliser tensors of an omninet ONNX export, by ``DeployPolicy`` parameter name."""
    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"--init-policy {path}: no such file")
    arrays = _onnx_arrays(path)
    state = {k: torch.from_numpy(np.array(v)) for k, v in arrays.items() if k.startswith(("estimator.", "actor_mlp."))}
    if not any(k.startswith("estimator.") for k in state) or not any(k.startswith("actor_mlp.") for k in state):
        raise PolicyError(f"{path} is not an omninet policy export (no estimator / actor_mlp weights)")
    for name, dim in (("obs_normalizer", policy_dim), ("history_normalizer", history_dim)):
        mean = arrays.get(f"{name}._mean")
        denom = [v for v in arrays.values() if v.shape == (1, dim) and v is not mean and float(v.min()) >= eps - 1e-6]
        if mean is None or len(denom) != 1:
            raise PolicyError(f"{path}: cannot recover the {name} statistics (found {len(denom)} candidates)")
        std = torch.from_numpy(np.array(denom[0])) - eps
        state[f"{name}._mean"] = torch.from_numpy(np.array(mean))
        state[f"{name}._std"] = std
        state[f"{name}._var"] = std.square()
        state[f"{name}.count"] = torch.tensor(NORMALIZER_COUNT)
    return state


def init_from_onnx(runner: Any, path: str | os.PathLike, std: float, learning_rate: float, atol: float = 1e-4) -> dict:
    """Load an ONNX export's actor + estimator into ``runner``'s actor, set the policy std and PPO learning rate,
    and check the actor against onnxruntime on random inputs; returns a summary."""
    import onnxruntime as ort

    actor = runner.alg.actor
    policy_dim = int(actor.obs_normalizer._mean.shape[-1])
    history_dim = int(actor.history_dim)
    state = deploy_state(path, policy_dim, history_dim, float(actor.obs_normalizer.eps))
    deploy_names = {"estimator.": actor.estimator, "actor_mlp.": actor.mlp, "obs_normalizer.": actor.obs_normalizer,
                    "history_normalizer.": actor.history_normalizer}
    with torch.no_grad():
        for prefix, module in deploy_names.items():
            sub = {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}
            missing, unexpected = module.load_state_dict(sub, strict=False)
            if unexpected or [m for m in missing if not m.endswith("count")]:
                raise PolicyError(f"{path} does not fit this run's {prefix.rstrip('.')}: missing {missing}, "
                                  f"unexpected {unexpected}")
    runner.alg.set_policy_std(std)
    runner.alg.set_learning_rate(learning_rate)
    # the actor must now compute what the ONNX file computes
    g = torch.Generator().manual_seed(0)
    obs = torch.randn(8, policy_dim, generator=g) * state["obs_normalizer._std"] + state["obs_normalizer._mean"]
    hist = torch.randn(8, history_dim, generator=g) * state["history_normalizer._std"] + state["history_normalizer._mean"]
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    ref = sess.run(None, {"policy": obs.numpy().astype(np.float32), "history": hist.numpy().astype(np.float32)})[0]
    deploy = actor.as_deploy()
    with torch.no_grad():
        ours = deploy(obs, hist)[0].numpy()
    err = float(np.abs(ours - ref).max())
    if err > atol:
        raise PolicyError(f"{path}: the imported actor differs from the ONNX policy by {err:.2e} (> {atol})")
    return {"init_policy": str(path), "max_abs_error": err, "std": std, "learning_rate": learning_rate}


__all__ = ["deploy_state", "init_from_onnx"]
