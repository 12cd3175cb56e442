"""The deploy-time low-level loop of the paper's Fig. 2: exported policies plus the switching state machine.

Two rules from the paper, both driven by the estimated base height h_est (estimate channel 0 of the jump policy):

* **jump -> stand** (Sec. II-C, Fig. 4): after the robot lands, a step counter opens a *switch zone*; the first
  inflection point of h_est inside it (its first local minimum: the landing compression bottoms out) is the switch
  point, where the controller leaves the jump state for the standing state. No inflection inside the zone: switch at
  its end. User input (a jump height command) brings it back to jumping.
* **trot <-> jump** (Sec. III-D, Fig. 8): on the ground the trot policy runs while h_est < 0.4; at h_est >= 0.4
  the jump policy is loaded.

The paper gives only these numbers (0.2 s zone, 0.4 m threshold); how a jump starts from a trot is not stated. Here
the user's jump request (a height command >= ``jump_min_height``, the env's jump/stand split) starts it, as Sec.
II-C says ("according to the user input"); while jumping the jump policy runs whatever h_est reads. Landing is
detected from h_est alone (it crosses ``landing_height`` downwards after having reached ``airborne_height``), so
the same loop runs on hardware without contact sensors. Defaults follow docs/notes/sources.md §S11 #26.

:class:`SwitchStateMachine` is pure numpy over N robots and knows nothing about policies or the simulator (the tests
drive it with scripted h_est traces). :class:`ControlLoop` holds the policies and runs it against an ``OmniJumpEnv``;
:class:`DirectLoop` is the plain "one policy, user command" loop with the same interface.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch


class Mode(enum.IntEnum):
    """State of the jump state machine."""

    STAND = 0
    """On the ground: the stand/trot command; the policy is picked by the h_est gait rule."""
    JUMP = 1
    """A jump is under way: the jump policy with the user's jump command, until touch-down."""
    LANDING = 2
    """Touched down: the switch zone is open, looking for the first inflection of h_est."""


class Net(enum.IntEnum):
    """Which policy drives the robot this step."""

    JUMP = 0
    TROT = 1


MODE_NAMES = {Mode.STAND: "stand", Mode.JUMP: "jump", Mode.LANDING: "landing"}
NET_NAMES = {Net.JUMP: "jump", Net.TROT: "trot"}


NEVER_JUMPED = np.iinfo(np.int64).max // 2
"""``SwitchStateMachine.stand_steps`` of a robot that has not jumped since its reset."""


@dataclass
class SwitchCfg:
    """Thresholds of the switching state machine (paper Sec. II-C and III-D; docs/notes/sources.md §S11 #26)."""

    gait_switch_height: float = 0.4
    """On the ground the trot policy runs while h_est is below this, the jump policy at or above (III-D)."""
    airborne_height: float = 0.4
    """In the jump state, h_est reaching this [m] means the robot is in flight."""
    landing_height: float = 0.4
    """After a flight, h_est falling below this [m] is the touch-down: the step counter and switch zone start."""
    switch_zone_steps: int = 10
    """Length of the switch zone in control steps (paper: ~0.2 s; 10 steps at 50 Hz)."""
    inflection_tolerance: float = 0.005
    """A local minimum of h_est counts once h_est has risen this much [m] above the lowest value since touch-down
    (0: the first sign change of the slope; > 0 ignores estimator noise on the way down)."""
    min_stand_steps: int = 0
    """After a switch, stand at least this many steps before a held jump request starts the next jump (0: right
    after the switch). A pause on the stand command breaks the jump policy's rhythm (paper demo, shipped pair:
    27-44 % successful jumps at 25 steps (0.5 s), 59-65 % at 0; docs/evaluation.md)."""
    takeoff_timeout_steps: int = 150
    """A jump that never reaches ``airborne_height`` within this many steps (3 s) gives up; 0 waits forever."""
    continuous: bool = True
    """A held jump request jumps again after each stand pause (Fig. 7: continuous jumps); False: one jump per
    request, re-armed when the request is released."""
    stand_height: float = 0.32
    """Height command [m] given to the policies on the ground (the env's stand/trot command)."""
    jump_min_height: float = 0.38
    """User height commands at or above this [m] request a jump (the env's ``CommandsCfg.jump_min_height``)."""
    trot_between_jumps: bool = False
    """With a trot policy: False (default) keeps the jump policy on the ground between the continuous jumps of a
    held jump request (its own landings and stand; the trot policy takes over when the request ends); True hands
    every landing to the trot policy (the h_est gait rule alone). docs/evaluation.md has the measured difference."""
    handover_settle_steps: int = 25
    """After a jump (its switch, or a withdrawn request's return to STAND) the jump policy keeps the robot, on the
    stand command, for this many steps (0.5 s) before the trot policy may take over: handed over at once, the trot
    policy gets robots still carrying a jump's momentum or mid-push (paper demo: 5-8 falls in 30 trials at 0, none
    at 25; docs/evaluation.md). It applies once the request has ended, not between held jumps with
    ``trot_between_jumps``."""


