"""Export a checkpoint for deployment: ``python -m omninet_rl.cli.export CHECKPOINT [--out DIR]`` writes
``policy.onnx``, ``policy.pt`` (TorchScript) and ``policy.json`` (the deployment contract)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from omninet_rl.checkpoints import CheckpointError
from omninet_rl.deploy.export import export_actor
from omninet_rl.rsl import load_actor


def export_checkpoint(path: str | os.PathLike, out_dir: str | os.PathLike | None = None) -> dict[str, Path]:
    """Export a checkpoint file; default ``out_dir`` is ``exported/`` beside it."""
    path = Path(path)
    actor, meta, loaded = load_actor(path)
    out = Path(out_dir) if out_dir is not None else path.parent / "exported"
    return export_actor(actor, meta, out, iteration=int(loaded.get("iter", -1)), checkpoint=path.name)


def main(argv: list[str] | None = None) -> int:
    """CLI: ``python -m omninet_rl.cli.export CHECKPOINT [--out DIR]``."""
    parser = argparse.ArgumentParser(prog="python -m omninet_rl.cli.export",
                                     description=(__doc__ or "").split("\n\n")[0])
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
