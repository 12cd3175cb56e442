"""Jump bookkeeping: phases on a scripted hop, the +-0.04 m success rule, per-flight statistics."""

from __future__ import annotations

import pytest
import torch

from omninet_gym import Phase, make_cfg, make_env
from omninet_gym.config import JumpCfg
from omninet_gym.mdp.jump import FROM_STAND_S, MIN_RISE, NO_TUCK, JumpTracker, touchdown_log


def scripted_hop(env, steps: int = 110) -> list[dict]:
    """Stand, crouch slowly, extend for 0.14 s, hold the default pose: one clean vertical hop (apex ~0.52 m)."""
    q0 = env.default_joint_pos
    crouch = q0.clone()
    crouch[[1, 4]], crouch[[7, 10]], crouch[2::3] = 1.15, 1.35, -2.0
    ext = q0.clone()
    ext[[1, 4]], ext[[7, 10]], ext[2::3] = 0.5, 0.7, -1.1
    log = []
    for t in range(steps):
        if t < 25:
            target = q0
        elif t < 45:
            target = q0 + (crouch - q0) * (t - 24) / 20
        elif t < 52:
            target = ext
        else:
            target = q0
        action = ((target - q0) / env.cfg.actions.scale).expand(env.num_envs, 12)
        _, reward, term, trunc, extras = env.step(action)
        j = env.jump
        log.append(
            {
                "phase": j.phase.clone(),
                "touchdown": j.touchdown.clone(),
                "success": j.success.clone(),
                "apex": j.apex.clone(),
                "height": env.state.base_height.clone(),
                "terminated": term.clone(),
                "air_time": j.air_time.clone(),
                "stance_time": j.stance_time.clone(),
                "success_reward": env.reward_manager.last_terms["successful_jump"].clone(),
                "pose_terms": {
                    k: env.reward_manager.last_terms[k].clone()
                    for k in ("joint_angle_aerial", "joint_angle_prelanding", "joint_angle_landing")
                },
            }
        )
    return log


@pytest.fixture(scope="module")
def hop():
    """Three identical robots hopping under three height commands (commands do not change physics)."""
    env = make_env("jump", "go2", num_envs=3, cfg=make_cfg("jump", "go2", play=True))
    log = scripted_hop(env)
    return env, log


def test_phase_sequence(hop):
    env, log = hop
    phases = [int(r["phase"][0]) for r in log]
    assert not any(bool(r["terminated"][0]) for r in log)
    td = [t for t, r in enumerate(log) if r["touchdown"][0]]
    assert len(td) == 1
    t_td = td[0]
    flight = [t for t, p in enumerate(phases) if p in (Phase.FLIGHT_ASCENDING, Phase.FLIGHT_DESCENDING)]
    assert flight and flight[-1] == t_td - 1 and flight == list(range(flight[0], t_td))
    # order: stance ... take-off ... ascending ... descending ... landing
    first = {p: phases.index(int(p)) for p in Phase}
    assert (
        first[Phase.STANCE]
        < first[Phase.TAKEOFF]
        < first[Phase.FLIGHT_ASCENDING]
        < first[Phase.FLIGHT_DESCENDING]
        < first[Phase.LANDING]
    )
    assert phases[t_td] == Phase.LANDING
    # the ascending -> descending switch happens at the apex (within a step: velocity sign vs sampled height)
    heights = torch.stack([r["height"][0] for r in log])
    peak = int(heights[flight[0] : t_td].argmax()) + flight[0]
    switch = next(t for t in flight if phases[t] == Phase.FLIGHT_DESCENDING)
    assert abs(switch - peak) <= 1
    assert all(phases[t] == Phase.FLIGHT_ASCENDING for t in flight if t < switch)
    assert all(phases[t] == Phase.FLIGHT_DESCENDING for t in flight if t >= switch)
    # the apex at touch-down is the highest base height of the flight; landing lasts 0.2 s = 10 steps
    assert float(log[t_td]["apex"][0]) == pytest.approx(float(heights[flight[0] : t_td].max()), abs=1e-6)
    assert all(phases[t] == Phase.LANDING for t in range(t_td, t_td + 10))
    assert float(log[t_td]["air_time"][0]) == pytest.approx(len(flight) * env.step_dt)
    # the hop starts from the stand it held since the spawn: a jump from a stand, stance measured up to lift-off
    stance = float(log[t_td]["stance_time"][0])
    assert stance >= FROM_STAND_S and stance == pytest.approx(float(log[flight[0]]["stance_time"][0]))
    assert stance <= flight[0] * env.step_dt + 1e-6
    assert float(log[t_td + 1]["apex"][0]) == pytest.approx(env.robot.nominal_height)