@dataclass
class SwitchEvent:
    """Something the state machine did at step ``step`` for robot ``env``."""

    step: int
    env: int
    kind: str
    """``jump_start``, ``takeoff``, ``touchdown``, ``switch``, ``no_takeoff``, ``abort`` or ``net``."""
    detail: str = ""
    h_est: float = float("nan")


@dataclass
class SwitchOutput:
    """What the state machine decided for this step (arrays over N robots)."""

    mode: np.ndarray
    """(N,) :class:`Mode`."""
    net: np.ndarray
    """(N,) :class:`Net`."""
    command: np.ndarray
    """(N, 4) command [v_x, v_y, yaw_rate, height] to give the selected policy."""
    switched: np.ndarray
    """(N,) bool: the jump -> stand switch point is this step."""
    events: list[SwitchEvent] = field(default_factory=list)


class SwitchStateMachine:
    """Per-robot jump/stand state machine and h_est gait rule (numpy, N robots)."""

    def __init__(self, num_envs: int = 1, cfg: SwitchCfg | None = None, have_trot: bool = True):
        self.cfg = cfg or SwitchCfg()
        self.num_envs = int(num_envs)
        self.have_trot = bool(have_trot)
        n = self.num_envs
        self.t = 0
        """Update count (the step counter of the whole loop)."""
        self.mode = np.full(n, int(Mode.STAND), np.int64)
        self.net = np.full(n, int(Net.TROT if have_trot else Net.JUMP), np.int64)
        self.steps_in_mode = np.zeros(n, np.int64)
        self.airborne = np.zeros(n, bool)
        self.zone_step = np.zeros(n, np.int64)
        """Steps since touch-down (the paper's step counter), valid in LANDING."""
        self.run_min = np.full(n, np.inf)
        self.min_step = np.full(n, -1, np.int64)
        """Step of the lowest h_est since the last touch-down (the inflection point)."""
        self.armed = np.ones(n, bool)
        self.switch_steps: list[list[int]] = [[] for _ in range(n)]
        """Per robot: the steps at which the jump -> stand switch happened."""
        self.min_steps: list[list[int]] = [[] for _ in range(n)]
        """Per robot: the inflection (minimum) step that each switch confirmed (or the zone end)."""
        self.stand_steps = np.full(n, NEVER_JUMPED, np.int64)
        """Steps in STAND since the last jump ended (its switch, or a request withdrawn before take-off), for
        ``min_stand_steps`` and ``handover_settle_steps``; ``NEVER_JUMPED`` until the first jump."""

    def reset(self, env_ids: np.ndarray | list[int] | None = None) -> None:
        """Back to STAND (episode restart of those robots)."""
        ids = np.arange(self.num_envs) if env_ids is None else np.asarray(env_ids, np.int64).reshape(-1)
        self.mode[ids] = int(Mode.STAND)
        self.steps_in_mode[ids] = 0
        self.airborne[ids] = False
        self.zone_step[ids] = 0
        self.run_min[ids] = np.inf
        self.min_step[ids] = -1
        self.armed[ids] = True
        self.stand_steps[ids] = NEVER_JUMPED

    def _enter(self, mask: np.ndarray, mode: Mode) -> None:
        self.mode[mask] = int(mode)
        self.steps_in_mode[mask] = 0

    def update(self, h_est: np.ndarray, request: np.ndarray) -> SwitchOutput:
        """Advance one control step with the current estimate ``h_est`` (N,) and user commands ``request`` (N, 4)."""
        c = self.cfg
        h = np.asarray(h_est, np.float64).reshape(self.num_envs)
        req = np.asarray(request, np.float64).reshape(self.num_envs, 4)
        h_ok = np.isfinite(h)
        events: list[SwitchEvent] = []
        t = self.t

        def note(mask: np.ndarray, kind: str, detail: str = "") -> None:
            for i in np.flatnonzero(mask):
                events.append(SwitchEvent(t, int(i), kind, detail, float(h[i])))

        want_jump = req[:, 3] >= c.jump_min_height
        self.armed |= ~want_jump
        self.steps_in_mode += 1
        switched = np.zeros(self.num_envs, bool)

        # STAND -> JUMP on user input
        stand = self.mode == int(Mode.STAND)
        self.stand_steps = np.where(stand, self.stand_steps + 1, 0)
        start = stand & want_jump & (self.armed | c.continuous) & (self.stand_steps > c.min_stand_steps)
        if start.any():
            self._enter(start, Mode.JUMP)
            self.airborne[start] = False
            self.armed[start] = False
            note(start, "jump_start")

        # JUMP: wait for flight, then for touch-down
        jump = (self.mode == int(Mode.JUMP)) & ~start
        took_off = jump & ~self.airborne & h_ok & (h >= c.airborne_height)
        self.airborne |= took_off
        note(took_off, "takeoff")
        landed = jump & self.airborne & ~took_off & h_ok & (h < c.landing_height)
        if landed.any():
            self._enter(landed, Mode.LANDING)
            self.zone_step[landed] = 0
            self.run_min[landed] = h[landed]
            self.min_step[landed] = t
            note(landed, "touchdown")
        waiting = jump & ~self.airborne
        abort = waiting & ~want_jump
        timeout = waiting & want_jump & (c.takeoff_timeout_steps > 0) & (self.steps_in_mode >= c.takeoff_timeout_steps)
        note(abort, "abort", "jump request withdrawn before take-off")
        note(timeout, "no_takeoff", f"h_est stayed below {c.airborne_height} m")
        self._enter(abort | timeout, Mode.STAND)
        self.stand_steps[abort | timeout] = 0

        # LANDING: the switch zone
        landing = (self.mode == int(Mode.LANDING)) & ~landed
        self.zone_step = np.where(landing, self.zone_step + 1, self.zone_step)
        lower = landing & h_ok & (h < self.run_min)
        self.run_min = np.where(lower, h, self.run_min)
        self.min_step = np.where(lower, t, self.min_step)
        inflect = landing & ~lower & h_ok & (h > self.run_min + c.inflection_tolerance)
        zone_end = landing & ~inflect & (self.zone_step >= c.switch_zone_steps - 1)
        switched = inflect | zone_end
        note(inflect, "switch", "first inflection of h_est in the switch zone")
        note(zone_end, "switch", "end of the switch zone")
        for i in np.flatnonzero(switched):
            self.switch_steps[i].append(t)
            self.min_steps[i].append(int(self.min_step[i]) if inflect[i] else t)
        self._enter(switched, Mode.STAND)
        self.stand_steps[switched] = 0

        # which net, with which command
        on_ground = self.mode == int(Mode.STAND)
        trot = on_ground & self.have_trot & ~(h_ok & (h >= c.gait_switch_height)) & (~want_jump | c.trot_between_jumps)
        settling = (self.net == int(Net.JUMP)) & (self.stand_steps < c.handover_settle_steps) & ~want_jump
        trot &= ~settling  # a request just ended: the jump policy settles its last landing first
        net = np.where(trot, int(Net.TROT), int(Net.JUMP))
        changed = net != self.net
        for i in np.flatnonzero(changed):
            events.append(SwitchEvent(t, int(i), "net", f"{NET_NAMES[Net(self.net[i])]} -> {NET_NAMES[Net(net[i])]}",
                                      float(h[i])))
        self.net = net
        cmd = req.copy()
        cmd[on_ground & want_jump, 3] = c.stand_height
        self.t += 1
        return SwitchOutput(self.mode.copy(), net.copy(), cmd, switched, events)


