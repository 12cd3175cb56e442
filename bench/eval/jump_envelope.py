"""The physical jump envelope: highest apex, longest forward / sideways jump and largest turn per jump reachable by
open-loop joint-target profiles, under a chosen motor model.

    python bench/eval/jump_envelope.py --mode vertical|forward|lateral|yaw|all [--motor unitree dcmotor ideal]
                                  [--num-envs 1024] [--rounds 6] [--robot go2] [--json]

Several modes and motors in one call print one table (a row per mode, a column per motor), each search on its own.

Runs in the package's own env (kp 40 / kd 1.2, targets clipped to the joint limits, the motor model's torque
limits), without randomisation. A profile is: stand 0.5 s, ramp to a crouch pose over T_c steps, hold a push pose
for T_p steps, tuck to the aerial IK pose, then hold the landing pose (q^) from the apex on. Crouch and push poses
have separate front/rear (thigh, calf) values. Three more parameters shape the push for the directional modes:
``lean`` (added to every thigh in the push: legs swing back, the body goes forward), ``side`` (added to every hip:
all feet swing the same way, the body is pushed the other) and ``twist`` (front hips +, rear hips -: a yaw moment); the
vertical mode keeps them at 0. The cross-entropy method searches the parameters; every env is one candidate.

A candidate counts only if it lands without terminating and stays up for 1 s after touch-down, and its flight
keeps |pitch| and |roll| below ``--max-tilt``: tumbling launches are not jumps a policy could use. The score
is the apex (vertical), the forward or sideways distance between take-off and touch-down, or the heading change
over the flight (yaw). The best candidate is replayed to report its peak joint speeds and torques and the share of
its jump steps each joint spends on the motor's torque-speed limit.
"""

from __future__ import annotations

import argparse
import json
import time

import torch
from omninet_robots import MOTORS

from omninet_gym import make_cfg, make_env
from omninet_gym.env import single_threaded

# search box: front thigh, front calf, rear thigh, rear calf (crouch), the same (push), crouch steps, push steps,
# then lean, side, twist (push shaping; zero-width in the modes that do not use them)
LOW = torch.tensor([0.6, -2.40, 0.8, -2.40, -0.6, -2.0, -0.4, -2.0, 4.0, 2.0, 0.0, 0.0, 0.0])
HIGH = torch.tensor([1.5, -1.40, 1.7, -1.40, 1.0, -0.84, 1.2, -0.84, 30.0, 14.0, 0.0, 0.0, 0.0])
SHAPING = {"vertical": (), "forward": (10,), "lateral": (11,), "yaw": (12,)}
"""Push-shaping parameters each mode searches (lean, side, twist)."""
SHAPING_BOX = {10: (-0.8, 0.4), 11: (-1.0, 1.0), 12: (0.0, 1.0)}
"""Their ranges [rad]: lean (negative: legs back), side (every hip), twist (front hips +, rear hips -)."""
SETTLE = 25
MODES = ("vertical", "forward", "lateral", "yaw")


def search_box(mode: str) -> tuple[torch.Tensor, torch.Tensor]:
    lo, hi = LOW.clone(), HIGH.clone()
    for i in SHAPING[mode]:
        lo[i], hi[i] = SHAPING_BOX[i]
    return lo, hi


def profile_targets(env, p: torch.Tensor, t: int, airborne: torch.Tensor, descending: torch.Tensor) -> torch.Tensor:
    """Joint targets (N, 12) of each candidate at step ``t``."""
    q0 = env.default_joint_pos
    n = p.shape[0]
    crouch = q0.expand(n, 12).clone()
    push = q0.expand(n, 12).clone()
    for legs, (ti, ci) in (((0, 1), (0, 1)), ((2, 3), (2, 3))):  # front legs use params 0-1, rear legs 2-3
        for leg in legs:
            crouch[:, 3 * leg + 1], crouch[:, 3 * leg + 2] = p[:, ti], p[:, ci]
            push[:, 3 * leg + 1], push[:, 3 * leg + 2] = p[:, 4 + ti], p[:, 4 + ci]
    for leg in range(4):
        push[:, 3 * leg + 1] += p[:, 10]  # lean
        push[:, 3 * leg] += p[:, 11]  # side: every foot towards +y (outward left, inward right)
        push[:, 3 * leg] += (1.0 if leg < 2 else -1.0) * p[:, 12]  # twist
    tc, tp = p[:, 8].round(), p[:, 9].round()
    k = torch.full((n,), float(t - SETTLE))
    frac = (k / tc).clamp(0, 1)[:, None]
    target = q0 + (crouch - q0) * frac
    pushing = (k >= tc) & (k < tc + tp)
    target = torch.where(pushing[:, None], push, target)
    after = k >= tc + tp
    tuck = env.pose_targets["aerial"].expand(n, 12)
    land = env.pose_targets["landing"].expand(n, 12)
    target = torch.where((after & airborne & ~descending)[:, None], tuck, target)
    target = torch.where((after & ~(airborne & ~descending))[:, None], land, target)
    return torch.where((k < 0)[:, None], q0.expand(n, 12), target)


