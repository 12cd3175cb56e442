"""What bounds the long jumps: the motors' share of each jump, by how far the base flew, from ``eval.json`` files.

    python bench/eval/jump_limits.py eval/far/eval.json eval/long/eval.json [--min-vx 1.5] [--bins 4]

Every jump on a straight forward command (v_x >= ``--min-vx``, v_y = 0, no yaw rate) is put in one of ``--bins``
equal-count bins by the base's own flight (lift-off to touch-down, in the heading frame at lift-off). Per bin it
prints the flight and the cycle distance, the flight time, the peak base speed, and per joint type (hip, thigh,
calf; the mean over the four legs) the peak joint speed as a share of the motor's no-load speed X2 and the share of
the jump's steps (take-off start to the end of the landing window) on the torque-speed curve. A joint whose peak
speed sits at X2 gives no torque at that speed: a longer push needs a faster joint, not a stronger command.

The curve is read from the robot's compiled model under the motor model of the evaluation (``eval.json``'s
``meta.eval.motor``, the robot's default when null).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import mujoco
import numpy as np
from omninet_robots import ROBOTS
from omninet_robots.spec import JOINT_PARTS, LEGS

from omninet_gym.sim.motors import motor_limits


def straight_jumps(paths: list[Path], min_vx: float) -> tuple[str, str | None, list[dict]]:
    """(robot, motor, jumps) of the straight forward commands at ``v_x >= min_vx`` of every file."""
    robot, motor, out = None, None, []
    for path in paths:
        data = json.loads(path.read_text())
        meta = data.get("meta", {})
        r, m = meta.get("robot", "go2"), (meta.get("eval") or {}).get("motor")
        if robot is not None and (r, m) != (robot, motor):
            raise SystemExit(f"{path}: robot / motor {r} / {m} differ from the first file's {robot} / {motor}")
        robot, motor = r, m
        for c in data["commands"]:
            cmd = c["command"]
            if cmd.get("vx", 0.0) < min_vx or cmd.get("vy", 0.0) != 0.0 or cmd.get("yaw_rate", 0.0) != 0.0:
                continue
            for t in c["trials"]:
                out.extend(j for j in t["jumps"] if math.isfinite(num(j.get("forward_distance"))))
    if robot is None:
        raise SystemExit("no eval.json given")
    return robot, motor, out


def no_load_speeds(robot: str, motor: str | None) -> np.ndarray:
    """(3,) no-load speed X2 [rad/s] of hip, thigh and calf (the first leg's; the legs share them)."""
    spec = ROBOTS[robot]
    model = mujoco.MjModel.from_xml_path(str(spec.robot_path_for(motor or spec.default_motor)))
    return np.asarray(motor_limits(model).no_load_speed[:3], dtype=np.float64)


def num(x: float | None) -> float:
    """A metric of ``eval.json`` as a float (NaN is written as null)."""
    return float("nan") if x is None else float(x)


def by_type(values: list[float]) -> np.ndarray:
    """(12,) per-joint values (leg-major, hip / thigh / calf) -> (3,) the mean over the legs per joint type."""
    return np.asarray(values, dtype=np.float64).reshape(len(LEGS), len(JOINT_PARTS)).mean(axis=0)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("eval_json", nargs="+", type=Path)
    ap.add_argument("--min-vx", type=float, default=1.5, help="lowest forward command counted [m/s] (default 1.5)")
    ap.add_argument("--bins", type=int, default=4, help="equal-count bins of the flight distance (default 4)")
    a = ap.parse_args()
    if a.bins < 1:
        ap.error(f"--bins must be >= 1, got {a.bins}")
    robot, motor, jumps = straight_jumps(a.eval_json, a.min_vx)
    if not jumps:
        raise SystemExit(f"no jump on a straight forward command at v_x >= {a.min_vx} in {len(a.eval_json)} file(s)")
    x2 = no_load_speeds(robot, motor)
    jumps.sort(key=lambda j: j["forward_distance"])
    heads = ["flight [m]", "cycle [m]", "flight time [s]", "peak base speed [m/s]"]
    heads += [f"{t} peak speed / X2" for t in JOINT_PARTS] + [f"{t} steps on curve" for t in JOINT_PARTS]
    print(f"{robot}, motor {motor or 'default'}: {len(jumps)} jumps at v_x >= {a.min_vx}; X2 hip / thigh / calf "
          f"{x2[0]:.1f} / {x2[1]:.1f} / {x2[2]:.1f} rad/s")
    print("| bin | " + " | ".join(heads) + " |")
    print("|---" * (len(heads) + 1) + "|")
    for b, part in enumerate(np.array_split(np.arange(len(jumps)), a.bins)):
        sel = [jumps[i] for i in part]
        if not sel:
            continue
        cyc = [num(j.get("cycle_forward_distance")) for j in sel]
        cyc = [c for c in cyc if math.isfinite(c)]
        speed = np.mean([by_type(j["peak_joint_speed"]) for j in sel], axis=0) / x2
        share = np.mean([by_type(j["motor_limit_share"]) for j in sel], axis=0)
        row = [f"{np.mean([j['forward_distance'] for j in sel]):.2f}", f"{np.mean(cyc):.2f}" if cyc else "–",
               f"{np.mean([j['aerial_time'] for j in sel]):.2f}", f"{np.mean([j['max_base_speed'] for j in sel]):.2f}"]
        row += [f"{s:.2f}" for s in speed] + [f"{s:.2f}" for s in share]
        print(f"| {b + 1} of {a.bins} ({len(sel)}) | " + " | ".join(row) + " |")
    best = jumps[-1]
    print(f"longest flight {best['forward_distance']:.3f} m (cycle {num(best.get('cycle_forward_distance')):.3f} m, "
          f"{best['aerial_time']:.2f} s, peak base speed {best['max_base_speed']:.2f} m/s, apex "
          f"{best['apex_height']:.3f} m, success {best['success']})")


if __name__ == "__main__":
    main()
