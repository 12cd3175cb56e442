"""Scripted hop demonstrations for the warm start: cyclic crouch -> push -> tuck -> land joint-target profiles.

Each env runs one parameter vector (front/rear thigh and calf targets for the crouch and the push, crouch and
push durations, settle time) as a small phase machine, hop after hop. :func:`collect_demos` rolls the profiles out
in the training env and relabels every hop with the command it actually fulfilled (hindsight): the height command
becomes the hop's apex, the velocity commands its mean planar velocity and yaw rate. Used by
:mod:`omninet_rl.training.start`; the family is the one ``bench/eval/jump_envelope.py`` searches.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

import torch
from tensordict import TensorDict

from omninet_gym.mdp.observations import COMMAND_COLUMNS, POLICY_DIM, command_obs

PARAM_NAMES: tuple[str, ...] = (
    "crouch_thigh_f", "crouch_calf_f", "crouch_thigh_r", "crouch_calf_r",
    "push_thigh_f", "push_calf_f", "push_thigh_r", "push_calf_r",
    "crouch_height", "push_speed",
)
"""Columns of a profile parameter vector: crouch and push poses [rad], the base height [m] at which the crouch
turns into a push, and the upward speed [m/s] above which a grounded robot keeps pushing."""


@dataclass
class DemoCfg:
    """Profile sampling box and collection size of the hop demonstrations."""

    low: tuple[float, ...] = (0.9, -2.5, 1.1, -2.5, 0.2, -1.2, 0.4, -1.2, 0.20, 0.05)
    """Lower corner of the profile box (``PARAM_NAMES`` order)."""
    high: tuple[float, ...] = (1.4, -2.0, 1.6, -2.0, 0.9, -0.84, 1.1, -0.84, 0.28, 0.3)
    """Upper corner of the profile box."""
    num_steps: int = 300
    """Policy steps per env collected (6 s at 50 Hz: several hops)."""
    min_apex: float = 0.42
    """Hops with a lower apex are not kept (they are not jumps the command range asks for)."""
    max_tilt: float = 0.5
    """Hops whose flight tilts |pitch| or |roll| beyond this [rad] are not kept."""
    zero_speed: float = 0.2
    """Relabelled planar velocities below this norm become 0 (the command sampler's ``min_speed``)."""


THIGHS = torch.tensor([0.0, 1.0, 0.0] * 4)
"""Mask of the four thigh joints in the 12-joint order."""


class ScriptedHopper:
    """State-feedback hopping controller (a Raibert-style limit cycle), one parameter row per env.

    Airborne: rising -> aerial tuck pose, falling -> pre-landing pose (the Table I pose targets). On the ground:
    push while the base is at or below ``crouch_height`` or already moving up faster than ``push_speed``,
    otherwise crouch. Every decision is a function of the current state, so a policy can imitate it and the
    labels stay valid on the policy's own states (DAgger).
    """

    def __init__(self, env, params: torch.Tensor, pitch_gains: tuple = (0.0, 0.0)):
        self.env = env
        self.kp, self.kd = pitch_gains
        self.p = params
        n = params.shape[0]
        q0 = env.default_joint_pos
        self.crouch = q0.expand(n, 12).clone()
        self.push = q0.expand(n, 12).clone()
        for legs, off in (((0, 1), 0), ((2, 3), 2)):  # front legs use params 0-1 (4-5), rear legs 2-3 (6-7)
            for leg in legs:
                self.crouch[:, 3 * leg + 1], self.crouch[:, 3 * leg + 2] = params[:, off], params[:, off + 1]
                self.push[:, 3 * leg + 1], self.push[:, 3 * leg + 2] = params[:, 4 + off], params[:, 5 + off]
        self.crouch_height, self.push_speed = params[:, 8], params[:, 9]

    def targets(self) -> torch.Tensor:
        """Joint targets (N, 12) for the current state of ``env``."""
        env, s = self.env, self.env.state
        n = self.p.shape[0]
        vz = s.base_lin_vel_w[:, 2]
        air = env.jump.mid_air
        pushing = ~air & ((s.base_height <= self.crouch_height) | (vz > self.push_speed))
        t = torch.where(pushing[:, None], self.push, self.crouch)
        # attitude feedback on the ground: swing all thighs against the body's pitch (Raibert-style)
        fb = self.kp * s.pitch + self.kd * s.base_ang_vel_b[:, 1]
        t = t + (~air)[:, None] * fb[:, None] * THIGHS
        t = torch.where((air & (vz >= 0))[:, None], env.pose_targets["aerial"].expand(n, 12), t)
        return torch.where((air & (vz < 0))[:, None], env.pose_targets["prelanding"].expand(n, 12), t)

    def actions(self) -> torch.Tensor:
        """The targets as env actions (N, 12)."""
        return (self.targets() - self.env.default_joint_pos) / self.env.cfg.actions.scale


def sample_params(cfg: DemoCfg, n: int, generator: torch.Generator) -> torch.Tensor:
    """``n`` profile parameter rows drawn uniformly from the box."""
    lo, hi = torch.tensor(cfg.low), torch.tensor(cfg.high)
    return lo + (hi - lo) * torch.rand(n, len(PARAM_NAMES), generator=generator)


def collect_demos(
    env,
    cfg: DemoCfg,
    params: torch.Tensor | None = None,
    seed: int = 0,
    policy: Callable[[TensorDict], torch.Tensor] | None = None,
    command: torch.Tensor | None = None,
    pitch_gains: tuple = (0.0, 0.0),
) -> tuple[TensorDict, dict[str, float], dict[str, torch.Tensor]]:
    """Roll out in ``env`` and label every step with the scripted hopper's action (one ``params`` row per env).

    Without ``policy`` the hopper acts and every hop is relabelled with the command it fulfilled (hindsight).
    With ``policy`` (DAgger) the policy acts, the hopper only labels, and ``command`` (N, 4) is held fixed.
    Returns the kept samples (TensorDict ``[M]``: the env's observation groups, ``action`` = label, ``reward``,
    ``ret`` = discounted return inside the window), statistics, and per-env results over the kept hops
    (``apex``, ``velocity`` (N, 3): v_x, v_y, yaw rate, ``good``).
    """
    g = torch.Generator().manual_seed(seed)
    n, steps = env.num_envs, cfg.num_steps
    if params is None:
        params = sample_params(cfg, n, g)
    hopper = ScriptedHopper(env, params, pitch_gains)
    obs, _ = env.reset()
    frames: list[TensorDict] = []
    labels, rewards, dones, vels = [], [], [], []
    hop_id = torch.zeros(steps, n, dtype=torch.long)
    cur = torch.zeros(n, dtype=torch.long)
    tilt = torch.zeros(n)
    apex = torch.full((n, steps), float("nan"))  # per (env, hop)
    ok = torch.zeros(n, steps, dtype=torch.bool)
    rows = torch.arange(n)
    for t in range(steps):
        if command is not None:
            env.set_commands(command)
            obs = env.get_observations()
        label = hopper.actions()
        frames.append(obs)  # the env returns fresh tensors every step
        labels.append(label)
        hop_id[t] = cur
        with torch.no_grad():
            act = label if policy is None else policy(obs)
        obs, rew, term, trunc, _ = env.step(act)
        s, j = env.state, env.jump
        done = term | trunc
        rewards.append(rew)
        dones.append(done)
        vels.append(torch.cat([s.base_lin_vel_b[:, :2], s.base_ang_vel_b[:, 2:3]], dim=-1))
        tilt = torch.where(j.mid_air, torch.maximum(tilt, torch.maximum(s.pitch.abs(), s.roll.abs())), tilt)
        td = j.touchdown & ~done
        apex[rows[td], cur[td]] = j.apex[td]
        good = td & (tilt < cfg.max_tilt)
        ok[rows[good], cur[good]] = True
        cur = torch.where(td | done, cur + 1, cur)
        tilt = torch.where(td | done, 0.0, tilt)
    lab = torch.stack(labels)  # (T, N, 12)
    rew = torch.stack(rewards)
    dn = torch.stack(dones)
    ret = torch.zeros_like(rew)
    running = torch.zeros(n)
    for t in reversed(range(steps)):  # discounted return inside the window (no bootstrap)
        running = rew[t] + 0.99 * running * (~dn[t]).float()
        ret[t] = running
    # per-hop mean velocity (body-frame planar velocity and yaw rate) for the hindsight velocity commands
    idx = hop_id.T  # (N, T)
    vel = torch.stack(vels).permute(1, 0, 2)  # (N, T, 3)
    hop_len = torch.zeros(n, steps).scatter_add_(1, idx, torch.ones(n, steps)).clamp_min(1)
    mean_v = torch.zeros(n, steps, 3).scatter_add_(1, idx[..., None].expand(-1, -1, 3), vel) / hop_len[..., None]
    small = mean_v[..., :2].norm(dim=-1) < cfg.zero_speed
    mean_v[..., :2] = torch.where(small[..., None], 0.0, mean_v[..., :2])
    r = env.cfg.commands
    for i, rng in enumerate((r.lin_vel_x, r.lin_vel_y, r.yaw_rate)):
        mean_v[..., i] = mean_v[..., i].clamp(*rng)
    keep_hop = ok & (apex >= cfg.min_apex)
    keep = keep_hop.gather(1, idx).T  # (T, N): samples of kept hops (the steps leading up to each touch-down)
    data = cast(TensorDict, torch.stack(frames))[keep]  # type: ignore[arg-type]  # TensorDict stacks
    if command is None:
        cmd = torch.cat([mean_v, apex.clamp(*r.height)[..., None]], dim=-1)  # (N, hops, 4)
        _relabel(data, cmd.gather(1, idx[..., None].expand(-1, -1, 4)).permute(1, 0, 2)[keep], env.cfg.observations)
    data["action"] = lab[keep]
    data["reward"] = rew[keep]
    data["ret"] = ret[keep]
    kept_apex = apex[keep_hop]
    n_kept = keep_hop.sum(1)
    n_hops = torch.isfinite(apex).sum(1)
    n_term = dn.sum(0)
    w = keep_hop.float()
    per_env = {
        "apex": (torch.nan_to_num(apex) * w).sum(1) / n_kept.clamp_min(1),
        "velocity": (mean_v * w[..., None]).sum(1) / n_kept.clamp_min(1)[:, None],
        "good": (n_kept >= 2) & (n_kept * 2 >= n_hops + n_term),
    }
    q = kept_apex.quantile(torch.tensor([0.1, 0.5, 0.9])).tolist() if kept_apex.numel() else [float("nan")] * 3
    stats = {
        "samples": float(keep.sum()),
        "samples_total": float(steps * n),
        "hops_kept": float(keep_hop.sum()),
        "hops_total": float(n_hops.sum()),
        "terminations": float(n_term.sum()),
        "apex_p10": q[0],
        "apex_p50": q[1],
        "apex_p90": q[2],
        "apex_max": float(kept_apex.max()) if kept_apex.numel() else float("nan"),
        "good_envs": float(per_env["good"].sum()),
    }
    return data, stats, per_env


def _relabel(data: TensorDict, command: torch.Tensor, ocfg) -> None:
    """Write ``command`` (M, 4) into the policy obs and every history frame of ``data`` (new tensors)."""
    scaled = command_obs(command, ocfg)
    pol = data["policy"].clone()
    pol[:, COMMAND_COLUMNS] = scaled
    hist = data["history"].clone().view(pol.shape[0], data["history"].shape[-1] // POLICY_DIM, POLICY_DIM)
    hist[:, :, COMMAND_COLUMNS] = scaled[:, None, :]
    data["policy"] = pol
    data["history"] = hist.reshape(data["history"].shape)
