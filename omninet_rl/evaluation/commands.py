"""Commands for evaluation and play: the evaluation's named command sets and ``--commands`` parsing, play's timed
scripts (``--script``), and the check that warns when a command leaves the ranges a policy was trained on."""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from omninet_gym import make_cfg

COMMAND_COLUMNS: tuple[str, ...] = ("lin_vel_x", "lin_vel_y", "yaw_rate", "height")


@dataclass(frozen=True)
class EvalCommand:
    """One evaluation command."""

    name: str
    """Label used in tables and file names."""
    vx: float = 0.0
    """Forward velocity [m/s]."""
    vy: float = 0.0
    """Lateral velocity [m/s]."""
    yaw_rate: float = 0.0
    """Yaw rate [rad/s]."""
    height: float = 0.66
    """Height command [m] (apex of the base)."""

    def array(self) -> np.ndarray:
        return np.array([self.vx, self.vy, self.yaw_rate, self.height], np.float64)


DEFAULT_COMMANDS: tuple[EvalCommand, ...] = (
    EvalCommand("up-0.66", height=0.66),  # Fig. 3A / 5 left
    EvalCommand("up-0.52", height=0.52),  # Fig. 3B / 5 right
    EvalCommand("forward-0.65", vx=1.0, height=0.65),  # Table IV: "0.65 m forward-jump task"
    EvalCommand("side-0.55", vy=0.5, height=0.55),  # versatile jump (III-C-2)
    EvalCommand("yaw-0.60", yaw_rate=0.8, height=0.60),  # yaw-turning jump within the trained yaw range
)
"""The default command set: the paper's up-jumps, its Table IV forward jump, a side and a yaw jump."""


class CommandChecker:
    """Warns once per command column when a command leaves the range the policy was trained on."""

    def __init__(self, ranges: np.ndarray, jump_min_height: float, stand_height: float):
        self.ranges = np.asarray(ranges, np.float64).reshape(4, 2)
        self.jump_min_height = jump_min_height
        self.stand_height = stand_height
        self.warned: set[str] = set()
        self.messages: list[str] = []

    def outside(self, cmd: np.ndarray) -> list[str]:
        """Messages for every column of ``cmd`` (4,) outside the trained ranges."""
        msgs = []
        for c, name in enumerate(COMMAND_COLUMNS):
            v = float(cmd[c])
            lo, hi = self.ranges[c]
            if c == 3 and v < self.jump_min_height:  # any stand/trot height is the stand class
                continue
            if c == 3:
                lo = max(lo, self.jump_min_height)
            if v < lo - 1e-6 or v > hi + 1e-6:
                msgs.append(f"command {name}={v:g} is outside the trained range [{lo:g}, {hi:g}]: extrapolation, "
                            "the policy never saw it in training")
        return msgs

    def check(self, cmd: np.ndarray, warn: bool = True) -> list[str]:
        """Messages (once per command column) about out-of-range values in commands (n, 4) or (4,); with ``warn``
        also issued as ``UserWarning``. The commands still run: out of range is extrapolation, not an error."""
        new = []
        for row in np.atleast_2d(cmd):
            for msg in self.outside(row):
                key = msg.split("=")[0]
                if key not in self.warned:
                    self.warned.add(key)
                    new.append(msg)
                    if warn:
                        warnings.warn(msg, stacklevel=2)
        self.messages += new
        return new


def default_ranges(task: str, robot: str) -> np.ndarray:
    """(4, 2) command ranges of the training preset (when a policy's JSON has none)."""

    c = make_cfg(task, robot).commands
    hs = list(c.height_levels) if c.height_levels else list(c.height)
    hs.append(c.stand_height)
    return np.array([c.lin_vel_x, c.lin_vel_y, c.yaw_rate, [min(hs), max(hs)]], np.float64)


def parse_commands(spec: str | None) -> list[EvalCommand]:
    """``None``/``default``: the default set; ``name,name``: a subset; a ``.json`` file: a list of command dicts."""
    if spec in (None, "", "default"):
        return list(DEFAULT_COMMANDS)
    if spec.endswith(".json"):
        try:
            items = json.loads(Path(spec).read_text())
            return [EvalCommand(**d) for d in items]
        except (OSError, json.JSONDecodeError, TypeError) as e:
            raise ValueError(f"cannot read commands from {spec}: {e}") from e
    by_name = {c.name: c for c in DEFAULT_COMMANDS}
    names = [s.strip() for s in spec.split(",") if s.strip()]
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ValueError(f"unknown commands {unknown}; valid: {list(by_name)} or a .json file")
    return [by_name[n] for n in names]


# -- timed scripts (play.py --script) ---------------------------------------------------------------------
STAND = 0.32
"""The stand/trot height command of a script segment that asks for no jump."""


@dataclass(frozen=True)
class Segment(EvalCommand):
    """One part of a timed command script: a command (``name`` is its label) held for ``duration_s``."""

    height: float = STAND
    """Height command [m]; below the jump threshold (0.38) it is the stand/trot command."""
    duration_s: float = 1.0
    """How long this command is held [s]."""

    @property
    def label(self) -> str:
        return self.name


