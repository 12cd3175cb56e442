"""The batched OmniNet env: wires robot, backend, commands, jump tracker, observations, rewards and resets.

Isaac Lab / mjlab conventions: torch tensors of shape (num_envs, ...), ``step`` returns
``(obs, reward, terminated, truncated, extras)`` and resets finished envs itself (the returned obs of a reset
env is its first obs of the new episode). ``omninet_rl.rsl`` turns this into rsl-rl's ``VecEnv``.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import torch
from omninet_robots import JOINT_NAMES, get_robot
from tensordict import TensorDict

from omninet_gym.config import CurriculumCfg, EnvCfg
from omninet_gym.deployment import deployment_info
from omninet_gym.mdp.commands import CommandManager
from omninet_gym.mdp.curriculum import assist_fraction, assist_velocity, command_scale
from omninet_gym.mdp.jump import JumpTracker, episode_jump_log, touchdown_log
from omninet_gym.mdp.kinematics import IKTargetsCfg, LegKinematics, phase_pose_targets
from omninet_gym.mdp.observations import POLICY_LAYOUT, HeightScan, History, estimator_target_of, policy_obs
from omninet_gym.mdp.randomization import DomainRandomizer
from omninet_gym.mdp.rewards import RewardManager
from omninet_gym.mdp.robot_state import RobotState
from omninet_gym.mdp.terminations import TerminationManager
from omninet_gym.render import FrameRenderer
from omninet_gym.sim import make_backend
from omninet_gym.sim.memory import check_num_envs
from omninet_gym.sim.motors import motor_limits
from omninet_gym.sim.terrain import prepare_terrain
from omninet_gym.utils.checks import as_env_ids, check_action
from omninet_gym.utils.torch_ops import normalize_device, single_threaded

OBS_GROUPS: tuple[str, ...] = ("policy", "history", "estimator_target", "height_scan")
"""Observation group names, in the order they appear in the TensorDict."""


class OmniJumpEnv(gym.Env):
    """N quadrupeds jumping (or trotting) to commands, stepped together."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 50}  # noqa: RUF012

    @single_threaded
    def __init__(self, cfg: EnvCfg, num_envs: int = 1, device: str | torch.device = "cpu", seed: int | None = 0,
                 render_mode: str | None = None):
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self._renderer: Any = None
        self._closed = False
        self._warned_non_finite = False
        self.cfg = cfg
        self.num_envs = num_envs
        self.device = normalize_device(device)
        check_num_envs(num_envs, cfg.backend, self.device)
        # gymnasium convention: no seed -> a random one, recorded so the run can be repeated
        self.seed = int(np.random.SeedSequence().entropy) % 2**31 if seed is None else int(seed)  # type: ignore[arg-type]
        self.robot = get_robot(cfg.robot)
        self.motor = self.robot.motor(cfg.motor)
        """The motor model in use (``cfg.motor``, or the robot's default)."""
        self.gen = torch.Generator(device=self.device).manual_seed(self.seed)
        self.step_dt = cfg.sim.dt * cfg.sim.decimation
        self.max_episode_length = round(cfg.terminations.episode_length_s / self.step_dt)
        self.max_episode_length_s = cfg.terminations.episode_length_s
        self.num_actions = len(JOINT_NAMES)

        model = self._load_model()
        self.terrain = prepare_terrain(model, cfg.terrain, self.device)
        self.backend = make_backend(cfg.backend, model, num_envs, self.device, cfg.sim.nthread,
                                    nconmax=cfg.sim.warp_nconmax)
        self.model = model
        self.motor_limits = motor_limits(model)
        """Stall torque and no-load speed per joint (``omninet_gym.sim.motors``)."""
        idx = self.backend.index
        self.joint_range = torch.as_tensor(idx.joint_range, dtype=torch.float32, device=self.device)
        self.default_joint_pos = torch.tensor(self.robot.default_joint_pos, dtype=torch.float32, device=self.device)
        home = torch.as_tensor(model.key_qpos[0], dtype=torch.float32, device=self.device)
        self.default_qpos = home

        self.randomizer = DomainRandomizer(
            cfg.randomization, self.backend, self.robot, num_envs, cfg.sim.dt, self.device, self.gen
        )
        self.randomizer.apply_startup()
        self.commands = CommandManager(cfg.commands, num_envs, self.step_dt, self.device, self.gen)
        self.commands.scale = command_scale(cfg.curriculum, 0)
        self.jump = JumpTracker(cfg.jump, num_envs, self.step_dt, self.robot.nominal_height, self.device)
        self.reward_manager = RewardManager(cfg.rewards, num_envs, self.step_dt, self.device,
                                            weights=cfg.reward_weights)
        self.termination_manager = TerminationManager(cfg.terminations)
        self._has_schedules = cfg.curriculum != CurriculumCfg()
        self.history = History(
            num_envs, cfg.observations.history_length, sum(n for _, n, _ in POLICY_LAYOUT), self.device
        )
        self.height_scan = HeightScan(cfg.observations, self.robot.nominal_height, self.device)
        self.pose_targets = self._pose_targets()

        n, dev = num_envs, self.device
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.action = torch.zeros(n, 12, device=dev)
        self.last_action = torch.zeros(n, 12, device=dev)
        self.spawn_xy = torch.zeros(n, 2, device=dev)
        self.leg_kinematics = LegKinematics.from_spec(self.robot)
        """Closed-form leg FK/IK (``omninet_gym.mdp.kinematics``): spawns place their lowest foot on the ground."""
        self.xy_history = History(n, cfg.observations.history_length, 2, dev)
        """Base (x, y) of the frames in the history window, oldest first (``estimator_xy="window"``)."""
        self.common_step_counter = 0
        self.num_assists = 0
        """Take-off assists applied since construction (``CurriculumCfg.takeoff_assist``)."""
        self.num_divergences = 0
        """Physics blow-ups since construction (each reset only its env)."""
        self.state = RobotState.from_sim(self.backend.state(), self.terrain)
        self.prev_joint_vel = self.state.joint_vel
        self._obs: TensorDict | None = None
        self._reset_idx(torch.arange(n, device=dev))
        self._obs = self._compute_observations()

        # gymnasium spaces: one robot (single_*) and the batch; actions are unbounded offsets (clipped at
        # +-actions.clip, then to the joint limits), observations float32 groups
        self.single_action_space = gym.spaces.Box(-np.inf, np.inf, (12,), np.float32)
        self.action_space = gym.spaces.Box(-np.inf, np.inf, (n, 12), np.float32)
        self.single_observation_space = gym.spaces.Dict(
            {k: gym.spaces.Box(-np.inf, np.inf, (v.shape[-1],), np.float32) for k, v in self._obs.items()}
        )
        self.observation_space = gym.spaces.Dict(
            {k: gym.spaces.Box(-np.inf, np.inf, (n, v.shape[-1]), np.float32) for k, v in self._obs.items()}
        )

    # -- construction ------------------------------------------------------------------------------------
    def _load_model(self) -> mujoco.MjModel:
        c = self.cfg.sim
        if c.decimation < 1 or c.dt <= 0:
            raise ValueError(f"sim.dt must be > 0 and sim.decimation >= 1, got {c.dt}, {c.decimation}")
        model = mujoco.MjModel.from_xml_path(str(self.robot.scene_path(self.cfg.terrain.type, self.motor)))
        cones = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
        if c.cone not in cones:
            raise ValueError(f"unknown sim.cone {c.cone!r}; valid: {list(cones)}")
        model.opt.timestep = c.dt
        model.opt.cone = cones[c.cone]
        model.opt.impratio = c.impratio
        model.opt.iterations = c.iterations
        model.opt.ls_iterations = c.ls_iterations
        model.opt.tolerance = c.tolerance
        return model

    def _pose_targets(self) -> dict[str, torch.Tensor]:
        """Target joint angles of the three joint-angle reward terms, computed once at start-up by the closed-form
        IK of the configured body-frame foot positions (paper eq. 6, ``omninet_gym.mdp.kinematics``)."""
        cfg = self.cfg.pose_targets or IKTargetsCfg.for_robot(self.robot.name)
        q = phase_pose_targets(self.robot, cfg)
        t = lambda v: torch.tensor(v, dtype=torch.float32, device=self.device)  # noqa: E731
        return {"aerial": t(q["aerial"]), "prelanding": t(q["pre_landing"]), "landing": t(q["landing"])}

    # -- gymnasium / rsl-rl API ----------------------------------------------------------------------------
    @single_threaded
    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[TensorDict, dict]:
        """Reset every env (optionally reseeding); returns (obs, extras)."""
        self._check_open()
        if seed is not None:
            self.gen.manual_seed(int(seed))
        self._reset_idx(torch.arange(self.num_envs, device=self.device))
        self._obs = self._compute_observations()
        return self._obs, {"log": {}}

    def get_observations(self) -> TensorDict:
        """The current observations (no stepping)."""
        assert self._obs is not None
        return self._obs

    @single_threaded
    def step(self, action: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, torch.Tensor, dict]:
        """Apply actions (N, 12) — a torch tensor, or a numpy array (converted) — for one policy step; reset finished
        envs; return the 5-tuple."""
        self._check_open()
        action = self._check_action(action)
        c = self.cfg
        self.last_action = self.action
        self.action = action.clamp(-c.actions.clip, c.actions.clip)
        targets = self.default_joint_pos + c.actions.scale * self.action
        if c.actions.clip_to_joint_limits:
            targets = torch.maximum(torch.minimum(targets, self.joint_range[:, 1]), self.joint_range[:, 0])
        delay = self.randomizer.delay_substeps if self.randomizer.uses_delay else None
        diverged = self.backend.step(targets, c.sim.decimation, delay)

        self.prev_joint_vel = self.state.joint_vel
        self.state = RobotState.from_sim(self.backend.state(), self.terrain)
        if diverged.any():  # garbage state of blown-up envs -> finite values until their reset this step
            self.state.scrub(diverged, self.robot.nominal_height)
        s = self.state
        self.episode_length_buf += 1
        self.common_step_counter += 1
        self.commands.resample_due(self.episode_length_buf)
        self.jump.update(
            foot_force_z=s.foot_force[..., 2].abs(),
            base_height=s.base_height,
            base_vel_z=s.base_lin_vel_w[:, 2],
            base_xy=s.base_pos[:, :2],
            height_cmd=self.commands.command[:, 3],
            is_jump_cmd=self.commands.is_jump,
            feet_z_body=s.foot_pos_b[..., 2].mean(dim=-1),
        )
        self._curriculum()

        terminated, truncated = self.termination_manager.compute(self, diverged)

        reward = self.reward_manager.compute(self)
        reward = torch.where(diverged, torch.zeros_like(reward), reward)

        log = touchdown_log(self.jump, self.commands.command[:, 3], self.commands.is_jump)
        done = terminated | truncated
        reset_ids = done.nonzero().squeeze(-1)
        if reset_ids.numel():
            log.update(self.reward_manager.episode_log(reset_ids, self.max_episode_length_s))
            log.update(episode_jump_log(self.jump, reset_ids))
            log.update(self.termination_manager.episode_log(reset_ids))
            self._reset_idx(reset_ids)
        n_div = int(diverged.sum())
        self.num_divergences += n_div
        log["Episode_Termination/sim_diverged"] = float(n_div)
        n_bad = int(self.reward_manager.last_non_finite)
        log["Rewards/non_finite"] = float(n_bad)
        if n_bad and not self._warned_non_finite:
            self._warned_non_finite = True
            warnings.warn(f"{n_bad} non-finite reward-term values this step, counted as 0 (per term so far: "
                          f"{self.reward_manager.non_finite}); logged as Rewards/non_finite", stacklevel=2)
        if self._has_schedules:
            log["Curriculum/command_scale"] = self.commands.scale
            log["Curriculum/takeoff_assist"] = assist_fraction(c.curriculum, self.common_step_counter)
        self._push()
        self._obs = self._compute_observations()
        extras = {"time_outs": truncated, "log": log, "diverged": diverged}
        return self._obs, reward, terminated, truncated, extras

    @single_threaded
    def set_commands(self, command: Any, env_ids: torch.Tensor | None = None) -> None:
        """Set [v_x, v_y, yaw_rate, height] for ``env_ids`` (all if None); see ``CommandManager.set``.

        Envs at the start of an episode (no step yet) get their whole history window refilled with the new frame,
        as a reset would have: otherwise the estimator's first 20 frames carry the command drawn at the reset."""
        ids = self.env_ids(env_ids)
        self.commands.set(command, ids)
        fresh = ids[self.episode_length_buf[ids] == 0]
        if fresh.numel():
            self.history.fill(fresh, self._policy_frame()[fresh])
        self._obs = self._compute_observations(push_history=False)

    def set_training_step(self, step: int) -> None:
        """Continue the training schedules (``CurriculumCfg``) at ``step`` policy steps per env, as a resumed run
        does; commands of episodes that start from now on are drawn at that step's scale."""
        if step < 0:
            raise ValueError(f"step must be >= 0, got {step}")
        self.common_step_counter = int(step)
        self.commands.scale = command_scale(self.cfg.curriculum, self.common_step_counter)

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """``render_mode="rgb_array"``: an RGB frame (480, 640, 3) of robot 0 (``omninet_gym.render``; needs an
        offscreen GL backend, ``MUJOCO_GL=egl`` or ``osmesa``); None without a render mode."""
        self._check_open()
        if self.render_mode is None:
            return None
        if self._renderer is None:

            self._renderer = FrameRenderer(self.model)
        return self._renderer.render(self.state, 0)

    def close(self) -> None:
        """Release the simulation backend (and renderer); later ``step`` / ``reset`` calls raise."""
        if self._closed:
            return
        self._closed = True
        if self._renderer is not None:
            self._renderer.close()
        self.backend.close()

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("this env is closed (env.close() released its simulation); make a new one")

    # -- internals -----------------------------------------------------------------------------------------
    def _check_action(self, action: Any) -> torch.Tensor:
        return check_action(action, self.num_envs, self.num_actions, self.device)

    def _curriculum(self) -> None:
        """Advance the training ramps (``omninet_gym.mdp.curriculum``): command scale and take-off assist."""
        c = self.cfg.curriculum
        self.commands.scale = command_scale(c, self.common_step_counter)
        frac = assist_fraction(c, self.common_step_counter)
        if frac <= 0:
            return
        lucky = torch.rand(self.num_envs, device=self.device, generator=self.gen) < frac
        ids = (self.jump.liftoff & self.commands.is_jump & lucky).nonzero().squeeze(-1)
        if ids.numel() == 0:
            return
        vel_xy, yaw_rate = assist_velocity(self.commands.command[ids], self.state.base_quat[ids])
        self.backend.set_base_velocity(ids, vel_xy, yaw_rate)
        self.num_assists += int(ids.numel())
        self._refresh_state(ids)

    def _push(self) -> None:
        r = self.cfg.randomization
        if not r.push:
            return
        interval = max(1, round(r.push_interval_s / self.step_dt))
        if self.common_step_counter % interval == 0:
            ids = torch.arange(self.num_envs, device=self.device)
            self.backend.set_base_velocity(ids, self.randomizer.push_velocity(self.num_envs))

    def _reset_idx(self, env_ids: torch.Tensor) -> None:
        """Start new episodes in ``env_ids``: state, commands, delays, buffers."""
        t = self.cfg.terrain
        spread = t.spawn_spread if t.type == "rough" else 0.0
        qpos, qvel, stand = self.randomizer.initial_state(env_ids, self.default_qpos, self.joint_range,
                                                          self._spawn_lift, spread)
        self.backend.reset(env_ids, qpos, qvel)
        self.randomizer.resample_episode(env_ids)
        self.commands.start_episodes(env_ids, stand)
        self.jump.reset(env_ids)
        self.episode_length_buf[env_ids] = 0
        self.spawn_xy[env_ids] = qpos[:, :2]
        self.xy_history.fill(env_ids, qpos[:, :2])
        action = torch.zeros(int(env_ids.numel()), 12, device=self.device)
        if stand is not None:  # a stand-pose start: the previous action is the one that holds the pose
            a = self.cfg.actions
            hold = ((qpos[:, 7:] - self.default_joint_pos) / a.scale).clamp(-a.clip, a.clip)
            action = torch.where(stand[:, None], hold, action)
        self.action[env_ids] = action
        self.last_action[env_ids] = action
        self._refresh_state(env_ids)
        frame = self._policy_frame()
        self.history.fill(env_ids, frame[env_ids])

    def _spawn_lift(self, qpos: torch.Tensor) -> torch.Tensor:
        """How far to move spawns ``qpos`` so their lowest foot is on the ground (``TerrainHeights.spawn_lift``)."""
        return self.terrain.spawn_lift(qpos, self.leg_kinematics.fk(qpos[:, 7:]), self.robot.foot_radius)

    def _refresh_state(self, env_ids: torch.Tensor) -> None:
        """Re-read the simulator state after a reset or a state write of ``env_ids``. One full read: a reset
        touches only its envs, so the others read back what they had (diverged envs were scrubbed, but they are
        always among the reset ones)."""
        self.state = RobotState.from_sim(self.backend.state(), self.terrain)
        pj = self.prev_joint_vel.clone()
        pj[env_ids] = self.state.joint_vel[env_ids]
        self.prev_joint_vel = pj

    def env_ids(self, env_ids: Any = None) -> torch.Tensor:
        """``env_ids`` as a long tensor on the env's device (:func:`omninet_gym.utils.checks.as_env_ids`)."""
        return as_env_ids(env_ids, self.num_envs, self.device)

    @single_threaded
    def write_state(self, env_ids: Any, qpos: torch.Tensor, qvel: torch.Tensor) -> TensorDict:
        """Put ``env_ids`` into a given physics state (qpos (n, 19), qvel (n, 18)) without starting a new episode;
        returns the refreshed observations (scripted starts, tests, replays)."""
        env_ids = self.env_ids(env_ids)
        qpos = torch.as_tensor(qpos, dtype=torch.float32, device=self.device).reshape(-1, self.model.nq)
        qvel = torch.as_tensor(qvel, dtype=torch.float32, device=self.device).reshape(-1, self.model.nv)
        if qpos.shape[0] != env_ids.numel() or qvel.shape[0] != env_ids.numel():
            raise ValueError(f"need one qpos ({self.model.nq}) and qvel ({self.model.nv}) row per env id")
        if not (torch.isfinite(qpos).all() and torch.isfinite(qvel).all()):
            raise ValueError("qpos and qvel must be finite (MuJoCo would silently replace a bad state)")
        self.backend.reset(env_ids, qpos, qvel)
        self._refresh_state(env_ids)
        self._obs = self._compute_observations(push_history=False)
        return self._obs

    def _policy_frame(self) -> torch.Tensor:
        return policy_obs(self.state, self.commands.command, self.action, self.default_joint_pos, self.cfg.observations)

    def _compute_observations(self, push_history: bool = True) -> TensorDict:
        frame = self._policy_frame()
        xy = self.state.base_pos[:, :2]
        if push_history:
            history = self.history.push(frame)
            self.xy_history.push(xy)
        else:  # same time step (a command or state write): the current frame changes, the window does not move
            history = self.history.replace_last(frame)
            self.xy_history.replace_last(xy)
        return TensorDict(
            {
                "policy": frame,
                "history": history,
                "estimator_target": estimator_target_of(self.cfg.observations.estimator_xy, self.state, self.spawn_xy,
                                                        self.xy_history.buf[:, 0]),
                "height_scan": self.height_scan(self.state, self.terrain),
            },
            batch_size=[self.num_envs],
            device=self.device,
        )

    # -- deployment ----------------------------------------------------------------------------------------
    def deployment_info(self) -> dict[str, Any]:
        """Everything a deployed policy needs to build its inputs and use its outputs (``omninet_gym.deployment``;
        written by export)."""
        return deployment_info(self.cfg, self.joint_range.tolist(), self.motor_limits, self.commands.ranges().tolist())