def test_success_rule_band():
    """Success exactly when |apex - h_cmd| < 0.04 at touch-down; the success reward pays on that step only."""
    env = make_env("jump", "go2", num_envs=5, cfg=make_cfg("jump", "go2", play=True))
    probe = scripted_hop(make_env("jump", "go2", num_envs=1, cfg=make_cfg("jump", "go2", play=True)))
    t_td = next(t for t, r in enumerate(probe) if r["touchdown"][0])
    apex = float(probe[t_td]["apex"][0])
    offsets = torch.tensor([0.0, 0.035, -0.035, 0.045, -0.045])
    env.set_commands(torch.stack([torch.zeros(5), torch.zeros(5), torch.zeros(5), apex + offsets], dim=1))
    log = scripted_hop(env)
    r = log[t_td]
    assert r["touchdown"].all()
    assert r["success"].tolist() == [True, True, True, False, False]
    assert torch.allclose(r["success_reward"], r["success"].float() * 20.0 * env.step_dt)
    for t, row in enumerate(log):
        if t != t_td:
            assert not row["success"].any() and (row["success_reward"] == 0).all()


def test_stand_command_never_succeeds():
    env = make_env("jump", "go2", num_envs=1, cfg=make_cfg("jump", "go2", play=True))
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.32]))
    log = scripted_hop(env)
    assert any(r["touchdown"][0] for r in log) and not any(r["success"][0] for r in log)
    assert env.jump.num_jumps[0] == 0


def test_tracker_synthetic_contacts():
    """Unit test on hand-made signals: the two-step contact filter, settling and a single touch-down."""
    tr = JumpTracker(JumpCfg(), 1, 0.02, 0.34, torch.device("cpu"))
    on, off = torch.full((1, 4), 50.0), torch.zeros(1, 4)
    seq = [on, on, off, off, off, off, on, on]
    hz = [0.34, 0.34, 0.40, 0.50, 0.55, 0.45, 0.35, 0.34]
    vz = [0.0, 0.0, 1.0, 1.0, 0.1, -1.0, -1.0, 0.0]
    out = []
    for k, (f, h, v) in enumerate(zip(seq, hz, vz)):
        tr.update(
            f,
            torch.tensor([h]),
            torch.tensor([v]),
            torch.tensor([[0.1 * k, 0.0]]),  # the base moves 0.1 m in x per step
            torch.tensor([0.55]),
            torch.tensor([True]),
        )
        out.append((bool(tr.mid_air[0]), bool(tr.touchdown[0]), float(tr.apex[0]), int(tr.phase[0])))
    # the first free step is still "in contact" through the filter
    assert [o[0] for o in out] == [False, False, False, True, True, True, False, False]
    assert [o[1] for o in out] == [False] * 6 + [True, False]
    assert out[6][2] == pytest.approx(0.55) and bool(tr.success[0]) is False  # success only on the touch-down step
    assert out[3][3] == Phase.FLIGHT_ASCENDING and out[5][3] == Phase.FLIGHT_DESCENDING and out[6][3] == Phase.LANDING
    assert tr.num_jumps[0] == 1 and tr.num_success[0] == 1
    # the flight starts on the first mid-air step (k=3) and ends at touch-down (k=6): 0.3 m
    assert float(tr.jump_displacement[0, 0]) == pytest.approx(0.3) and float(tr.takeoff_xy[0, 0]) == pytest.approx(0.3)


def test_tuck_is_the_flight_highest_mean_foot_height():
    """``tuck``: the highest body-frame foot height of the flight's mid-air steps, kept on the touch-down step
    (for the reward), reset after it and at episode start."""
    tr = JumpTracker(JumpCfg(), 1, 0.02, 0.34, torch.device("cpu"))
    on, off = torch.full((1, 4), 50.0), torch.zeros(1, 4)
    seq = [on, on, off, off, off, on, on]
    feet = [-0.20, -0.38, -0.36, -0.22, -0.30, -0.10, -0.38]  # -0.20 before the flight and -0.10 at touch-down
    tucks = []
    for f, z in zip(seq, feet):
        tr.update(f, torch.tensor([0.4]), torch.tensor([0.0]), torch.zeros(1, 2), torch.tensor([0.55]),
                  torch.tensor([True]), feet_z_body=torch.tensor([z]))
        tucks.append(float(tr.tuck[0]))
    assert tucks[:3] == [NO_TUCK] * 3  # the first free step is still in contact through the filter
    assert tucks[3:6] == pytest.approx([-0.22, -0.22, -0.22]) and tucks[6] == NO_TUCK
    tr.tuck[:] = 0.0
    tr.reset(torch.tensor([0]))
    assert float(tr.tuck[0]) == NO_TUCK


