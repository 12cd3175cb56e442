"""Checkpoint files: atomic writes, checked reads, metadata comparison, finding the newest run. No rsl_rl import.

A checkpoint is rsl-rl's dict (``actor_state_dict``, ``critic_state_dict``, ``optimizer_state_dict``, ``iter``,
``infos``) plus ``CHECKPOINT_KEY`` -> metadata (robot, task, obs variant, obs layout, actor config, deployment info),
so it can be checked on load and exported without building an env.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import tempfile
import warnings
from pathlib import Path
from typing import Any

import torch

CHECKPOINT_KEY = "omninet"
"""Top-level checkpoint key holding the metadata dict."""

CHECKPOINT_FORMAT = 1
"""Version of the metadata layout."""

_MODEL_RE = re.compile(r"^model_(\d+)\.pt$")
_UMASK = os.umask(0)
os.umask(_UMASK)


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be read (missing, truncated, not a torch file, not an omninet checkpoint)."""


class CheckpointMismatchError(CheckpointError):
    """A readable checkpoint made for another robot, obs variant or obs layout than the current run."""


def atomic_write(path: str | os.PathLike, write: Any) -> None:
    """Write a file atomically: ``write(fileobj)`` into a temp file in the same folder, fsync, os.replace.

    A process killed mid-write leaves at most a hidden ``.<name>.*.tmp`` file; ``path`` is either the previous
    complete file or the new complete file, never a partial one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp creates 0600; give the file normal permissions
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _fsync_dir(folder: Path) -> None:
    """Persist the rename itself (best effort; not every platform can open a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_torch_save(obj: Any, path: str | os.PathLike) -> None:
    """``torch.save`` through :func:`atomic_write`."""
    atomic_write(path, lambda f: torch.save(obj, f))


def read_checkpoint(path: str | os.PathLike, map_location: str | torch.device | None = "cpu") -> dict:
    """Load a checkpoint dict, raising :class:`CheckpointError` with the path if it is unreadable."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        # weights_only: omninet checkpoints hold only tensors and plain data, so no pickled code is ever run
        loaded = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as e:  # truncated zip, garbage, pickle errors, foreign objects
        # the first line only: torch's own hint ("weights_only=False will likely succeed") is wrong advice here
        reason = str(e).strip().splitlines()[0] if str(e).strip() else ""
        if "weights_only" in reason or "Weights only" in reason:
            reason = "its contents are not plain tensors and data"
        raise CheckpointError(
            f"checkpoint {path} is corrupt or not a plain torch checkpoint ({type(e).__name__}: {reason})"
        ) from None
    if not isinstance(loaded, dict) or "actor_state_dict" not in loaded:
        raise CheckpointError(f"checkpoint {path} is not an rsl-rl checkpoint (no actor_state_dict)")
    if CHECKPOINT_KEY not in loaded:
        raise CheckpointError(f"checkpoint {path} has no '{CHECKPOINT_KEY}' metadata; not written by omninet")
    return loaded


LEGACY_MOTOR = "ideal"
"""Motor model of a checkpoint whose metadata has no ``motor`` entry (such checkpoints are all ``ideal``-motor runs)."""


def check_metadata(saved: dict, current: dict, path: str | os.PathLike = "<checkpoint>",
                   allow_motor_change: bool = False) -> None:
    """Raise :class:`CheckpointMismatchError` naming every field where ``saved`` and ``current`` disagree.

    Robot, motor model, obs variant, obs layout and action count must match; a different task only warns
    (fine-tuning a trot policy from a jump policy, or back, is legitimate), and so does a different motor model
    with ``allow_motor_change`` (fine-tuning a policy onto the other motor model).
    """
    problems = []
    s_motor, c_motor = saved.get("motor", LEGACY_MOTOR), current.get("motor", LEGACY_MOTOR)
    if s_motor != c_motor:
        if allow_motor_change:
            warnings.warn(f"checkpoint {path} was trained with {s_motor!r} motors, this run uses {c_motor!r}; "
                          "fine-tuning it onto them", stacklevel=2)
        else:
            problems.append(f"motor: checkpoint has {s_motor!r}, this run has {c_motor!r} (--motor {s_motor} to "
                            "match, or --allow-motor-change to fine-tune onto the new motors)")
    for key in ("robot", "obs_variant", "num_actions"):
        if saved.get(key) != current.get(key):
            problems.append(f"{key}: checkpoint has {saved.get(key)!r}, this run has {current.get(key)!r}")
    s_layout, c_layout = saved.get("obs_layout", {}), current.get("obs_layout", {})
    for group in sorted(set(s_layout) | set(c_layout)):
        if s_layout.get(group) != c_layout.get(group):
            problems.append(
                f"obs group {group!r}: checkpoint has dim {s_layout.get(group)}, this run has {c_layout.get(group)}"
            )
    if problems:
        raise CheckpointMismatchError(f"checkpoint {path} does not match this run:\n  " + "\n  ".join(problems))
    if saved.get("task") != current.get("task"):
        warnings.warn(f"checkpoint {path} was trained on task {saved.get('task')!r}, this run is "
                      f"{current.get('task')!r}; loading anyway", stacklevel=2)


def list_checkpoints(run_dir: str | os.PathLike) -> list[Path]:
    """``model_<it>.pt`` files of a run folder, by iteration (temp files are ignored)."""
    run_dir = Path(run_dir)
    found = [(int(m.group(1)), p) for p in run_dir.glob("model_*.pt") if (m := _MODEL_RE.match(p.name))]
    return [p for _, p in sorted(found)]


def find_latest_checkpoint(experiment_dir: str | os.PathLike) -> Path:
    """Newest checkpoint under ``logs/<task>-<robot>``: the last checkpoint of the run folder whose last checkpoint
    was written most recently (folder names do not matter: a copied ``backup/`` never wins by its name)."""
    experiment_dir = Path(experiment_dir)
    runs = [p for p in experiment_dir.iterdir() if p.is_dir()] if experiment_dir.is_dir() else []
    last = [(ckpts[-1].stat().st_mtime, ckpts[-1]) for run in runs if (ckpts := list_checkpoints(run))]
    if not last:
        raise CheckpointError(f"no checkpoint (model_<it>.pt) in any run folder under {experiment_dir}")
    return max(last, key=lambda t: t[0])[1]


WEIGHTS_ONLY_KEYS = ("actor_state_dict", "critic_state_dict", "iter", "infos", CHECKPOINT_KEY)
"""What a weights-only checkpoint keeps: no optimizer state (about a third of the size)."""


def slim_checkpoint(src: str | os.PathLike, dst: str | os.PathLike) -> Path:
    """Write a weights-only copy of a checkpoint (for git: a training chain to resume on another machine, or a
    shipped policy to fine-tune). Resuming it starts a fresh Adam at the saved learning rate."""
    loaded = read_checkpoint(src)
    out = {k: loaded[k] for k in WEIGHTS_ONLY_KEYS if k in loaded}
    groups = (loaded.get("optimizer_state_dict") or {}).get("param_groups") or [{}]
    out["learning_rate"] = groups[0].get("lr", loaded.get("learning_rate"))
    atomic_torch_save(out, dst)
    return Path(dst)


def remove_stale_temp_files(folder: str | os.PathLike) -> int:
    """Delete ``.<name>.*.tmp`` files that a killed writer left in ``folder``; returns how many."""
    n = 0
    for p in Path(folder).glob(".*.tmp"):
        try:
            p.unlink()
            n += 1
        except OSError:
            pass
    return n


def resolve_checkpoint(resume: str, experiment_dir: str | os.PathLike) -> Path:
    """``--resume`` argument -> checkpoint file: "latest", a run folder (its last checkpoint) or a file."""
    if resume == "latest":
        return find_latest_checkpoint(experiment_dir)
    path = Path(resume)
    if path.is_dir():
        ckpts = list_checkpoints(path)
        if not ckpts:
            raise CheckpointError(f"run folder {path} has no model_<it>.pt")
        return ckpts[-1]
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    return path


def checkpoint_run_name(path: str | os.PathLike) -> str:
    """The run name (``TrainCfg.run_name``) a checkpoint's run was started with; "" when it had none.

    Raises:
        CheckpointError: the file is not a readable omninet checkpoint.
    """
    train_cfg = read_checkpoint(path)[CHECKPOINT_KEY].get("train_cfg") or {}
    name = train_cfg.get("run_name") or ""
    return name if isinstance(name, str) else ""


def to_plain(x: Any) -> Any:
    """Recursively convert dataclasses, tuples, paths, devices and tensors to JSON/YAML-safe values."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: to_plain(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, dict):
        return {str(k): to_plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_plain(v) for v in x]
    if isinstance(x, torch.Tensor):
        return x.tolist()
    if isinstance(x, bool) or x is None:
        return x
    for kind in (str, int, float):  # also unwraps subclasses such as torch's TorchVersion
        if isinstance(x, kind):
            return kind(x)
    if hasattr(x, "tolist"):
        return x.tolist()  # pyright: ignore[reportAttributeAccessIssue]  (numpy / torch values)
    return str(x)




def main(argv: list[str] | None = None) -> int:
    """CLI: ``python -m omninet_rl.checkpoints slim SRC DST`` writes a weights-only copy of a checkpoint."""

    p = argparse.ArgumentParser(prog="python -m omninet_rl.checkpoints", description=main.__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("slim", help="weights-only copy (no optimizer state), resumable with train.py --resume")
    s.add_argument("src")
    s.add_argument("dst")
    a = p.parse_args(argv)
    try:
        out = slim_checkpoint(a.src, a.dst)
    except CheckpointError as e:
        p.exit(2, f"error: {e}\n")
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
