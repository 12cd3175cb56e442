"""The switching state machine on scripted h_est traces, and the trot <-> jump loop in the MuJoCo env."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import torch

from omninet_rl.deploy.controller import ControlLoop, Mode, Net, SwitchCfg, SwitchStateMachine
from tests.omninet_rl.play_helpers import HopAgent, write_random_onnx

JUMP_CMD = np.array([[0.0, 0.0, 0.0, 0.62]])
STAND_CMD = np.array([[0.0, 0.0, 0.0, 0.32]])


def flight(h0: float = 0.38, apex: float = 0.62, end: float = 0.36, dt: float = 0.02) -> list[float]:
    """Ballistic base height from ``h0`` up to ``apex`` and down to below ``end``."""
    v = np.sqrt(2 * 9.81 * (apex - h0))
    out, h = [], h0
    while True:
        v -= 9.81 * dt
        h += v * dt
        out.append(h)
        if v < 0 and h < end:
            return out


def clean_jump() -> tuple[list[float], int]:
    """Stand, crouch, push, flight, landing compression with its minimum (index returned), recovery."""
    pre = [0.32] * 10 + list(np.linspace(0.32, 0.27, 6)) + list(np.linspace(0.28, 0.38, 5))
    land = [0.33, 0.305, 0.29, 0.28, 0.274, 0.271, 0.27]
    recover = [0.285, 0.30, 0.31, 0.32] + [0.32] * 20
    trace = pre + flight() + land + recover
    return trace, len(pre) + len(flight()) + len(land) - 1


def run(trace: list[float], cmd: np.ndarray = JUMP_CMD, cfg: SwitchCfg | None = None, have_trot: bool = True):
    sm = SwitchStateMachine(1, cfg, have_trot=have_trot)
    outs = [sm.update(np.array([h]), cmd) for h in trace]
    return sm, outs


def touchdown_step(outs) -> int:
    return next(e.step for o in outs for e in o.events if e.kind == "touchdown")


def test_clean_jump_switches_right_after_the_landing_minimum():
    trace, i_min = clean_jump()
    sm, outs = run(trace, cfg=SwitchCfg(min_stand_steps=100, trot_between_jumps=True, handover_settle_steps=0))
    assert sm.min_steps == [[i_min]]
    assert sm.switch_steps == [[i_min + 1]]  # the first sample 5 mm above the minimum confirms it
    modes = np.array([o.mode[0] for o in outs])
    assert modes[0] == Mode.JUMP  # the request starts a jump at once
    td = touchdown_step(outs)
    assert trace[td] < 0.4 <= trace[td - 1]
    assert (modes[td : i_min + 1] == Mode.LANDING).all()
    assert (modes[i_min + 1 :] == Mode.STAND).all()  # min_stand_steps keeps it standing
    kinds = [e.kind for o in outs for e in o.events]
    assert kinds[:4] == ["jump_start", "net", "takeoff", "touchdown"]
    # policies: jump policy from the request to the switch, then the trot policy (h_est < 0.4)
    nets = np.array([o.net[0] for o in outs])
    assert (nets[: i_min + 1] == Net.JUMP).all() and (nets[i_min + 1 :] == Net.TROT).all()
    # the jump command until the switch, the stand height after it
    heights = np.array([o.command[0, 3] for o in outs])
    assert (heights[: i_min + 1] == 0.62).all() and (heights[i_min + 1 :] == 0.32).all()


def test_double_bounce_switches_at_the_first_inflection_and_the_bounce_loads_the_jump_policy():
    trace, i_min = clean_jump()
    first = trace[: i_min + 1]
    bounce = [0.30, 0.34, 0.39, 0.43, 0.45, 0.44, 0.41, 0.37, 0.33, 0.30, 0.28, 0.30, 0.32] + [0.32] * 10
    sm, outs = run(first + bounce, cfg=SwitchCfg(min_stand_steps=100, trot_between_jumps=True))
    assert sm.switch_steps == [[i_min + 1]]  # exactly one switch, at the first inflection
    nets = np.array([o.net[0] for o in outs])
    modes = np.array([o.mode[0] for o in outs])
    high = np.array(first + bounce) >= 0.4
    after = np.arange(len(nets)) > i_min
    assert (modes[after] == Mode.STAND).all()
    assert (nets[after & high] == Net.JUMP).all()  # in the air again: the jump policy (III-D)
    assert (nets[after & ~high] == Net.TROT).all()


def test_noisy_landing_needs_the_tolerance():
    trace, i_min = clean_jump()
    noise = 0.002 * (-1.0) ** np.arange(len(trace))
    noisy = list(np.array(trace) + noise)
    sm, _ = run(noisy, cfg=SwitchCfg(min_stand_steps=100, trot_between_jumps=True))
    assert len(sm.switch_steps[0]) == 1
    assert i_min <= sm.switch_steps[0][0] <= i_min + 2
    assert abs(sm.min_steps[0][0] - i_min) <= 1
    # without the tolerance the first noise uptick on the way down is taken for the minimum
    naive, _ = run(noisy, cfg=SwitchCfg(min_stand_steps=100, inflection_tolerance=0.0))
    assert naive.switch_steps[0][0] < i_min


def test_switch_at_the_end_of_the_zone_without_an_inflection():
    pre = [0.32] * 3 + list(np.linspace(0.30, 0.38, 4))
    sink = list(np.linspace(0.33, 0.20, 20))  # keeps sinking through the whole zone
    trace = pre + flight() + sink
    sm, outs = run(trace, cfg=SwitchCfg(min_stand_steps=100, switch_zone_steps=10))
    td = touchdown_step(outs)
    assert sm.switch_steps == [[td + 9]]
    assert [e.detail for o in outs for e in o.events if e.kind == "switch"] == ["end of the switch zone"]


def test_continuous_jumps_pause_for_min_stand_steps_and_single_jumps_rearm():
    trace, i_min = clean_jump()
    cfg = SwitchCfg(min_stand_steps=5)
    sm, outs = run(trace + trace, cfg=cfg)
    starts = [e.step for o in outs for e in o.events if e.kind == "jump_start"]
    assert starts[0] == 0 and starts[1] == i_min + 1 + cfg.min_stand_steps + 1
    # continuous=False: a held request gives one jump; releasing it re-arms
    sm, outs = run(trace + trace, cfg=SwitchCfg(min_stand_steps=5, continuous=False))
    assert len(sm.switch_steps[0]) == 1
    n = len(trace)
    sm = SwitchStateMachine(1, SwitchCfg(min_stand_steps=5, continuous=False))
    for k, h in enumerate(trace + [0.32] * 3 + trace):
        sm.update(np.array([h]), STAND_CMD if n <= k < n + 3 else JUMP_CMD)
    assert len(sm.switch_steps[0]) == 2


def test_gait_rule_and_no_trot_policy():
    # standing/trotting: the trot policy below 0.4 m, the jump policy at or above
    sm, outs = run([0.32, 0.35, 0.41, 0.45, 0.39, 0.30], cmd=np.array([[0.5, 0.0, 0.0, 0.32]]))
    assert [o.net[0] for o in outs] == [Net.TROT, Net.TROT, Net.JUMP, Net.JUMP, Net.TROT, Net.TROT]
    assert all(o.mode[0] == Mode.STAND for o in outs)
    assert all(o.command[0, 0] == 0.5 for o in outs)  # the user's velocity goes through
    # without a trot policy the jump policy does everything
    _, outs = run([0.32, 0.35, 0.30], cmd=np.array([[0.5, 0.0, 0.0, 0.32]]), have_trot=False)
    assert all(o.net[0] == Net.JUMP for o in outs)


def test_a_held_jump_request_keeps_the_jump_policy_on_the_ground_unless_asked():
    """Between the continuous jumps of a held request the jump policy stays on (default); with
    ``trot_between_jumps`` every landing goes to the trot policy; without a request the gait rule decides."""
    trace, i_min = clean_jump()
    _, outs = run(trace + trace, cfg=SwitchCfg(min_stand_steps=5))
    ground = [o.net[0] for o in outs if o.mode[0] == Mode.STAND]
    assert ground and all(n == Net.JUMP for n in ground)
    _, outs = run(trace + trace, cfg=SwitchCfg(min_stand_steps=5, trot_between_jumps=True))
    assert any(o.net[0] == Net.TROT for o in outs if o.mode[0] == Mode.STAND)
    _, outs = run([0.32, 0.33], cmd=STAND_CMD)
    assert all(o.net[0] == Net.TROT for o in outs)
    assert SwitchCfg().min_stand_steps == 0  # a held request jumps again right after the switch


def test_no_takeoff_timeout_abort_and_nan_estimates():
    sm, outs = run([0.32] * 12, cfg=SwitchCfg(takeoff_timeout_steps=10, min_stand_steps=25))
    kinds = [e.kind for o in outs for e in o.events]
    assert "no_takeoff" in kinds and outs[-1].mode[0] == Mode.STAND
    sm = SwitchStateMachine(1)
    sm.update(np.array([0.32]), JUMP_CMD)
    out = sm.update(np.array([0.32]), STAND_CMD)
    assert next(e.kind for e in out.events) == "abort" and out.mode[0] == Mode.STAND
    # NaN estimates (agents without an estimator) never switch anything
    sm, outs = run([float("nan")] * 20)
    assert all(o.mode[0] == Mode.JUMP for o in outs) and sm.switch_steps == [[]]


def test_trot_takes_over_only_after_the_settle_window():
    """``handover_settle_steps``: when a jump request ends, the jump policy keeps the robot on the stand command for
    the window, then the trot policy takes over; robots that never jumped trot at once."""
    trace, i_min = clean_jump()
    sm = SwitchStateMachine(1, SwitchCfg(handover_settle_steps=5))
    outs = [sm.update(np.array([h]), JUMP_CMD) for h in trace[: i_min + 2]]  # up to the switch
    assert outs[-1].mode[0] == Mode.STAND and outs[-1].net[0] == Net.JUMP
    nets = [sm.update(np.array([0.32]), STAND_CMD).net[0] for _ in range(6)]
    assert nets == [Net.JUMP] * 4 + [Net.TROT] * 2
    sm = SwitchStateMachine(1, SwitchCfg(handover_settle_steps=5))
    assert sm.update(np.array([0.32]), STAND_CMD).net[0] == Net.TROT
    assert SwitchCfg().handover_settle_steps == 25


def test_batched_robots_are_independent():
    trace, i_min = clean_jump()
    sm = SwitchStateMachine(2, SwitchCfg(min_stand_steps=100))
    for h in trace:
        sm.update(np.array([h, 0.32]), np.array([[0, 0, 0, 0.62], [0, 0, 0, 0.32]]))
    assert sm.switch_steps == [[i_min + 1], []]
    assert sm.mode.tolist() == [Mode.STAND, Mode.STAND]


# -- the loop in the env ---------------------------------------------------------------------------------------
class ZeroTrot:
    """Test double for a trot policy: stand still (zero actions), no estimator."""

    has_estimator = False
    name, info = "zero-trot", {}

    def __call__(self, policy: np.ndarray, history: np.ndarray):
        return np.zeros((policy.shape[0], 12), np.float32), np.full((policy.shape[0], 10), np.nan, np.float32)


@pytest.fixture
def env():
    """One Go2 (play config). The open-loop hop lands on its rear calves now and then, which a trained policy
    must not do but this test double does; so only a trunk contact (a real fall) terminates here."""
    from omninet_gym import make_cfg, make_env

    cfg = make_cfg("jump", "go2", play=True)
    cfg.terminations = dataclasses.replace(cfg.terminations, contact_bodies=("trunk",))
    e = make_env("jump", "go2", num_envs=1, seed=3, cfg=cfg)
    yield e
    e.close()


def test_trot_jump_switching_in_the_env(env):
    """A few hundred steps of trot (stand) -> jump -> stand/trot -> jump with no fall and no termination."""
    loop = ControlLoop(env, HopAgent(oracle=env), ZeroTrot(), SwitchCfg(min_stand_steps=40, trot_between_jumps=True))
    terminated = 0
    nets, modes, heights = [], [], []
    for k in range(300):
        user = STAND_CMD if k < 20 else JUMP_CMD
        d = loop.act(user)
        nets.append(int(d.net[0]))
        modes.append(int(d.mode[0]))
        heights.append(float(env.state.base_height[0]))
        # the command the env's observation carries is the one the state machine chose
        assert env.commands.command[0, 3].item() == pytest.approx(d.command[0, 3])
        _, _, term, trunc, _ = env.step(d.actions)
        terminated += int(term.sum() + trunc.sum())
    assert terminated == 0
    sm = loop.machine
    assert len(sm.switch_steps[0]) >= 1, "no jump -> stand switch happened"
    assert max(heights) > 0.42
    changes = [(a, b) for a, b in itertools.pairwise(nets) if a != b]
    assert (Net.TROT, Net.JUMP) in changes and (Net.JUMP, Net.TROT) in changes
    assert nets[:20] == [Net.TROT] * 20  # standing with the trot policy before the request
    assert Mode.LANDING in modes


def test_control_loop_with_exported_onnx_policies(env, tmp_path):
    """Tiny random ONNX nets (jump and trot) through onnxruntime: shapes and plumbing of the real deploy path."""
    from omninet_rl.deploy.policy import OnnxAgent

    jump = OnnxAgent(write_random_onnx(tmp_path / "jump.onnx", seed=1, height_bias=0.5), {})
    trot = OnnxAgent(write_random_onnx(tmp_path / "trot.onnx", seed=2), {})
    loop = ControlLoop(env, jump, trot)
    for _ in range(30):
        d = loop.act(JUMP_CMD)
        assert d.actions.shape == (1, 12) and d.actions.dtype == torch.float32
        assert d.estimates.shape == (1, 10) and np.isfinite(d.estimates).all()
        env.step(d.actions)
    assert loop.machine.t == 30
