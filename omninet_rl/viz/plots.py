"""Matplotlib figures of a trial: estimated vs real base height (paper Fig. 3/5) and joint angles and torques per
leg with the jump phases shaded (Fig. 7: standing grey, take-off yellow, flight red, landing purple)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from omninet_robots.spec import JOINT_PARTS, LEGS

PHASE_NAMES: tuple[str, ...] = ("stance", "take-off", "flight (up)", "flight (down)", "landing")
"""``omninet_gym.mdp.jump.Phase`` values 0..4."""

PHASE_COLORS: tuple[str, ...] = ("#b0b0b0", "#f2d24b", "#e0533d", "#c0392b", "#8e5ac8")
"""Fig. 7 band colours (both flight halves red)."""

JOINTS: tuple[str, ...] = JOINT_PARTS


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def phase_bands(ax: Any, t: np.ndarray, phase: np.ndarray, alpha: float = 0.25) -> None:
    """Shade contiguous runs of each phase."""
    if len(t) == 0:
        return
    dt = t[1] - t[0] if len(t) > 1 else 0.02
    start = 0
    for k in range(1, len(phase) + 1):
        if k == len(phase) or phase[k] != phase[start]:
            p = int(phase[start])
            ax.axvspan(t[start] - dt / 2, t[k - 1] + dt / 2, color=PHASE_COLORS[p % len(PHASE_COLORS)],
                       alpha=alpha, lw=0)
            start = k


def plot_height(tr: dict[str, np.ndarray], dt: float, path: str | os.PathLike, jumps: Sequence[dict] = (),
                title: str = "", tolerance: float = 0.04, **_: Any) -> None:
    """Real vs estimated base height with the commanded height and its +-0.04 m success band; switch points."""
    plt = _pyplot()
    n = len(tr["base_height"])
    w = slice(0, n)  # the whole trial
    t = np.arange(n)[w] * dt
    fig, ax = plt.subplots(figsize=(8, 4), dpi=110)
    phase_bands(ax, t, tr["phase"][w], alpha=0.18)
    cmd = tr["command"][w, 3]
    ax.fill_between(t, cmd - tolerance, cmd + tolerance, color="tab:green", alpha=0.15, lw=0, label="command ±0.04 m")
    ax.plot(t, cmd, color="tab:green", lw=1.2, label="commanded height")
    ax.plot(t, tr["base_height"][w], color="tab:red", lw=1.8, label="real height")
    est = tr["est"][w, 0]
    if np.isfinite(est).any():
        ax.plot(t, est, color="tab:blue", lw=1.5, ls="--", label="estimated height")
    sw = np.flatnonzero(tr["switched"][w])
    if sw.size:
        ax.plot(t[sw], est[sw] if np.isfinite(est).any() else tr["base_height"][w][sw], "kv", ms=7,
                label="switch point")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("base height [m]")
    ax.set_title(title or "estimated vs real base height")
    ax.grid(alpha=0.3)
    from matplotlib.patches import Patch

    handles, _ = ax.get_legend_handles_labels()
    handles += [Patch(color=PHASE_COLORS[p], alpha=0.3, label=PHASE_NAMES[p]) for p in (0, 1, 2, 4)]
    ax.legend(handles=handles, loc="upper right", fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_joints(tr: dict[str, np.ndarray], dt: float, path: str | os.PathLike, jumps: Sequence[dict] = (),
                title: str = "", torque_limits: Sequence[float] | None = None, **_: Any) -> None:
    """Angles (top row) and torques (bottom row) of each leg's three joints, phases shaded, torque limits dashed."""
    plt = _pyplot()
    from matplotlib.patches import Patch

    n = len(tr["q"])
    w = slice(0, n)  # the whole trial
    t = np.arange(n)[w] * dt
    fig, axes = plt.subplots(2, 4, figsize=(15, 6), dpi=100, sharex=True)
    colors = ("tab:blue", "tab:orange", "tab:green")
    for leg in range(4):
        for row, (key, unit) in enumerate((("q", "angle [rad]"), ("tau", "torque [N m]"))):
            ax = axes[row, leg]
            phase_bands(ax, t, tr["phase"][w])
            for j in range(3):
                ax.plot(t, tr[key][w, 3 * leg + j], color=colors[j], lw=1.2, label=JOINTS[j])
                if key == "tau" and torque_limits is not None:
                    lim = float(torque_limits[3 * leg + j])
                    for s in (1, -1):
                        ax.axhline(s * lim, color=colors[j], ls=":", lw=0.8)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(LEGS[leg])
            if leg == 0:
                ax.set_ylabel(unit)
            if row == 1:
                ax.set_xlabel("time [s]")
    handles = [plt.Line2D([], [], color=c, label=j) for c, j in zip(colors, JOINTS)]
    handles += [Patch(color=PHASE_COLORS[p], alpha=0.4, label=PHASE_NAMES[p]) for p in (0, 1, 2, 3, 4)]
    fig.legend(handles=handles, loc="upper center", ncol=8, fontsize=8)
    fig.suptitle(title, y=0.995, fontsize=9, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(path)
    plt.close(fig)
