"""The evaluation with Gaussian noise of std σ added to the policy's joint targets: how far the deterministic
(deployed) policy's behaviour is from the sampled one PPO trains on.

    python bench/eval/action_noise.py --sigma 0.15 -- --checkpoint RUN/model_3149.pt --commands C.json \
        --trials 30 --eval-seed 30000 --terminations authors --out OUT

Everything after ``--`` goes to ``python -m omninet_rl.evaluate`` unchanged; the noise is drawn per step, robot and
joint from ``--noise-seed``, on the action the policy outputs (before the env's action scale), as the training
policy's Gaussian does, and σ and the noise seed are written to ``OUT/action_noise.json`` beside the report.
Command trials only (not ``--script``, not ``--controller``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import torch

from omninet_rl.evaluation import trials
from omninet_rl.evaluation.evaluate import build_parser
from omninet_rl.evaluation.evaluate import main as evaluate_main


class NoisyLoop:
    """A policy loop whose actions get N(0, σ²) noise added."""

    def __init__(self, loop: Any, sigma: float, gen: torch.Generator) -> None:
        self.loop, self.sigma, self.gen = loop, sigma, gen

    def act(self, command: Any) -> Any:
        d = self.loop.act(command)
        noise = torch.randn(d.actions.shape, generator=self.gen, dtype=d.actions.dtype) * self.sigma
        d.actions = d.actions + noise.to(d.actions.device)
        return d

    def __getattr__(self, name: str) -> Any:
        return getattr(self.loop, name)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" not in argv:
        raise SystemExit("usage: action_noise.py --sigma S [--noise-seed K] -- <evaluate flags>")
    cut = argv.index("--")
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sigma", type=float, required=True, help="noise std on every joint target (policy units)")
    p.add_argument("--noise-seed", type=int, default=0)
    args = p.parse_args(argv[:cut])
    if args.sigma < 0:
        raise SystemExit(f"--sigma must be >= 0, got {args.sigma}")
    rest = argv[cut + 1:]
    ev = build_parser().parse_args(rest)
    if ev.script is not None or ev.controller:
        raise SystemExit("action_noise.py runs command trials only (no --script, no --controller)")
    if ev.out is None:
        raise SystemExit("action_noise.py needs --out DIR among the evaluate flags (the noise is recorded there)")
    gen = torch.Generator().manual_seed(args.noise_seed)
    inner = trials.rollout

    def noisy_rollout(env: Any, loop: Any, *a: Any, **k: Any) -> Any:
        return inner(env, NoisyLoop(loop, args.sigma, gen), *a, **k)

    trials.rollout = noisy_rollout  # type: ignore[assignment]
    rc = evaluate_main(rest)
    out = Path(ev.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "action_noise.json").write_text(json.dumps({"sigma": args.sigma, "noise_seed": args.noise_seed}) + "\n")
    print(f"[action_noise] sigma {args.sigma}, noise seed {args.noise_seed}: recorded in {out / 'action_noise.json'}")
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