def _feed(tr: JumpTracker, seq: list[tuple[torch.Tensor, float]]) -> list[tuple[float, bool]]:
    """Feed (foot forces, base height) steps under a jump command; per step (stance_time, jumped)."""
    out = []
    for f, z in seq:
        tr.update(f, torch.tensor([z]), torch.tensor([0.0]), torch.zeros(1, 2), torch.tensor([0.55]),
                  torch.tensor([True]))
        out.append((float(tr.stance_time[0]), bool(tr.jumped[0])))
    return out


def test_stance_time_is_the_time_since_the_last_jump_landed():
    """``stance_time``: the time from the last jump's touch-down (or the episode's start) to a flight's lift-off,
    kept through the flight and the next stance; a two-step stance between hops is short, a stand's long; 0 again
    after a reset."""
    tr = JumpTracker(JumpCfg(), 1, 0.02, 0.34, torch.device("cpu"))
    on, off = torch.full((1, 4), 50.0), torch.zeros(1, 4)
    flight = [(off, z) for z in (0.36, 0.45, 0.50, 0.45, 0.40)]
    seq = [(on, 0.34)] * 30 + flight + [(on, 0.34)] * 2 + flight + [(on, 0.34)]
    steps = _feed(tr, seq)
    stance = [s for s, _ in steps]
    # the first lift-off is at step 31 (the filter keeps step 30 in contact): 31 steps since the start
    assert stance[30] == 0.0 and stance[31] == pytest.approx(31 * 0.02)
    assert stance[36] == pytest.approx(31 * 0.02)  # kept through the flight and the short stance after it
    assert steps[35][1]  # the touch-down of a flight that rose: a jump
    assert stance[38] == pytest.approx(2 * 0.02)  # the hop's stance: 2 steps after the touch-down step
    tr.reset(torch.tensor([0]))
    assert float(tr.stance_time[0]) == 0.0 and float(tr.since_landing[0]) == 0.0


def test_a_shuffle_is_not_a_jump_and_keeps_the_stance():
    """Feet leaving the ground together while the base does not rise ``MIN_RISE``: not ``jumped`` nor counted in
    ``num_jumps``, and the jump after it still counts its stance from the episode's start (a jump from a stand)."""
    tr = JumpTracker(JumpCfg(), 1, 0.02, 0.34, torch.device("cpu"))
    on, off = torch.full((1, 4), 50.0), torch.zeros(1, 4)
    flight = [(off, z) for z in (0.36, 0.45, 0.50, 0.45, 0.40)]
    seq = [(on, 0.34)] * 20 + [(off, 0.345)] * 3 + [(on, 0.34)] * 10 + flight + [(on, 0.34)]
    steps = _feed(tr, seq)
    shuffle_td, jump_td = 23, len(seq) - 1
    assert not steps[shuffle_td][1] and steps[jump_td][1]
    assert steps[jump_td][0] == pytest.approx(34 * 0.02)  # 21 + 3 + 10 steps before the jump's lift-off
    assert steps[jump_td][0] >= FROM_STAND_S
    assert tr.num_jumps[0] == 1  # two touch-downs on a jump command, one jump
    assert 0.345 - 0.34 < MIN_RISE < 0.50 - 0.34