def _seg(label: str, duration_s: float, **command: float) -> Segment:
    return Segment(label, duration_s=duration_s, **command)


YAW_270_RATE = round(np.deg2rad(270.0) / 0.8, 2)
"""Yaw rate [rad/s] that turns 270 deg over ~0.8 s of take-off and flight (far outside the trained +-0.8 rad/s:
the authors never trained yaw commands, docs/notes/sources.md §S3, so this is always extrapolation)."""

SCRIPTS: dict[str, tuple[Segment, ...]] = {
    "demo": (
        _seg("stand", 1.0),
        _seg("forward jump", 2.0, vx=1.0, height=0.66),
        _seg("stand", 1.0),
        _seg("side jump", 2.0, vy=0.5, height=0.55),
        _seg("stand", 1.0),
        _seg("270 deg yaw jump", 1.2, yaw_rate=YAW_270_RATE, height=0.62),
        _seg("stand", 1.5),
    ),
    "forward": (_seg("stand", 1.0), _seg("forward jump", 3.0, vx=1.0, height=0.66), _seg("stand", 1.0)),
    "up": (_seg("stand", 1.0), _seg("up jump 0.66", 2.0, height=0.66), _seg("stand", 1.0),
           _seg("up jump 0.52", 2.0, height=0.52), _seg("stand", 1.0)),
    "side": (_seg("stand", 1.0), _seg("side jump", 3.0, vy=0.5, height=0.55), _seg("stand", 1.0)),
    "yaw270": (_seg("stand", 1.0), _seg("270 deg yaw jump", 1.2, yaw_rate=YAW_270_RATE, height=0.62),
               _seg("stand", 2.0)),
    "paper": (  # the paper's demo (Sec. III-D, Fig. 8): stand, trot, up jump, forward, side and turning jumps, trot
        _seg("stand", 1.5),
        _seg("trot", 2.0, vx=0.6),
        _seg("stand", 1.0),
        _seg("up jump 0.66", 2.0, height=0.66),
        _seg("stand", 1.5),
        _seg("forward jump", 2.0, vx=1.5, height=0.55),
        _seg("stand", 1.0),
        _seg("side jump", 2.0, vy=0.6, height=0.55),
        _seg("stand", 1.0),
        _seg("yaw-turning jump", 2.0, yaw_rate=3.0, height=0.55),
        _seg("stand", 1.0),
        _seg("trot", 2.0, vx=0.6),
        _seg("stand", 1.0),
    ),
    "stand": (_seg("stand", 5.0),),  # the stand command alone for 5 s: base height std and falls
    "stand-jump": (  # a quiet stand, jumps on command, and the stand again (score with evaluate --script)
        _seg("stand", 3.5),
        _seg("up jump 0.50", 2.0, height=0.50),
        _seg("stand", 3.5),
    ),
    "walk-jump": (
        _seg("trot", 2.0, vx=0.5),
        _seg("walking jump", 1.0, vx=0.5, height=0.60),
        _seg("trot", 2.0, vx=0.5),
        _seg("walking jump", 1.0, vx=0.5, height=0.60),
        _seg("trot", 2.0, vx=0.5),
        _seg("stand", 1.0),
    ),
}
"""Built-in ``--script`` sequences (stand, forward, side and 270 deg yaw jumps; the paper's demo; Fig. 8's
walk-jump)."""


def load_script(spec: str) -> tuple[Segment, ...]:
    """A built-in script name or a JSON file with a list of segment dicts ({label, duration_s, vx, ...})."""
    if spec in SCRIPTS:
        return SCRIPTS[spec]
    path = Path(spec)
    if path.suffix == ".json":
        try:
            items = json.loads(path.read_text())
            return tuple(Segment(**{("name" if k == "label" else k): v for k, v in d.items()}) for d in items)
        except (OSError, json.JSONDecodeError, TypeError) as e:
            raise ValueError(f"cannot read script {spec}: {e}") from e
    raise ValueError(f"unknown script {spec!r}; built-in: {list(SCRIPTS)}, or a .json file of segments")


class CommandSource:
    """The user command at each control step: fixed, or a timed script."""

    def __init__(self, fixed: np.ndarray | None = None, script: tuple[Segment, ...] = (), dt: float = 0.02):
        self.fixed = fixed
        self.script = script
        self.bounds = np.cumsum([round(s.duration_s / dt) for s in script]) if script else np.zeros(0, int)

    @property
    def num_steps(self) -> int | None:
        return int(self.bounds[-1]) if len(self.bounds) else None

    def at(self, k: int) -> tuple[np.ndarray, str]:
        """(command (4,), label) at step ``k`` (a script holds its last segment after it ends)."""
        if self.fixed is not None:
            return self.fixed, "command"
        i = min(int(np.searchsorted(self.bounds, k, side="right")), len(self.script) - 1)
        return self.script[i].array(), self.script[i].label
