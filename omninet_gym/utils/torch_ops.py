"""How the env runs its torch math: one spelling per device, and small ops on one intra-op thread."""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import torch

F = TypeVar("F", bound=Callable[..., Any])


def single_threaded(fn: F) -> F:
    """Run the env's torch math on one intra-op thread, restoring the caller's setting afterwards.

    The env's tensors are small elementwise work ((N, <=920) at most); with several OpenMP threads each op pays a
    barrier, and a busy core (the physics pool, another process) turns microseconds into milliseconds: measured
    200x slower reward computation at N=4096 with 2 threads on a loaded 2-core machine. The learner's matrix work
    keeps its own thread count.
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        previous = torch.get_num_threads()
        if previous == 1:
            return fn(*args, **kwargs)
        torch.set_num_threads(1)
        try:
            return fn(*args, **kwargs)
        finally:
            torch.set_num_threads(previous)

    return wrapper  # type: ignore[return-value]


def user_stacklevel() -> int:
    """The ``warnings.warn`` stacklevel of the first frame outside this package: a warning points at the user's
    line, however deep inside the env (decorators included) it is raised."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # the omninet_gym package
    frame, level = sys._getframe(1), 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(here):
        frame, level = frame.f_back, level + 1
    return level


def format_ranges(names: tuple[str, ...] | list[str], ranges: list[list[float]]) -> str:
    """``v_x [-0.2, 1], height [0.32, 0.7]``: ranges in 4 significant digits (no float32 noise)."""
    return ", ".join(f"{n} [{lo:.4g}, {hi:.4g}]" for n, (lo, hi) in zip(names, ranges))


def normalize_device(device: str | torch.device) -> torch.device:
    """One spelling per device: ``cpu:0`` -> ``cpu``, ``cuda`` -> ``cuda:<current>``; unavailable CUDA is refused."""
    try:
        d = torch.device(device)
    except (RuntimeError, TypeError) as e:
        raise ValueError(f"invalid device {device!r}: {e}") from None
    if d.type == "cpu":
        return torch.device("cpu")
    if d.type == "cuda":
        if not torch.cuda.is_available():
            raise ValueError(f"device {device!r} asked for, but CUDA is not available (torch {torch.__version__})")
        return torch.device("cuda", torch.cuda.current_device() if d.index is None else d.index)
    return d


__all__ = ["normalize_device", "single_threaded"]
