"""Per-jump and per-trial metrics of the evaluation (paper Table III/IV), from a recorded trace.

Metric definitions follow docs/notes/sources.md §S8 (simulation, per jump):

* take-off = last step with any foot in raw contact (vertical force > 1 N) before the flight, touch-down = the
  first contact step after it (the env's ``JumpTracker``); the jump window runs from the start of the take-off
  phase (``Phase.TAKEOFF``) to ``landing_window_s`` after touch-down;
* success: apex within +-0.04 m of the height command (paper eq. 5, the env's rule);
* a flight is a jump when the base rises ``min_rise`` (2 cm) above its lift-off height;
* apex height: highest base height above ground in the flight; max base speed: max ||v_base|| (3-D, world) in the
  jump window; min feet height (body frame): the largest per-step mean of the four feet's body-frame z during the
  flight (the moment of maximum tuck, the only reading that matches the paper's -0.05 m); aerial time: steps with
  no foot in raw contact x control dt;
* forward / lateral distance: base displacement take-off -> touch-down in the heading frame at take-off; jump length
  = its norm, also divided by the body length (Table III) and by the leg length (thigh + calf);
* yaw per jump: unwrapped heading change take-off -> touch-down [deg];
* per jump cycle (this lift-off to the next): forward / lateral displacement in the heading frame at lift-off, the
  heading change, and the direction error between the displacement and the commanded planar velocity [deg];
* peak torques: max |tau| per joint in the jump window, reported per joint type (max over legs) and as a fraction
  of the actuator limit;
* estimator RMSE of base height, the 4 foot heights and the body velocity over all steps after settling.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from omninet_robots.spec import JOINT_PARTS, LEGS

from omninet_gym.mdp.jump import MIN_RISE

JOINT_TYPES: tuple[str, ...] = JOINT_PARTS
LEG_NAMES: tuple[str, ...] = LEGS
TAKEOFF_PHASE = 1
"""``omninet_gym.mdp.jump.Phase.TAKEOFF`` (kept numeric so this module imports without the env)."""


# -- per-jump metrics ---------------------------------------------------------------------------------------
@dataclass
class JumpRecord:
    """One measured jump of one robot (definitions in the module docstring)."""

    env: int
    takeoff_start: int
    """Step where the take-off phase began."""
    liftoff: int
    """Last step with foot contact before the flight."""
    touchdown: int
    """First contact step after the flight."""
    window_end: int
    """Last step of the jump window (touch-down + landing window)."""
    command: list[float]
    success: bool
    apex_height: float
    max_base_speed: float
    min_feet_height_body: float
    aerial_time: float
    forward_distance: float
    lateral_distance: float
    jump_length: float
    jump_length_over_body: float
    jump_length_over_leg: float
    yaw_per_jump_deg: float
    cycle_forward_distance: float
    """Heading-frame base displacement from this lift-off to the next one (a whole jump cycle) [m]; NaN for the
    last jump of a trial."""
    cycle_lateral_distance: float
    cycle_yaw_deg: float
    """Heading change over the whole cycle [deg]."""
    direction_error_deg: float
    """Angle between the commanded planar velocity and the cycle's displacement [deg]; NaN without a planar
    command or a next jump."""
    peak_torque: list[float]
    """Max |tau| per joint (12, policy order) in the jump window."""
    peak_joint_speed: list[float]
    """Max |qdot| per joint (12) in the jump window [rad/s]."""
    motor_limit_share: list[float]
    """Share of the jump window's steps each joint (12) spends on its motor's torque-speed limit."""


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def find_jumps(tr: dict[str, np.ndarray], env: int, dt: float, body_length: float, leg_length: float,
               landing_window_s: float = 0.2, start_step: int = 0, min_rise: float = MIN_RISE) -> list[JumpRecord]:
    """Segment one robot's trace (``Trace.env(i)``) into jumps; flights lifting off before ``start_step``
    (settling) or rising less than ``min_rise`` above the lift-off height are skipped."""
    contact_any = np.asarray(np.any(np.asarray(tr["contact"]).reshape(len(tr["contact"]), -1), axis=1), dtype=bool)
    t_len = len(contact_any)
    landing = max(0, round(landing_window_s / dt))
    out: list[JumpRecord] = []
    prev_td = -1
    liftoffs: list[int] = []
    for td in np.flatnonzero(tr["touchdown"]):
        td = int(td)
        f0 = td
        while f0 - 1 >= 0 and not contact_any[f0 - 1]:
            f0 -= 1
        lo = f0 - 1
        if f0 == td or lo < 0 or lo < start_step:
            prev_td = td
            continue
        apex = float(tr["base_height"][f0 : td + 1].max())
        if apex < tr["base_height"][lo] + min_rise:
            prev_td = td
            continue
        ts = lo
        while ts - 1 > prev_td and tr["phase"][ts - 1] == TAKEOFF_PHASE:
            ts -= 1
        we = min(td + landing, t_len - 1)
        yaw0 = float(tr["yaw"][lo])
        d = tr["base_xy"][td] - tr["base_xy"][lo]
        fwd = math.cos(yaw0) * d[0] + math.sin(yaw0) * d[1]
        lat = -math.sin(yaw0) * d[0] + math.cos(yaw0) * d[1]
        length = float(np.hypot(d[0], d[1]))
        yaw_turn = float(np.sum(_wrap(np.diff(tr["yaw"][lo : td + 1]))))
        flight = slice(f0, td)
        liftoffs.append(lo)
        out.append(JumpRecord(
            env=env, takeoff_start=ts, liftoff=lo, touchdown=td, window_end=we,
            command=[float(x) for x in tr["command"][lo]],
            success=bool(tr["success"][td]),
            apex_height=apex,
            max_base_speed=float(tr["speed"][ts : we + 1].max()),
            min_feet_height_body=float(tr["feet_z_body"][flight].max()),
            aerial_time=(td - f0) * dt,
            forward_distance=float(fwd),
            lateral_distance=float(lat),
            jump_length=length,
            jump_length_over_body=length / body_length,
            jump_length_over_leg=length / leg_length,
            yaw_per_jump_deg=math.degrees(yaw_turn),
            cycle_forward_distance=float("nan"), cycle_lateral_distance=float("nan"), cycle_yaw_deg=float("nan"),
            direction_error_deg=float("nan"),
            peak_torque=[float(x) for x in np.abs(tr["tau"][ts : we + 1]).max(axis=0)],
            peak_joint_speed=[float(x) for x in np.abs(tr["qd"][ts : we + 1]).max(axis=0)],
            motor_limit_share=[float(x) for x in np.asarray(tr["at_limit"][ts : we + 1], np.float64).mean(axis=0)],
        ))
        prev_td = td
    for j, nxt in zip(out[:-1], liftoffs[1:]):  # a cycle: this lift-off to the next
        lo = j.liftoff
        yaw0 = float(tr["yaw"][lo])
        d = tr["base_xy"][nxt] - tr["base_xy"][lo]
        fwd = math.cos(yaw0) * d[0] + math.sin(yaw0) * d[1]
        lat = -math.sin(yaw0) * d[0] + math.cos(yaw0) * d[1]
        j.cycle_forward_distance, j.cycle_lateral_distance = float(fwd), float(lat)
        j.cycle_yaw_deg = math.degrees(float(np.sum(_wrap(np.diff(tr["yaw"][lo : nxt + 1])))))
        vx, vy = j.command[0], j.command[1]
        if math.hypot(vx, vy) > 1e-6 and math.hypot(fwd, lat) > 1e-6:
            err = math.atan2(lat, fwd) - math.atan2(vy, vx)
            j.direction_error_deg = abs(math.degrees((err + math.pi) % (2 * math.pi) - math.pi))
    return out


JUMP_METRICS: tuple[str, ...] = (
    "apex_height", "max_base_speed", "min_feet_height_body", "aerial_time", "forward_distance", "lateral_distance",
    "jump_length", "jump_length_over_body", "jump_length_over_leg", "yaw_per_jump_deg", "cycle_forward_distance",
    "cycle_lateral_distance", "cycle_yaw_deg", "direction_error_deg",
)
TORQUE_METRICS: tuple[str, ...] = tuple(f"peak_torque_{j}" for j in JOINT_TYPES) + tuple(
    f"peak_torque_ratio_{j}" for j in JOINT_TYPES)
MOTOR_METRICS: tuple[str, ...] = tuple(f"peak_joint_speed_{j}" for j in JOINT_TYPES) + tuple(
    f"motor_limit_share_{j}" for j in JOINT_TYPES)
RMSE_METRICS: tuple[str, ...] = ("estimator_rmse_height", "estimator_rmse_height_flight", "estimator_rmse_feet",
                                  "estimator_rmse_vel")
FIRST_JUMP_METRICS: tuple[str, ...] = ("first_jump_success", "first_jump_apex")
"""The trial's first jump alone: the one taken from the stand of the settling time, not from a landing."""
ALL_METRICS: tuple[str, ...] = ("success_rate", *FIRST_JUMP_METRICS, *JUMP_METRICS, *TORQUE_METRICS, *MOTOR_METRICS,
                                *RMSE_METRICS)
