"""The one rollout loop that ``play.py`` and the evaluation both run: commands -> control loop -> env step, recorded.

``command_at(k)`` gives the user command (N, 4) of step k; the control loop (``DirectLoop`` or the switching
``ControlLoop``) turns it into actions; every step is recorded into a :class:`~omninet_rl.evaluation.trace.Trace` right
before ``env.step``. Evaluation stops watching a robot when its episode ends (``keep_going=False``); play starts it
again (the env resets it, the loop forgets its state) and keeps going.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from omninet_rl.evaluation.trace import Trace


@dataclass
class RolloutResult:
    """What a rollout did besides its trace."""

    steps: int
    """Steps run (fewer than asked when every robot ended and ``keep_going`` is off)."""
    terminated: np.ndarray
    """(N,) bool: the robot's (first, with ``keep_going``) episode ended by a termination (a fall)."""
    num_terminations: int
    """Terminations over all robots and episodes."""


def rollout(env: Any, loop: Any, command_at: Callable[[int], np.ndarray], steps: int, trace: Trace,
            keep_going: bool = False, before_step: Callable[[int, Any, np.ndarray], None] | None = None,
            on_done: Callable[[np.ndarray, np.ndarray], None] | None = None) -> RolloutResult:
    """Run ``steps`` steps; ``before_step(k, decision, command)`` runs after recording (viewers, video);
    ``on_done(ids, terminated)`` after env resets (``keep_going`` only)."""
    n = env.num_envs
    active = np.ones(n, bool)
    terminated = np.zeros(n, bool)
    count = 0
    k = 0
    for k in range(steps):
        cmd = command_at(k)
        d = loop.act(cmd)
        trace.record(env, d, cmd, active)
        if before_step is not None:
            before_step(k, d, cmd)
        _, _, term, trunc, _ = env.step(d.actions)
        term_np = term.cpu().numpy()
        done = term_np | trunc.cpu().numpy()
        terminated |= term_np & active
        count += int(term_np.sum())
        if not done.any():
            continue
        if keep_going:
            ids = np.flatnonzero(done)
            loop.reset(ids)
            if on_done is not None:
                on_done(ids, term_np[ids])
        else:
            active &= ~done
            if not active.any():
                break
    return RolloutResult(steps=k + 1, terminated=terminated, num_terminations=count)


__all__ = ["RolloutResult", "rollout"]
