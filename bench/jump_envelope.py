"""The physical jump envelope: highest apex / longest forward jump reachable by open-loop joint-target profiles.

    python bench/jump_envelope.py --mode vertical|forward [--num-envs 1024] [--rounds 6] [--robot go2] [--json]

Runs in the package's own env and actuator model (kp 40 / kd 1.2 position actuators, targets clipped to the
joint limits, torque limits), without randomisation. A profile is: stand 0.5 s, ramp to a crouch pose over
T_c steps, hold a push pose for T_p steps, tuck to the aerial IK pose, then hold the landing pose (q^) from
the apex on. Crouch and push poses have separate front/rear (thigh, calf) values; hips stay at q^.
The cross-entropy method searches the 10 parameters; every env of the batch is one candidate.

A candidate counts only if it lands without terminating and stays up for 1 s after touch-down, and its flight
keeps |pitch| and |roll| below ``--max-tilt``: tumbling launches are not jumps a policy could use. The score
is the apex (vertical) or the forward distance between take-off and touch-down (forward).
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from omninet_gym import make_cfg, make_env
from omninet_gym.env import single_threaded

# search box: front thigh, front calf, rear thigh, rear calf (crouch), the same (push), crouch steps, push steps
LOW = torch.tensor([0.6, -2.40, 0.8, -2.40, -0.6, -2.0, -0.4, -2.0, 4.0, 2.0])
HIGH = torch.tensor([1.5, -1.40, 1.7, -1.40, 1.0, -0.84, 1.2, -0.84, 30.0, 14.0])
SETTLE = 25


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
def evaluate(env, p: torch.Tensor, max_tilt: float, steps: int) -> dict[str, torch.Tensor]:
    """Run one batch of candidates; returns apex, forward distance and feasibility per candidate."""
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
    for t in range(steps):
        targets = profile_targets(env, p, t, env.jump.mid_air, descending)
        action = (targets - env.default_joint_pos) / env.cfg.actions.scale
        _, _, term, trunc, _ = env.step(action)
        alive &= ~(term | trunc)
        j, s = env.jump, env.state
        flying = j.mid_air & (landed_at < 0)
        descending = (descending | (flying & (s.base_lin_vel_w[:, 2] < 0))) & ~(landed_at >= 0)
        tilt = torch.where(flying, torch.maximum(tilt, torch.maximum(s.pitch.abs(), s.roll.abs())), tilt)
        first = j.touchdown & (landed_at < 0) & alive & (t > SETTLE)
        apex = torch.where(first, j.apex, apex)
        dist = torch.where(first, j.jump_displacement[:, 0], dist)
        lateral = torch.where(first, j.jump_displacement[:, 1], lateral)
        landed_at = torch.where(first, torch.full_like(landed_at, t), landed_at)
    stayed = alive & (landed_at >= 0) & (landed_at < steps - 50)
    feasible = stayed & (tilt < max_tilt)
    return {"apex": apex, "distance": dist, "lateral": lateral, "tilt": tilt, "feasible": feasible}


def search(robot: str, mode: str, num_envs: int, rounds: int, elite_frac: float, max_tilt: float, seed: int) -> dict:
    cfg = make_cfg("jump", robot, play=True)
    env = make_env("jump", robot, num_envs=num_envs, cfg=cfg, seed=seed)
    g = torch.Generator().manual_seed(seed)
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
        score = out["apex"] if mode == "vertical" else out["distance"]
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
    env.close()
    return {
        "robot": robot,
        "mode": mode,
        "num_envs": num_envs,
        "rounds": rounds,
        "max_tilt": max_tilt,
        "best": best,
        "history": history,
        "param_names": ["crouch_thigh_f", "crouch_calf_f", "crouch_thigh_r", "crouch_calf_r", "push_thigh_f",
                        "push_calf_f", "push_thigh_r", "push_calf_r", "crouch_steps", "push_steps"],
        "wall_s": time.time() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mode", choices=["vertical", "forward"], default="vertical")
    ap.add_argument("--robot", default="go2")
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--elite-frac", type=float, default=0.05)
    ap.add_argument("--max-tilt", type=float, default=0.5, help="max |pitch|, |roll| in flight [rad]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    r = search(a.robot, a.mode, a.num_envs, a.rounds, a.elite_frac, a.max_tilt, a.seed)
    if a.json:
        print(json.dumps(r))
    else:
        b = r["best"]
        print(f"{a.robot} {a.mode}: apex {b['apex']:.3f} m, forward {b['distance']:.3f} m, lateral {b['lateral']:.3f} m, "
              f"flight tilt {b['tilt']:.2f} rad, params {b['params']}  ({r['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