def test_touchdown_log_reports_jumps_from_a_stand_apart():
    tr = JumpTracker(JumpCfg(), 3, 0.02, 0.34, torch.device("cpu"))
    tr.touchdown = torch.tensor([True, True, False])
    tr.apex = torch.tensor([0.50, 0.60, 0.70])
    tr.jumped = torch.tensor([True, True, False])
    tr.stance_time = torch.tensor([0.9, 0.1, 0.9])  # a standing start, a hop, one still in the air
    log = touchdown_log(tr, torch.tensor([0.55, 0.55, 0.55]), torch.tensor([True, True, True]))
    assert log["Jump/apex_error"] == pytest.approx(0.05)
    assert log["Jump/from_stand_apex_error"] == pytest.approx(0.05)
    tr.stance_time = torch.tensor([0.1, 0.1, 0.9])
    assert "Jump/from_stand_apex_error" not in touchdown_log(tr, torch.full((3,), 0.55), torch.ones(3, dtype=torch.bool))
    tr.stance_time = torch.tensor([0.9, 0.9, 0.9])
    tr.jumped = torch.tensor([False, True, False])  # a shuffle after the stand, then a jump from a stand
    tr.apex = torch.tensor([0.36, 0.60, 0.70])
    log = touchdown_log(tr, torch.full((3,), 0.55), torch.ones(3, dtype=torch.bool))
    assert log["Jump/from_stand_apex_error"] == pytest.approx(0.05)  # the jump's |0.60 - 0.55|, not the shuffle's
    assert log["Jump/apex"] == pytest.approx(0.60)  # the shuffle is no jump: not in the means either
    tr.jumped = torch.tensor([False, False, False])
    assert touchdown_log(tr, torch.full((3,), 0.55), torch.ones(3, dtype=torch.bool)) == {}  # shuffles only
    tr.touchdown = torch.tensor([False, False, False])
    assert touchdown_log(tr, torch.full((3,), 0.55), torch.ones(3, dtype=torch.bool)) == {}  # none landed


def test_pose_terms_switch_with_phase(hop):
    """On the scripted hop each IK pose term is non-zero exactly in its own phase."""
    _, log = hop
    own = {
        "joint_angle_aerial": {Phase.FLIGHT_ASCENDING},
        "joint_angle_prelanding": {Phase.FLIGHT_DESCENDING},
        "joint_angle_landing": {Phase.STANCE, Phase.TAKEOFF, Phase.LANDING},
    }
    for name, phases in own.items():
        active = [bool(r["pose_terms"][name][0] != 0) for r in log]
        inside = [int(r["phase"][0]) in phases for r in log]
        assert any(active), name
        assert all(a <= i for a, i in zip(active, inside)), name  # never outside its phase
        assert sum(a for a, i in zip(active, inside) if i) >= sum(inside) - 1, name  # on (almost) throughout it
        assert all(float(r["pose_terms"][name][0]) <= 0 for r in log)  # penalties


def test_feet_air_time_is_reported_on_the_first_contact_step():
    """One foot lifts for 3 raw steps (2 filtered airborne steps): its first contact reports 3 x dt (the same
    accumulation as the env had before the tracker owned it)."""
    tr = JumpTracker(JumpCfg(), 1, 0.02, 0.34, torch.device("cpu"))
    down, h = torch.full((1, 4), 50.0), torch.full((1,), 0.34)
    lifted = down.clone()
    lifted[0, 1] = 0.0
    args = (torch.zeros(1), torch.zeros(1, 2), torch.full((1,), 0.32), torch.zeros(1, dtype=torch.bool))
    seen = []
    for f in (down, lifted, lifted, lifted, down, down):
        tr.update(f, h, *args)
        seen.append(float(tr.feet_air_time_at_contact[0, 1]))
    assert seen[:4] == [0.0, 0.0, 0.0, 0.0] and seen[4] == pytest.approx(3 * 0.02) and seen[5] == 0.0
    tr.reset(torch.tensor([0]))
    assert float(tr.feet_air_time.abs().max()) == 0.0


def test_wait_time_counts_a_jump_command_without_a_jump():
    """``wait_time``: 0 on a stand command, counting from the switch to a jump command, through a shuffle of the
    feet, back to 0 on a jump's touch-down."""
    tr = JumpTracker(JumpCfg(), 1, 0.02, 0.34, torch.device("cpu"))
    on, off = torch.full((1, 4), 50.0), torch.zeros(1, 4)
    flight = [(off, z) for z in (0.36, 0.45, 0.50, 0.45, 0.40)]

    def feed(seq, jump_cmd):
        out = []
        for f, z in seq:
            tr.update(f, torch.tensor([z]), torch.tensor([0.0]), torch.zeros(1, 2), torch.tensor([0.55]),
                      torch.tensor([jump_cmd]))
            out.append(float(tr.wait_time[0]))
        return out

    assert feed([(on, 0.34)] * 10, False) == [0.0] * 10  # a stand command
    waits = feed([(on, 0.34)] * 10 + [(off, 0.345)] * 3 + [(on, 0.34)] * 5 + flight + [(on, 0.34)] * 2, True)
    assert waits[9] == pytest.approx(10 * 0.02) and waits[17] == pytest.approx(18 * 0.02)  # the shuffle: no reset
    assert waits[-2] == 0.0 and waits[-1] == pytest.approx(0.02)  # the jump's touch-down, one step after it
    tr.reset(torch.tensor([0]))
    assert float(tr.wait_time[0]) == 0.0