# -- loops against the env -----------------------------------------------------------------------------------
@dataclass
class Decision:
    """One control step's outputs (before ``env.step``)."""

    actions: torch.Tensor
    """(N, 12) actions to apply."""
    estimates: np.ndarray
    """(N, 10) estimator output for the current state (of the jump policy; NaN without an estimator)."""
    command: np.ndarray
    """(N, 4) command the running policy saw."""
    mode: np.ndarray | None = None
    """(N,) :class:`Mode`, None for the direct loop."""
    net: np.ndarray | None = None
    """(N,) :class:`Net`, None for the direct loop."""
    switched: np.ndarray | None = None
    events: list[SwitchEvent] = field(default_factory=list)


def _obs_np(env: Any) -> tuple[np.ndarray, np.ndarray]:
    obs = env.get_observations()
    return obs["policy"].detach().cpu().numpy(), obs["history"].detach().cpu().numpy()


def _set_command(env: Any, cmd: np.ndarray) -> None:
    current = env.commands.command.detach().cpu().numpy()
    if not np.allclose(current, cmd, atol=1e-6):
        env.set_commands(torch.as_tensor(cmd, dtype=torch.float32, device=env.device))


class DirectLoop:
    """One policy with the user's command (no state machine)."""

    def __init__(self, env: Any, policy: Any):
        self.env = env
        self.policy = policy

    def reset(self, env_ids: Any = None) -> None:
        """Nothing to forget (stateless)."""

    def act(self, user_cmd: np.ndarray) -> Decision:
        """Give the policy the user's command and return its actions for the current observations."""
        cmd = np.asarray(user_cmd, np.float64).reshape(self.env.num_envs, 4)
        _set_command(self.env, cmd)
        pol, hist = _obs_np(self.env)
        a, e = self.policy(pol, hist)
        return Decision(torch.as_tensor(a, dtype=torch.float32, device=self.env.device), np.asarray(e), cmd)