"""Every per-trial metric of ``eval.json`` (summarised as mean/std over trials)."""

METRIC_LABELS: dict[str, str] = {
    "success_rate": "Success",
    "first_jump_success": "First jump success",
    "first_jump_apex": "First jump apex [m]",
    "apex_height": "Max Height [m]",
    "max_base_speed": "Max Velocity [m/s]",
    "min_feet_height_body": "Min Feet Height [m]",
    "aerial_time": "Aerial Time [s]",
    "forward_distance": "Forward [m]",
    "lateral_distance": "Lateral [m]",
    "jump_length": "Length [m]",
    "jump_length_over_body": "Length / body",
    "jump_length_over_leg": "Length / leg",
    "yaw_per_jump_deg": "Yaw / jump [deg]",
    "cycle_forward_distance": "Forward / cycle [m]",
    "cycle_lateral_distance": "Lateral / cycle [m]",
    "cycle_yaw_deg": "Yaw / cycle [deg]",
    "direction_error_deg": "Direction error [deg]",
    "peak_torque_hip": "Hip [N m]",
    "peak_torque_thigh": "Thigh [N m]",
    "peak_torque_calf": "Calf [N m]",
    "peak_torque_ratio_hip": "Hip / limit",
    "peak_torque_ratio_thigh": "Thigh / limit",
    "peak_torque_ratio_calf": "Calf / limit",
    "peak_joint_speed_hip": "Hip speed [rad/s]",
    "peak_joint_speed_thigh": "Thigh speed [rad/s]",
    "peak_joint_speed_calf": "Calf speed [rad/s]",
    "motor_limit_share_hip": "Hip on limit",
    "motor_limit_share_thigh": "Thigh on limit",
    "motor_limit_share_calf": "Calf on limit",
    "estimator_rmse_height": "Height RMSE [m]",
    "estimator_rmse_height_flight": "Height RMSE in flight [m]",
    "estimator_rmse_feet": "Feet RMSE [m]",
    "estimator_rmse_vel": "Velocity RMSE [m/s]",
}


