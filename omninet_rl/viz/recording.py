"""Rerun recording of play runs (rerun-sdk 0.41, pinned): robots as primitives, plots, phases, controller state.

Entities (``world`` is Z-up, metres; one robot per env, shifted ``env_spacing`` apart in y for display only):

* ``world/env<i>/<body>`` a ``Transform3D`` per step (world pose of each MuJoCo body); its MuJoCo geoms as static
  primitives below it (``.../<geom>``), coloured per step: feet green in ground contact, any other body part red when
  it touches the ground, the trunk in the colour of the jump phase (paper Fig. 7);
* ``world/env<i>/trails/feet`` and ``.../trails/base``: foot and base trajectories (the last ``trail_steps`` steps);
* ``world/env<i>/pillars``: real (red) and estimated (green) base height as pillars beside the robot and the
  commanded height as a bar (paper Fig. 3);
* ``plots/height/{real,estimated,command,switch}`` (Fig. 3/4/5), ``plots/feet/*``, ``plots/velocity/*``;
* ``plots/angles/<leg>`` and ``plots/torques/<leg>`` (hip, thigh, calf; Fig. 7) of env 0;
* ``timeline/phase`` and ``timeline/controller`` as ``StateChange`` (state timeline), ``status`` (command and
  controller state, markdown), ``events`` (text log: touch-downs, switches, warnings).

The blueprint (:func:`blueprint`) is sent with the recording, so the viewer opens laid out.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import quote

import mujoco
import numpy as np
import rerun as rr
from omninet_robots.spec import LEGS

from omninet_rl.viz.layout import CONTROLLER_STATES, JOINTS, blueprint, controller_state, status_text

PHASES: tuple[str, ...] = ("stance", "takeoff", "flight_up", "flight_down", "landing")
"""``omninet_gym.mdp.jump.Phase`` 0..4 as state names."""
PHASE_RGBA: tuple[tuple[int, int, int, int], ...] = (
    (150, 150, 150, 255),  # stance: grey (Fig. 7)
    (235, 200, 60, 255),  # take-off: yellow
    (220, 80, 60, 255),  # flight: red
    (180, 50, 40, 255),
    (140, 90, 200, 255),  # landing: purple
)
CONTROLLER_RGBA: tuple[tuple[int, int, int, int], ...] = (
    (80, 170, 90, 255), (120, 170, 200, 255), (220, 80, 60, 255), (140, 90, 200, 255), (150, 150, 150, 255))
BODY_RGBA = (190, 190, 200, 255)
FOOT_RGBA = (60, 60, 60, 255)
CONTACT_RGBA = (40, 200, 80, 255)
COLLISION_RGBA = (230, 30, 30, 255)
LEG_COLORS = ((31, 119, 180, 255), (255, 127, 14, 255), (44, 160, 44, 255), (214, 39, 40, 255))
JOINT_COLORS = ((31, 119, 180, 255), (255, 127, 14, 255), (44, 160, 44, 255))
RERUN_MODES: tuple[str, ...] = ("save", "spawn", "serve")


@dataclass
class VizCfg:
    """What the recording contains."""

    max_envs: int = 4
    """Robots drawn (plots are of env 0 only)."""
    env_spacing: float = 1.5
    """Display offset [m] in y between robots (every env has its own world at the origin)."""
    trail_steps: int = 100
    """Steps of foot and base trajectory kept (2 s at 50 Hz)."""
    contact_force: float = 1.0
    """Contact force [N] above which a body part is drawn as touching."""
    app_id: str = "omninet_play"
    """Rerun application id."""


def _xyzw(q_wxyz: np.ndarray) -> list[float]:
    return [float(q_wxyz[1]), float(q_wxyz[2]), float(q_wxyz[3]), float(q_wxyz[0])]


def geom_archetype(model: mujoco.MjModel, g: int) -> Any | None:
    """The static rerun primitive of MuJoCo geom ``g`` in its body's frame (None for planes and height fields)."""
    t = int(model.geom_type[g])
    size = np.asarray(model.geom_size[g], np.float64)
    pos = np.asarray(model.geom_pos[g], np.float64)
    quat = np.asarray(model.geom_quat[g], np.float64)
    q = rr.Quaternion(xyzw=_xyzw(quat))
    G = mujoco.mjtGeom
    if t == int(G.mjGEOM_BOX):
        return rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[q], fill_mode="solid")
    if t == int(G.mjGEOM_SPHERE):
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[pos], fill_mode="solid")
    if t == int(G.mjGEOM_ELLIPSOID):
        return rr.Ellipsoids3D(half_sizes=[size], centers=[pos], quaternions=[q], fill_mode="solid")
    if t == int(G.mjGEOM_CYLINDER):
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[pos], quaternions=[q], fill_mode="solid")
    if t == int(G.mjGEOM_CAPSULE):
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, quat)
        start = pos - mat.reshape(3, 3) @ np.array([0.0, 0.0, size[1]])  # rerun capsules start at their origin
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[start], quaternions=[q])
    return None