class ControlLoop:
    """Jump policy + optional trot policy + :class:`SwitchStateMachine` over an ``OmniJumpEnv``.

    Per step: the jump policy's estimator gives h_est for the current observations; the state machine picks the
    policy and its command; if the command changes the env's observations are rebuilt (``env.set_commands``) and the
    chosen policy runs on them. Without a trot policy the jump policy also stands (with the stand command).
    """

    def __init__(self, env: Any, jump_policy: Any, trot_policy: Any | None = None, cfg: SwitchCfg | None = None):
        self.env = env
        self.jump_policy = jump_policy
        self.trot_policy = trot_policy
        cfg = cfg or SwitchCfg()
        cc = getattr(getattr(env, "cfg", None), "commands", None)
        if cc is not None:  # the env's jump/stand split is the one the policies were trained with
            cfg = dataclasses.replace(cfg, jump_min_height=cc.jump_min_height, stand_height=cc.stand_height)
        self.machine = SwitchStateMachine(env.num_envs, cfg, have_trot=trot_policy is not None)

    @property
    def cfg(self) -> SwitchCfg:
        return self.machine.cfg

    def reset(self, env_ids: Any = None) -> None:
        """Restarted episodes start standing."""
        ids = None if env_ids is None else np.asarray(torch.as_tensor(env_ids).cpu().numpy(), np.int64).reshape(-1)
        self.machine.reset(ids)

    def act(self, user_cmd: np.ndarray) -> Decision:
        """Decide the policy and command for this step and return the actions."""
        n = self.env.num_envs
        req = np.asarray(user_cmd, np.float64).reshape(n, 4)
        pol, hist = _obs_np(self.env)
        a_jump, est = self.jump_policy(pol, hist)
        out = self.machine.update(np.asarray(est)[:, 0], req)
        current = self.env.commands.command.detach().cpu().numpy()
        if not np.allclose(current, out.command, atol=1e-6):  # the policies must see the command they act on
            _set_command(self.env, out.command)
            pol, hist = _obs_np(self.env)
            a_jump, est = self.jump_policy(pol, hist)
        actions = np.asarray(a_jump, np.float32)
        trot = out.net == int(Net.TROT)
        if trot.any() and self.trot_policy is not None:
            a_trot, _ = self.trot_policy(pol, hist)
            actions = np.where(trot[:, None], np.asarray(a_trot, np.float32), actions)
        return Decision(
            torch.as_tensor(actions, dtype=torch.float32, device=self.env.device),
            np.asarray(est),
            out.command,
            out.mode,
            out.net,
            out.switched,
            out.events,
        )