@single_threaded
def _yaw(q: torch.Tensor) -> torch.Tensor:
    w, x, y, z = q.unbind(-1)
    return torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def evaluate(env, p: torch.Tensor, max_tilt: float, steps: int, record: bool = False) -> dict[str, torch.Tensor]:
    """Run one batch of candidates; returns apex, distances, heading change and feasibility per candidate (and,
    with ``record``, per-joint peak speed, peak torque and share of jump steps on the motor limit)."""
    n = p.shape[0]
    env.reset()
    env.set_commands(torch.tensor([0.0, 0.0, 0.0, 0.6]))
    alive = torch.ones(n, dtype=torch.bool)
    apex = torch.zeros(n)
    dist = torch.zeros(n)
    lateral = torch.zeros(n)
    landed_at = torch.full((n,), -1)
    tilt = torch.zeros(n)
    descending = torch.zeros(n, dtype=torch.bool)
    yaw0 = torch.zeros(n)
    turn = torch.zeros(n)
    peak_w, peak_tau = torch.zeros(n, 12), torch.zeros(n, 12)
    limit_steps, jump_steps = torch.zeros(n, 12), torch.zeros(n)
    lim = env.motor_limits
    for t in range(steps):
        targets = profile_targets(env, p, t, env.jump.mid_air, descending)
        action = (targets - env.default_joint_pos) / env.cfg.actions.scale
        _, _, term, trunc, _ = env.step(action)
        alive &= ~(term | trunc)
        j, s = env.jump, env.state
        flying = j.mid_air & (landed_at < 0)
        descending = (descending | (flying & (s.base_lin_vel_w[:, 2] < 0))) & ~(landed_at >= 0)
        tilt = torch.where(flying, torch.maximum(tilt, torch.maximum(s.pitch.abs(), s.roll.abs())), tilt)
        yaw_now = _yaw(s.base_quat)
        yaw0 = torch.where(j.liftoff & (landed_at < 0), yaw_now, yaw0)
        if record:  # from the crouch to 0.2 s after the first touch-down
            window = (t >= SETTLE) & ((landed_at < 0) | (t <= landed_at + 10))
            w, tau = s.joint_vel, s.joint_torque
            peak_w = torch.where(window[:, None], torch.maximum(peak_w, w.abs()), peak_w)
            peak_tau = torch.where(window[:, None], torch.maximum(peak_tau, tau.abs()), peak_tau)
            limit_steps += (window[:, None] & lim.at_limit(w, tau)).float()
            jump_steps += window.float()
        first = j.touchdown & (landed_at < 0) & alive & (t > SETTLE)
        turn = torch.where(first, torch.remainder(yaw_now - yaw0 + torch.pi, 2 * torch.pi) - torch.pi, turn)
        apex = torch.where(first, j.apex, apex)
        dist = torch.where(first, j.jump_displacement[:, 0], dist)
        lateral = torch.where(first, j.jump_displacement[:, 1], lateral)
        landed_at = torch.where(first, torch.full_like(landed_at, t), landed_at)
    stayed = alive & (landed_at >= 0) & (landed_at < steps - 50)
    feasible = stayed & (tilt < max_tilt)
    out = {"apex": apex, "distance": dist, "lateral": lateral, "turn": turn, "tilt": tilt, "feasible": feasible}
    if record:
        out.update(peak_speed=peak_w, peak_torque=peak_tau, limit_share=limit_steps / jump_steps.clamp_min(1)[:, None])
    return out


def score_of(mode: str, out: dict[str, torch.Tensor]) -> torch.Tensor:
    return {"vertical": out["apex"], "forward": out["distance"], "lateral": out["lateral"].abs(),
            "yaw": out["turn"]}[mode]


def _per_type(x: torch.Tensor) -> dict[str, float]:
    """Max over the four legs per joint type."""
    v = x.reshape(4, 3).amax(dim=0)
    return {"hip": round(float(v[0]), 3), "thigh": round(float(v[1]), 3), "calf": round(float(v[2]), 3)}


