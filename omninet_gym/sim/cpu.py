"""CPU backend: N MuJoCo simulations on a native thread pool through ``mujoco.batch.Batch``.

``Batch`` steps every env in one call with the GIL released and exposes live (N, ...) numpy views of the
state, so the env's per-step cost is a few vectorised copies (docs/notes/design.md has the measurements).
The PD law runs inside physics at every substep: the model's ``position`` actuators (kp, kv, force limits).
"""

from __future__ import annotations

import os
import warnings

import mujoco
import mujoco.batch
import numpy as np
import torch

from omninet_gym.sim.base import ModelIndex, SimBackend, SimState

_STAGE_NONE = mujoco.mjtStage.mjSTAGE_NONE.value
_STAGE_VEL = mujoco.mjtStage.mjSTAGE_VEL.value
_STAGE_ACC = mujoco.mjtStage.mjSTAGE_ACC.value
# warnings that mean the state is garbage (MuJoCo auto-resets the sim on a bad qacc)
_BAD_WARNINGS = [
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQACC),
]
_MAX_QVEL = 1e3


def available_threads() -> int:
    """CPUs this process may run on (container-aware)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class CpuBackend(SimBackend):
    """MuJoCo ``Batch`` backend; tensors it returns live on ``device`` (a copy at the boundary if not CPU)."""

    def __init__(self, model: mujoco.MjModel, num_envs: int, device: torch.device | str = "cpu", nthread: int = 0):
        self.model = model
        self.num_envs = int(num_envs)
        self.device = torch.device(device)
        self.index = ModelIndex.of(model)
        self.nthread = int(nthread) or available_threads()
        self._b = mujoco.batch.Batch(model, self.num_envs, self.nthread)
        b = self._b
        self._qpos = b.bind("qpos")
        self._qvel = b.bind("qvel")
        self._ctrl = b.bind("ctrl")
        self._sensordata = b.bind("sensordata")
        self._site_xpos = b.bind("site_xpos")
        self._actuator_force = b.bind("actuator_force")
        # zero-copy torch views of the live arrays (float64); output arrays are read-only, torch only reads them
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            self._t_sensor = torch.from_numpy(self._sensordata)
            self._t_site = torch.from_numpy(self._site_xpos)
            self._t_force = torch.from_numpy(self._actuator_force)
        self._t_qpos = torch.from_numpy(self._qpos)
        self._t_qvel = torch.from_numpy(self._qvel)
        self._foot_sites = torch.from_numpy(self.index.foot_site_ids)
        fadr = torch.from_numpy(self.index.foot_sensor_adr)
        self._foot_force_cols = (fadr[:, None] + torch.arange(1, 4)[None, :]).reshape(-1)
        badr = torch.from_numpy(self.index.body_sensor_adr)
        self._body_force_cols = (badr[:, None] + torch.arange(1, 4)[None, :]).reshape(-1)
        self._warn_seen = self._bad_warning_count()
        self._prev_targets = np.array(self._ctrl, copy=True)
        b.reset(None, 0)
        self._prev_targets[:] = self._ctrl

    # -- stepping ---------------------------------------------------------------------------------------
    def _bad_warning_count(self) -> np.ndarray:
        return self._b.warning[:, _BAD_WARNINGS, 1].sum(axis=1).astype(np.int64)

    def _call(self, fn, *args, **kwargs) -> np.ndarray:
        """Run a Batch call; return the ids MuJoCo raised an error for (they keep their old state)."""
        try:
            fn(*args, **kwargs)
        except mujoco.batch.SimulationError as e:
            return np.asarray(e.ids, dtype=np.int64)
        return np.zeros(0, dtype=np.int64)

    def step(self, targets: torch.Tensor, decimation: int, delay_substeps: torch.Tensor | None) -> torch.Tensor:
        new = targets.detach().to("cpu", torch.float64).numpy()
        failed: list[np.ndarray] = []
        done = 0
        if delay_substeps is not None:
            delay = delay_substeps.to("cpu").numpy()
            max_delay = min(int(delay.max(initial=0)), decimation)
            for k in range(max_delay):
                np.copyto(self._ctrl, np.where((delay > k)[:, None], self._prev_targets, new))
                failed.append(self._call(self._b.step, None, 1, _STAGE_NONE))
                done += 1
        self._ctrl[:] = new
        if decimation > done:
            failed.append(self._call(self._b.step, None, decimation - done, _STAGE_VEL))
        else:
            failed.append(self._call(self._b.forward, None, _STAGE_VEL))
        self._prev_targets[:] = new
        diverged = np.zeros(self.num_envs, dtype=bool)
        for ids in failed:
            diverged[ids] = True
        warn = self._bad_warning_count()
        diverged |= warn > self._warn_seen
        self._warn_seen = warn
        diverged |= ~np.isfinite(self._qpos).all(axis=1) | ~np.isfinite(self._qvel).all(axis=1)
        diverged |= np.abs(self._qvel).max(axis=1, initial=0.0) > _MAX_QVEL
        return torch.from_numpy(diverged).to(self.device)

    def reset(self, env_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        ids = env_ids.detach().to("cpu").numpy().astype(np.int64)
        if ids.size == 0:
            return
        self._call(self._b.reset, ids, 0, _STAGE_NONE)
        self._qpos[ids] = qpos.detach().to("cpu", torch.float64).numpy()
        self._qvel[ids] = qvel.detach().to("cpu", torch.float64).numpy()
        # hold the reset pose until the policy acts
        self._ctrl[ids] = self._qpos[ids, 7:]
        self._prev_targets[ids] = self._ctrl[ids]
        self._call(self._b.forward, ids, _STAGE_ACC)
        self._warn_seen = self._bad_warning_count()

    def set_base_velocity(self, env_ids: torch.Tensor, vel_xy: torch.Tensor, yaw_rate: torch.Tensor | None = None
                          ) -> None:
        ids = env_ids.detach().to("cpu").numpy().astype(np.int64)
        self._qvel[ids, :2] = vel_xy.detach().to("cpu", torch.float64).numpy()
        if yaw_rate is not None:  # free-joint angular velocity is in the body frame: [3:6] = (wx, wy, wz)
            self._qvel[ids, 5] = yaw_rate.detach().to("cpu", torch.float64).numpy()

    def state(self) -> SimState:
        dev, f32 = self.device, torch.float32
        sensor = self._t_sensor
        n = self.num_envs
        foot_force = sensor[:, self._foot_force_cols].reshape(n, 4, 3)
        body_force = sensor[:, self._body_force_cols].reshape(n, -1, 3).norm(dim=-1)
        return SimState(
            qpos=self._t_qpos.to(dev, f32, copy=True),
            qvel=self._t_qvel.to(dev, f32, copy=True),
            foot_pos=self._t_site[:, self._foot_sites].to(dev, f32),
            foot_force=foot_force.to(dev, f32),
            body_contact_force=body_force.to(dev, f32),
            joint_torque=self._t_force.to(dev, f32, copy=True),
        )

    # -- per-env model fields (domain randomisation) ---------------------------------------------------
    def model_field(self, name: str) -> np.ndarray:
        return self._b.expand(name)

    def commit_model_fields(self) -> None:
        self._b.set_const()

    def close(self) -> None:
        self._bound_views = None  # the Batch frees its threads and buffers when the backend is collected