def _rmse(err: np.ndarray) -> float:
    if err.size == 0 or not np.isfinite(err).all():
        return float("nan")
    return float(np.sqrt(np.mean(err**2)))


def trial_metrics(tr: dict[str, np.ndarray], jumps: list[JumpRecord], torque_limits: np.ndarray,
                  start_step: int = 0) -> dict[str, float]:
    """One trial's metrics: means over its jumps, its success rate, its estimator RMSE."""
    m: dict[str, float] = {}
    m["success_rate"] = sum(j.success for j in jumps) / len(jumps) if jumps else 0.0
    m["first_jump_success"] = float(jumps[0].success) if jumps else float("nan")
    m["first_jump_apex"] = float(jumps[0].apex_height) if jumps else float("nan")
    for k in JUMP_METRICS:
        vals = [getattr(j, k) for j in jumps if math.isfinite(getattr(j, k))]
        m[k] = float(np.mean(vals)) if vals else float("nan")
    for t, name in enumerate(JOINT_TYPES):
        if jumps:
            peaks = np.array([j.peak_torque for j in jumps])[:, t::3]  # (jumps, 4 legs)
            per_jump = peaks.max(axis=1)
            m[f"peak_torque_{name}"] = float(per_jump.mean())
            m[f"peak_torque_ratio_{name}"] = float((peaks / torque_limits[t::3]).max(axis=1).mean())
            speeds = np.array([j.peak_joint_speed for j in jumps])[:, t::3]
            m[f"peak_joint_speed_{name}"] = float(speeds.max(axis=1).mean())
            shares = np.array([j.motor_limit_share for j in jumps])[:, t::3]
            m[f"motor_limit_share_{name}"] = float(shares.mean())  # over jumps and the four legs
        else:
            for k in ("peak_torque_", "peak_torque_ratio_", "peak_joint_speed_", "motor_limit_share_"):
                m[k + name] = float("nan")
    est, tgt = tr["est"][start_step:], tr["target"][start_step:]
    m["estimator_rmse_height"] = _rmse(est[:, 0] - tgt[:, 0])
    flight = np.zeros(len(tr["est"]), bool)  # the switch rule reads the estimate in flight (paper III-D)
    for j in jumps:
        flight[j.liftoff + 1 : j.touchdown] = True
    m["estimator_rmse_height_flight"] = _rmse(tr["est"][flight, 0] - tr["target"][flight, 0])
    m["estimator_rmse_feet"] = _rmse(est[:, 3:7] - tgt[:, 3:7])
    m["estimator_rmse_vel"] = _rmse(est[:, 7:10] - tgt[:, 7:10])
    return m


def summarize(trials: Sequence[dict[str, float]]) -> dict[str, dict[str, float | int | None]]:
    """Mean and sample std over trials of every metric (NaN trials left out; ``n`` = trials counted)."""
    out: dict[str, dict[str, float | int | None]] = {}
    for k in ALL_METRICS:
        vals = np.array([t[k] for t in trials if k in t], dtype=np.float64)
        vals = vals[np.isfinite(vals)]
        n = int(vals.size)
        out[k] = {
            "mean": float(vals.mean()) if n else None,
            "std": float(vals.std(ddof=1)) if n > 1 else None,  # no spread from a single trial
            "n": n,
        }
    return out


def leg_length(model: Any) -> float:
    """Thigh + calf length of the FL leg [m] from the model (calf joint and foot offsets)."""
    return float(np.linalg.norm(model.body("FL_calf").pos) + np.linalg.norm(model.body("FL_foot").pos))


def torque_limits(model: Any) -> np.ndarray:
    """(12,) actuator torque limits [N m], policy order."""
    return np.abs(np.asarray(model.actuator_forcerange)[:, 1]).astype(np.float64)