def search(robot: str, mode: str, num_envs: int, rounds: int, elite_frac: float, max_tilt: float, seed: int,
           motor: str | None = None) -> dict:
    cfg = make_cfg("jump", robot, play=True)
    cfg.motor = motor
    env = make_env("jump", robot, num_envs=num_envs, cfg=cfg, seed=seed)
    g = torch.Generator().manual_seed(seed)
    LOW, HIGH = search_box(mode)  # the module box, widened for this mode
    mean = (LOW + HIGH) / 2
    std = (HIGH - LOW) / 3
    best: dict = {"score": -1e9}
    history = []
    t0 = time.time()
    steps = SETTLE + 30 + 14 + 60 + 60
    for r in range(rounds):
        p = mean + std * torch.randn(num_envs, len(LOW), generator=g)
        p = torch.maximum(torch.minimum(p, HIGH), LOW)
        if r == 0:  # a uniform first round covers the box
            p = LOW + (HIGH - LOW) * torch.rand(num_envs, len(LOW), generator=g)
        out = evaluate(env, p, max_tilt, steps)
        score = score_of(mode, out)
        score = torch.where(out["feasible"], score, torch.full_like(score, -1e9))
        order = score.argsort(descending=True)
        n_elite = max(4, int(elite_frac * num_envs))
        elite = order[:n_elite]
        elite = elite[score[elite] > -1e8]
        if len(elite) >= 4:
            mean = p[elite].mean(0)
            std = p[elite].std(0).clamp_min(0.02 * (HIGH - LOW))
        i = int(order[0])
        if score[i] > best["score"]:
            best = {
                "score": float(score[i]),
                "apex": float(out["apex"][i]),
                "distance": float(out["distance"][i]),
                "lateral": float(out["lateral"][i]),
                "turn_deg": float(torch.rad2deg(out["turn"][i])),
                "tilt": float(out["tilt"][i]),
                "params": [round(float(v), 4) for v in p[i]],
            }
        history.append(
            {
                "round": r,
                "feasible": int(out["feasible"].sum()),
                "best": float(score[i]),
                "elite_mean": float(score[elite].mean()) if len(elite) else None,
                "max_apex_any": float(out["apex"].max()),
            }
        )
        print(f"round {r}: feasible {history[-1]['feasible']}/{num_envs}, best {history[-1]['best']:.3f}, "
              f"max apex incl. infeasible {history[-1]['max_apex_any']:.3f}  ({time.time() - t0:.0f} s)", flush=True)
    if "params" in best:  # replay the best candidate for its joint speeds, torques and time on the motor limit
        rec = evaluate(env, torch.tensor(best["params"]).expand(num_envs, -1).clone(), max_tilt, steps, record=True)
        best["peak_joint_speed"] = _per_type(rec["peak_speed"][0])
        best["peak_torque"] = _per_type(rec["peak_torque"][0])
        best["share_on_limit"] = _per_type(rec["limit_share"][0])
    env.close()
    return {
        "robot": robot,
        "motor": env.motor,
        "mode": mode,
        "num_envs": num_envs,
        "rounds": rounds,
        "max_tilt": max_tilt,
        "best": best,
        "history": history,
        "param_names": ["crouch_thigh_f", "crouch_calf_f", "crouch_thigh_r", "crouch_calf_r", "push_thigh_f",
                        "push_calf_f", "push_thigh_r", "push_calf_r", "crouch_steps", "push_steps", "lean", "side",
                        "twist"],
        "wall_s": time.time() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mode", nargs="+", choices=(*MODES, "all"), default=["vertical"])
    ap.add_argument("--motor", nargs="+", choices=MOTORS, default=None, help="motor models (default: the robot's)")
    ap.add_argument("--robot", default="go2")
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--elite-frac", type=float, default=0.05)
    ap.add_argument("--max-tilt", type=float, default=0.5, help="max |pitch|, |roll| in flight [rad]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    modes = MODES if "all" in a.mode else tuple(a.mode)
    motors = a.motor or [None]
    runs = {(mode, m): search(a.robot, mode, a.num_envs, a.rounds, a.elite_frac, a.max_tilt, a.seed, m)
            for mode in modes for m in motors}
    for r in runs.values():
        print(json.dumps(r) if a.json else _summary(r))
    if len(runs) > 1:
        names = [runs[(modes[0], m)]["motor"] for m in motors]
        print("\n| mode | " + " | ".join(names) + " |\n|---|" + "---|" * len(motors))
        for mode in modes:
            cells = [_headline(runs[(mode, m)]) for m in motors]
            print(f"| {mode} | " + " | ".join(cells) + " |")


def _headline(r: dict) -> str:
    """The mode's score in its unit: apex [m], forward or lateral distance [m], turn [deg]."""
    b = r["best"]
    if "params" not in b:
        return "no feasible jump"
    return {"vertical": f"{b['apex']:.3f} m apex", "forward": f"{b['distance']:.3f} m",
            "lateral": f"{abs(b['lateral']):.3f} m", "yaw": f"{abs(b['turn_deg']):.0f} deg"}[r["mode"]]


def _summary(r: dict) -> str:
    b = r["best"]
    return (f"{r['robot']} {r['motor']} {r['mode']}: apex {b.get('apex', 0):.3f} m, forward "
            f"{b.get('distance', 0):.3f} m, lateral {b.get('lateral', 0):.3f} m, turn {b.get('turn_deg', 0):.0f} deg, "
            f"flight tilt {b.get('tilt', 0):.2f} rad; peak speed {b.get('peak_joint_speed')} rad/s, peak torque "
            f"{b.get('peak_torque')} N m, share of jump steps on the motor limit {b.get('share_on_limit')}; "
            f"params {b.get('params')}  ({r['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
