"""Starting a run: everything before the first PPO iteration of a run that is not resumed.

* **Demonstration warm start** (a recipe's first stage, or ``--warm-start demos``): behaviour cloning from
  scripted hops (:mod:`omninet_rl.training.demos`). On a 2-core budget (~1 % of the paper's 491 M env steps) plain
  PPO settles into standing or walking before Gaussian noise at 50 Hz composes a coordinated push
  (docs/notes/training.md); the warm start gives PPO a policy that already hops. On the training env itself:
  1. roll out scripted cyclic hops from a uniform profile box, then again from profiles resampled among the good
     ones so that apexes cover the height-command range evenly;
  2. relabel every hop with the command it fulfilled (hindsight);
  3. fit the actor's mean to the scripted actions and the estimator to its targets (β-weighted, as eq. 4), and the
     critic to the in-window discounted returns;
  4. set the policy std to ``std`` and reset the env.
* **An exported policy** (``--init-policy X.onnx | shipped``): a fine-tune without the original checkpoint. An
  omninet ONNX export holds the estimator, the actor MLP and both running normalisers (their means as initialisers,
  ``std + eps`` folded into constants): :func:`deploy_state` reads them back into a ``DeployPolicy``-shaped state
  dict, :func:`init_from_onnx` loads it into a fresh runner's actor and checks that the actor reproduces the ONNX
  outputs. The critic is not in an export: the run starts with a critic warm-up
  (``TrainCfg.critic_warmup_iterations``: PPO iterations that train only the value function).

Resuming a checkpoint (``--resume``) is the runner's own ``load``.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
import onnx
import onnxruntime as ort
import torch
from onnx import numpy_helper
from tensordict import TensorDict

from omninet_gym.env import single_threaded
from omninet_rl.config import ROBOTS, TrainCfg
from omninet_rl.deploy.policy import PolicyError, find_shipped
from omninet_rl.training.demos import DemoCfg, collect_demos, sample_params


@dataclass
class WarmStartCfg:
    """Behaviour-cloning warm start settings."""

    demos: DemoCfg = field(default_factory=DemoCfg)
    """Scripted hop profiles and collection length."""
    rounds: int = 2
    """Scripted rounds: the first samples the profile box uniformly, later ones resample good profiles."""
    dagger_rounds: int = 2
    """DAgger rounds after the first cloning: the policy acts, the hopper labels its states."""
    pitch_gains: tuple[float, float] = (1.0, 0.1)
    """Hopper attitude feedback on the thighs: rad per rad of pitch, rad per rad/s of pitch rate."""
    epochs: int = 10
    """Passes over the demonstration data."""
    batch_size: int = 4096
    """Mini-batch size."""
    learning_rate: float = 1e-3
    """Adam learning rate of the cloning (actor + estimator and critic)."""
    std: float = 0.3
    """Policy std set after cloning (PPO's exploration around the cloned mean)."""
    ppo_learning_rate: float = 1e-4
    """PPO's starting learning rate after cloning (the KL schedule adapts it from there): a fresh Adam's first
    steps move every weight by about the lr, so at 1e-3 the first update undoes the cloning (fall rate x5;
    docs/notes/training.md, "The demonstration warm start: why and what it measured")."""
    fit_critic: bool = True
    """Also fit the critic to the demonstrations' discounted returns."""
    seed: int = 0
    """Seed of the profile sampling."""


def _resample_good(cfg: DemoCfg, params: torch.Tensor, apex: torch.Tensor, good: torch.Tensor,
                   lo_h: float, hi_h: float, g: torch.Generator) -> torch.Tensor:
    """New profile rows drawn from the good ones, stratified over apex bins, with a small perturbation."""
    n = params.shape[0]
    idx = good.nonzero().squeeze(-1)
    if idx.numel() < 8:
        return sample_params(cfg, n, g)
    bins = torch.linspace(lo_h, hi_h + 0.05, 7)
    which = torch.bucketize(apex[idx].clamp(lo_h, hi_h + 0.05 - 1e-4), bins) - 1
    pick = []
    per = n // 6 + 1
    for b in range(6):
        members = idx[which == b]
        if members.numel() == 0:
            continue
        pick.append(members[torch.randint(members.numel(), (per,), generator=g)])
    rows = torch.cat(pick)[torch.randperm(sum(p.numel() for p in pick), generator=g)]
    rows = torch.cat([rows, idx[torch.randint(idx.numel(), (n,), generator=g)]])[:n]
    lo, hi = torch.tensor(cfg.low), torch.tensor(cfg.high)
    out = params[rows] + 0.05 * (hi - lo) * torch.randn(n, params.shape[1], generator=g)
    return torch.maximum(torch.minimum(out, hi), lo)


@single_threaded
def gather(env, cfg: WarmStartCfg, log=print) -> tuple[TensorDict, list[dict], tuple[torch.Tensor, dict]]:
    """Demonstrations: ``rounds`` scripted rounds (hindsight-relabelled), then ``dagger_rounds`` rounds in which
    ``student`` acts with each env's command fixed to what its profile achieved, labelled by the hopper."""
    g = torch.Generator().manual_seed(cfg.seed)
    params = sample_params(cfg.demos, env.num_envs, g)
    parts, stats = [], []
    per_env: dict = {}
    h = env.cfg.commands.height
    for r in range(cfg.rounds):
        data, st, per_env = collect_demos(env, cfg.demos, params=params, seed=cfg.seed + r,
                                          pitch_gains=cfg.pitch_gains)
        parts.append(data)
        st["round"] = r
        stats.append(st)
        log(_fmt(st))
        if r < cfg.rounds - 1:
            params = _resample_good(cfg.demos, params, per_env["apex"], per_env["good"], h[0], h[1], g)
    return cast(TensorDict, torch.cat(parts)), stats, (params, per_env)  # type: ignore[arg-type]


def dagger(env, cfg: WarmStartCfg, student, params: torch.Tensor, per_env: dict, seed: int) -> tuple[TensorDict, dict]:
    """One DAgger round: the student acts, commands fixed to each profile's achieved hop, hopper labels."""
    kept = per_env["apex"] > 0
    cmd = torch.cat([per_env["velocity"], per_env["apex"].clamp(*env.cfg.commands.height)[:, None]], dim=-1)
    cmd = torch.where(kept[:, None], cmd, cmd[kept][torch.randint(int(kept.sum()), (cmd.shape[0],))]
                      if kept.any() else cmd)
    r = env.commands.ranges()  # the manager's own (float32) bounds: no clipping warning
    cmd = torch.maximum(torch.minimum(cmd, r[:, 1]), r[:, 0])
    data, st, _ = single_threaded(collect_demos)(env, cfg.demos, params=params, seed=seed, policy=student,
                                                 command=cmd, pitch_gains=cfg.pitch_gains)
    return data, st


def _fmt(st: dict) -> str:
    return (f"[warm-start] round {st.get('round', '?')}: kept {st['samples']:.0f}/{st['samples_total']:.0f} samples, "
            f"{st['hops_kept']:.0f}/{st['hops_total']:.0f} hops, {st['terminations']:.0f} terminations, apex p10 "
            f"{st['apex_p10']:.3f} p50 {st['apex_p50']:.3f} p90 {st['apex_p90']:.3f} max {st['apex_max']:.3f}")


def clone(actor, critic, data: TensorDict, cfg: WarmStartCfg, beta: float = 0.5, log=print,
          update_normalizers: bool = True) -> dict[str, float]:
    """Fit ``actor`` (mean + estimator) and ``critic`` to ``data``; returns the final losses."""
    actor.train()
    critic.train()
    m = data.batch_size[0]
    for i in range(0, m if update_normalizers else 0, 16384):  # normalisers first, over all the data
        chunk = data[i : i + 16384]
        actor.update_normalization(chunk)
        critic.update_normalization(chunk)
    opt_a = torch.optim.Adam(actor.parameters(), lr=cfg.learning_rate)
    opt_c = torch.optim.Adam(critic.parameters(), lr=cfg.learning_rate)
    out: dict[str, float] = {}
    g = torch.Generator().manual_seed(cfg.seed)
    for epoch in range(cfg.epochs):
        perm = torch.randperm(m, generator=g)
        sums = {"bc": 0.0, "estimator": 0.0, "value": 0.0}
        nb = 0
        for i in range(0, m, cfg.batch_size):
            b = data[perm[i : i + cfg.batch_size]]
            mean = actor(b)
            bc = (mean - b["action"]).square().mean()
            reg, _ = actor.estimator_loss(b, actor.last_estimate)
            loss = (1 - beta) * bc + beta * reg
            opt_a.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(actor.parameters(), 1.0)
            opt_a.step()
            sums["bc"] += float(bc.detach())
            sums["estimator"] += float(reg.detach())
            if cfg.fit_critic:
                v = critic(b).squeeze(-1)
                vl = (v - b["ret"]).square().mean()
                opt_c.zero_grad()
                vl.backward()
                torch.nn.utils.clip_grad_norm_(critic.parameters(), 1.0)
                opt_c.step()
                sums["value"] += float(vl.detach())
            nb += 1
        out = {k: v / max(nb, 1) for k, v in sums.items()}
        log(f"[warm-start] epoch {epoch + 1}/{cfg.epochs}: bc {out['bc']:.4f}  estimator {out['estimator']:.4f}  "
            f"value {out['value']:.4f}")
    return out


def warm_start(runner, cfg: WarmStartCfg | None = None, log=print) -> dict:
    """Collect demonstrations in the runner's env, clone them into its actor/critic (with DAgger rounds), set the
    std; returns a summary."""
    cfg = cfg or WarmStartCfg()
    t0 = time.time()
    env = runner.env.env.unwrapped if hasattr(runner.env, "env") else runner.env
    alg = runner.alg
    actor = alg.actor
    data, stats, (params, per_env) = gather(env, cfg, log=log)
    t1 = time.time()
    losses = clone(actor, alg.critic, data, cfg, beta=alg.estimator_beta, log=log)

    def student(obs: TensorDict) -> torch.Tensor:
        actor.eval()
        return actor(obs)

    for d in range(cfg.dagger_rounds):
        new, st = dagger(env, cfg, student, params, per_env, seed=cfg.seed + 100 + d)
        st["round"] = f"dagger {d}"
        stats.append(st)
        log(_fmt(st))
        data = cast(TensorDict, torch.cat([data, new]))  # type: ignore[list-item]
        losses = clone(actor, alg.critic, data, cfg, beta=alg.estimator_beta, log=log, update_normalizers=False)
    alg.set_policy_std(cfg.std)
    alg.set_learning_rate(cfg.ppo_learning_rate)
    actor.train()
    env.reset()
    summary = {"rounds": stats, "losses": losses, "samples": int(data.batch_size[0]),
               "collect_s": t1 - t0, "total_s": time.time() - t0, "std": cfg.std}
    log(f"[warm-start] {summary['samples']} samples, {summary['total_s']:.0f} s")
    return summary


NORMALIZER_COUNT = 10_000_000
"""Sample count given to imported normalisers, so that their statistics move slowly when training resumes."""


def _onnx_arrays(path: Path) -> dict[str, np.ndarray]:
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


def _undo_merged_initializers(state: dict[str, torch.Tensor], main: str, main_net: torch.nn.Module, height: str,
                              height_net: torch.nn.Module) -> None:
    """Restore tensors that the ONNX optimiser merged because they were identical: a height network exported while
    it was still the estimator's copy shares its hidden layers' values with the estimator, and one name is kept."""
    main_shapes = {k: v.shape for k, v in main_net.state_dict().items()}
    for name, ref in height_net.state_dict().items():
        if main_shapes.get(name) != ref.shape:
            continue
        a, b = main + name, height + name
        if b not in state and a in state:
            state[b] = state[a]
        elif a not in state and b in state:
            state[a] = state[b]


def init_from_onnx(runner: Any, path: str | os.PathLike, std: float, learning_rate: float, atol: float = 1e-4) -> dict:
    """Load an ONNX export's actor + estimator into ``runner``'s actor, set the policy std and PPO learning rate,
    and check the actor against onnxruntime on random inputs; returns a summary."""
    actor = runner.alg.actor
    policy_dim = int(actor.obs_normalizer._mean.shape[-1])
    history_dim = int(actor.history_dim)
    state = deploy_state(path, policy_dim, history_dim, float(actor.obs_normalizer.eps))
    deploy_names = {"estimator.": actor.estimator, "actor_mlp.": actor.mlp, "obs_normalizer.": actor.obs_normalizer,
                    "history_normalizer.": actor.history_normalizer}
    if any(k.startswith("estimator.height.") for k in state):  # an export whose base height has its own network
        runner.alg.enable_height_network()
        assert actor.height_estimator is not None
        del deploy_names["estimator."]
        deploy_names = {"estimator.main.": actor.estimator, "estimator.height.": actor.height_estimator,
                        **deploy_names}
        _undo_merged_initializers(state, "estimator.main.", actor.estimator, "estimator.height.", actor.height_estimator)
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
    hist = (torch.randn(8, history_dim, generator=g) * state["history_normalizer._std"]
            + state["history_normalizer._mean"])
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    ref = sess.run(None, {"policy": obs.numpy().astype(np.float32), "history": hist.numpy().astype(np.float32)})[0]
    deploy = actor.as_deploy()
    with torch.no_grad():
        ours = deploy(obs, hist)[0].numpy()
    err = float(np.abs(ours - ref).max())
    if err > atol:
        raise PolicyError(f"{path}: the imported actor differs from the ONNX policy by {err:.2e} (> {atol})")
    return {"init_policy": str(path), "max_abs_error": err, "std": std, "learning_rate": learning_rate}


def start_from_policy(runner: Any, cfg: TrainCfg) -> dict:
    """Load ``cfg.init_policy`` (an ONNX export, or ``shipped``) into the runner; schedule the critic warm-up."""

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


__all__ = ["WarmStartCfg", "deploy_state", "init_from_onnx", "start_from_policy", "warm_start"]