class RerunLogger:
    """Streams a play run into rerun (``save`` to a file, ``spawn`` a native viewer, ``serve`` the web viewer)."""

    def __init__(self, env: Any, mode: str, path: str | None = None, cfg: VizCfg | None = None,
                 controller: bool = False, web_port: int = 9090, grpc_port: int = 9876):
        if mode not in RERUN_MODES:
            raise ValueError(f"unknown rerun mode {mode!r}; valid: {list(RERUN_MODES)}")
        if mode == "save" and not path:
            raise ValueError("--rerun save needs a file name, e.g. --rerun save run.rrd")
        self.cfg = cfg or VizCfg()
        self.env = env
        self.mode = mode
        self.controller = controller
        self.rec = rr.RecordingStream(self.cfg.app_id)
        self.bp = blueprint(controller)
        self.url: str | None = None
        if mode == "save":
            Path(path).parent.mkdir(parents=True, exist_ok=True)  # type: ignore[arg-type]
            self.rec.save(path, default_blueprint=self.bp)  # type: ignore[arg-type]
        elif mode == "spawn":
            self.rec.spawn(default_blueprint=self.bp)
        else:
            grpc = self.rec.serve_grpc(grpc_port=grpc_port, default_blueprint=self.bp)
            rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=grpc)
            grpc_local = grpc.replace("0.0.0.0", "127.0.0.1")
            self.url = f"http://127.0.0.1:{web_port}/?url={quote(grpc_local, safe='')}"
        self.model: mujoco.MjModel = env.model
        self.data = mujoco.MjData(self.model)
        self.n_draw = min(env.num_envs, self.cfg.max_envs)
        m = self.model
        self.bodies = [b for b in range(1, m.nbody)]
        self.body_names = [m.body(b).name for b in self.bodies]
        self.geoms: list[tuple[int, int, str, Any]] = []  # (geom id, body id, entity suffix, archetype)
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if b == 0:
                continue
            arch = geom_archetype(m, g)
            if arch is None:
                continue
            name = m.geom(g).name or f"geom{g}"
            self.geoms.append((g, b, f"{m.body(b).name}/{name}", arch))
        self.group = self._contact_groups()
        self._last_color: dict[str, tuple[int, ...]] = {}
        self._trails: list[list[np.ndarray]] = [[] for _ in range(self.n_draw)]
        self._base_trails: list[list[np.ndarray]] = [[] for _ in range(self.n_draw)]
        self._last_phase: int | None = None
        self._last_ctrl: str | None = None
        self._last_status: str | None = None
        self.step_index = 0
        self._log_static()

    # -- static content ---------------------------------------------------------------------------------------
    def _contact_groups(self) -> dict[int, tuple[str, int]]:
        """Body id -> ("foot", leg) | ("trunk", 0) | ("hip"/"thigh"/"calf", leg)."""
        m = self.model
        out: dict[int, tuple[str, int]] = {m.body("base").id: ("trunk", 0)}
        for li, leg in enumerate(LEGS):
            for part in ("hip", "thigh", "calf", "foot"):
                name = f"{leg}_{part}"
                if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name) >= 0:
                    out[m.body(name).id] = (part, li)
        return out

    def _log_static(self) -> None:
        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log_ground()
        for i in range(self.n_draw):
            for _g, _b, suffix, arch in self.geoms:
                rec.log(f"world/env{i}/{suffix}", arch, static=True)
        rec.log("timeline/phase", rr.StateConfiguration(values=list(PHASES), colors=list(PHASE_RGBA)), static=True)
        rec.log("timeline/controller", rr.StateConfiguration(values=list(CONTROLLER_STATES),
                                                             colors=list(CONTROLLER_RGBA)), static=True)
        s = rr.SeriesLines
        rec.log("plots/height/real", s(names=["real height"], colors=[(220, 40, 40)], widths=[2.0]), static=True)
        rec.log("plots/height/estimated", s(names=["estimated height"], colors=[(40, 120, 220)], widths=[2.0]),
                static=True)
        rec.log("plots/height/command", s(names=["commanded height"], colors=[(40, 170, 60)], widths=[1.5]),
                static=True)
        rec.log("plots/height/switch", rr.SeriesPoints(names=["switch point"], colors=[(0, 0, 0)],
                                                       markers=["down"], marker_sizes=[6.0]), static=True)
        rec.log("plots/feet/real", s(names=[f"{leg} real" for leg in LEGS], colors=list(LEG_COLORS)), static=True)
        rec.log("plots/feet/estimated", s(names=[f"{leg} est." for leg in LEGS], colors=list(LEG_COLORS),
                                          widths=[1.0] * 4), static=True)
        rec.log("plots/velocity/real", s(names=["vx", "vy", "vz"], colors=list(JOINT_COLORS)), static=True)
        rec.log("plots/velocity/estimated", s(names=["vx est.", "vy est.", "vz est."], colors=list(JOINT_COLORS),
                                              widths=[1.0] * 3), static=True)
        for leg in LEGS:
            rec.log(f"plots/angles/{leg}", s(names=[f"{leg} {j}" for j in JOINTS], colors=list(JOINT_COLORS)),
                    static=True)
            rec.log(f"plots/torques/{leg}", s(names=[f"{leg} {j}" for j in JOINTS], colors=list(JOINT_COLORS)),
                    static=True)

    def _log_ground(self) -> None:
        terrain = self.env.terrain
        if terrain.flat:
            half = 2.0 + 0.5 * self.cfg.env_spacing * max(self.n_draw - 1, 0)
            self.rec.log("world/ground", rr.Boxes3D(half_sizes=[[4.0, half + 2.0, 0.001]],
                                                    centers=[[0.0, 0.5 * self.cfg.env_spacing * (self.n_draw - 1),
                                                              -0.001]],
                                                    colors=[(110, 120, 130, 255)], fill_mode="solid"), static=True)
            return
        grid = terrain.grid.cpu().numpy()
        step = max(1, grid.shape[0] // 120)
        g = grid[::step, ::step]
        nr, nc = g.shape
        xs = np.linspace(-terrain.size_x, terrain.size_x, grid.shape[1])[::step]
        ys = np.linspace(-terrain.size_y, terrain.size_y, grid.shape[0])[::step]
        gx, gy = np.meshgrid(xs, ys)
        verts = np.stack([gx, gy, g], axis=-1).reshape(-1, 3)
        idx = np.arange(nr * nc).reshape(nr, nc)
        a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
        tris = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
        shade = ((g - g.min()) / max(float(np.ptp(g)), 1e-6)).reshape(-1)
        colors = np.stack([90 + 60 * shade, 110 + 50 * shade, 120 + 40 * shade, np.full_like(shade, 255)], -1)
        for i in range(self.n_draw):
            off = np.array([0.0, i * self.cfg.env_spacing, 0.0])
            self.rec.log(f"world/ground/env{i}", rr.Mesh3D(vertex_positions=verts + off, triangle_indices=tris,
                                                           vertex_colors=colors.astype(np.uint8)), static=True)

    # -- per step ---------------------------------------------------------------------------------------------
    def set_step(self, k: int) -> None:
        """Put the recording's clocks at control step ``k`` (``step`` and ``sim_time``)."""
        self.rec.set_time("step", sequence=k)
        self.rec.set_time("sim_time", duration=k * self.env.step_dt)

    def event(self, text: str, level: str = "INFO") -> None:
        """A line in the events log at the current time."""
        self.rec.log("events", rr.TextLog(text, level=level))

    def _color(self, entity: str, arch: Any, rgba: tuple[int, ...]) -> None:
        if self._last_color.get(entity) != rgba:
            self.rec.log(entity, type(arch).from_fields(colors=[rgba]))
            self._last_color[entity] = rgba

    def log_step(self, k: int, decision: Any, user_cmd: np.ndarray, extrapolation: list[str] | None = None) -> None:
        """Everything for control step ``k`` (state s_k, before ``env.step``)."""
        env, rec, cfg = self.env, self.rec, self.cfg
        s, jump = env.state, env.jump
        self.set_step(k)
        base_pos = s.base_pos.cpu().numpy()
        base_quat = s.base_quat.cpu().numpy()
        q = s.joint_pos.cpu().numpy()
        feet_w = s.foot_pos_w.cpu().numpy()
        foot_f = s.foot_force[..., 2].abs().cpu().numpy()
        body_f = s.body_contact_force.cpu().numpy()
        phase = jump.phase.cpu().numpy()
        cmd = env.commands.command.cpu().numpy()
        est = np.asarray(decision.estimates)
        for i in range(self.n_draw):
            off = np.array([0.0, i * cfg.env_spacing, 0.0])
            d = self.data
            d.qpos[:3], d.qpos[3:7], d.qpos[7:] = base_pos[i], base_quat[i], q[i]
            mujoco.mj_kinematics(self.model, d)
            for b, name in zip(self.bodies, self.body_names):
                rec.log(f"world/env{i}/{name}", rr.Transform3D(translation=d.xpos[b] + off,
                                                               quaternion=rr.Quaternion(xyzw=_xyzw(d.xquat[b]))))
            for _g, b, suffix, arch in self.geoms:
                part, leg = self.group.get(b, ("other", 0))
                if part == "foot":
                    rgba = CONTACT_RGBA if foot_f[i, leg] > cfg.contact_force else FOOT_RGBA
                elif part == "trunk":
                    rgba = COLLISION_RGBA if body_f[i, 0] > cfg.contact_force else PHASE_RGBA[int(phase[i]) % 5]
                elif part in ("hip", "thigh", "calf"):
                    col = {"hip": 1, "thigh": 5, "calf": 9}[part] + leg
                    rgba = COLLISION_RGBA if body_f[i, col] > cfg.contact_force else BODY_RGBA
                else:
                    rgba = BODY_RGBA
                self._color(f"world/env{i}/{suffix}", arch, rgba)
            self._trails[i].append(feet_w[i] + off)
            self._base_trails[i].append(base_pos[i] + off)
            del self._trails[i][: -cfg.trail_steps]
            del self._base_trails[i][: -cfg.trail_steps]
            tr = np.stack(self._trails[i], axis=1)  # (4, T, 3)
            rec.log(f"world/env{i}/trails/feet", rr.LineStrips3D(list(tr), colors=list(LEG_COLORS), radii=0.004,
                                                                 labels=list(LEGS)))
            rec.log(f"world/env{i}/trails/base", rr.LineStrips3D([np.stack(self._base_trails[i])],
                                                                 colors=[(230, 230, 230)], radii=0.003))
            # Fig. 3: red pillar = real base height, green = estimated, bar = command
            px, py = base_pos[i, 0], base_pos[i, 1] + off[1] + 0.35
            ground = base_pos[i, 2] - float(s.base_height[i])
            pillars = [[[px, py, ground], [px, py, base_pos[i, 2]]]]
            colors, radii = [(220, 40, 40)], [0.02]
            if np.isfinite(est[i, 0]):
                pillars.append([[px + 0.06, py, ground], [px + 0.06, py, ground + est[i, 0]]])
                colors.append((40, 200, 80))
                radii.append(0.02)
            pillars.append([[px - 0.06, py, ground + cmd[i, 3]], [px + 0.12, py, ground + cmd[i, 3]]])
            colors.append((250, 250, 250))
            radii.append(0.006)
            rec.log(f"world/env{i}/pillars", rr.LineStrips3D(pillars, colors=colors, radii=radii))
        self._log_plots(decision, phase, cmd, est, user_cmd, extrapolation or [])
        self.step_index = k

    def _log_plots(self, decision: Any, phase: np.ndarray, cmd: np.ndarray, est: np.ndarray, user_cmd: np.ndarray,
                   extrapolation: list[str]) -> None:
        rec, s, env = self.rec, self.env.state, self.env
        rec.log("plots/height/real", rr.Scalars(float(s.base_height[0])))
        rec.log("plots/height/command", rr.Scalars(float(cmd[0, 3])))
        if np.isfinite(est[0, 0]):
            rec.log("plots/height/estimated", rr.Scalars(float(est[0, 0])))
            rec.log("plots/feet/estimated", rr.Scalars(est[0, 3:7].astype(np.float64)))
            rec.log("plots/velocity/estimated", rr.Scalars(est[0, 7:10].astype(np.float64)))
        rec.log("plots/feet/real", rr.Scalars(s.foot_height[0].cpu().numpy().astype(np.float64)))
        rec.log("plots/velocity/real", rr.Scalars(s.base_lin_vel_b[0].cpu().numpy().astype(np.float64)))
        q = s.joint_pos[0].cpu().numpy().astype(np.float64)
        tau = s.joint_torque[0].cpu().numpy().astype(np.float64)
        for li, leg in enumerate(LEGS):
            rec.log(f"plots/angles/{leg}", rr.Scalars(q[3 * li : 3 * li + 3]))
            rec.log(f"plots/torques/{leg}", rr.Scalars(tau[3 * li : 3 * li + 3]))
        # phases and controller state (env 0)
        p = int(phase[0])
        if p != self._last_phase:
            rec.log("timeline/phase", rr.StateChange(state=PHASES[p % 5]))
            self._last_phase = p
        ctrl = controller_state(decision, 0)
        if ctrl != self._last_ctrl:
            rec.log("timeline/controller", rr.StateChange(state=ctrl))
            self._last_ctrl = ctrl
        if decision.switched is not None and bool(decision.switched[0]) and np.isfinite(est[0, 0]):
            rec.log("plots/height/switch", rr.Scalars(float(est[0, 0])))
        jump = env.jump
        if bool(jump.touchdown[0]):
            ok = "success" if bool(jump.success[0]) else "miss"
            self.event(f"touch-down: apex {float(jump.apex[0]):.3f} m for command {float(cmd[0, 3]):.2f} m ({ok}), "
                       f"aerial {float(jump.air_time[0]):.2f} s")
        for e in decision.events:
            if e.env == 0:
                self.event(f"controller: {e.kind} {e.detail} (h_est {e.h_est:.3f} m)".replace("  ", " "))
        for msg in extrapolation:
            self.event(msg, level="WARN")
        status = status_text(user_cmd[0], cmd[0], ctrl, decision, 0)
        if status != self._last_status:
            rec.log("status", rr.TextDocument(status, media_type=rr.MediaType.MARKDOWN))
            self._last_status = status

    def reset_trails(self, env_ids: Any) -> None:
        """Forget the trails of restarted envs."""
        for i in np.asarray(env_ids).reshape(-1):
            if int(i) < self.n_draw:
                self._trails[int(i)].clear()
                self._base_trails[int(i)].clear()

    def close(self) -> None:
        """Flush (the file is complete after this); a served recording keeps serving until the process ends."""
        self.rec.flush()
        if self.mode != "serve":
            self.rec.disconnect()
