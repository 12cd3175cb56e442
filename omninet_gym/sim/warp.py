"""Warp backend: N MuJoCo worlds stepped together by MuJoCo Warp, on a CUDA GPU or on Warp's CPU device.

Same model, options and PD as the CPU backend (the model's ``position`` actuators act inside physics at every
substep). State lives in Warp arrays that torch reads and writes in place (``wp.to_torch``, no host copies on
CUDA). On CUDA one control step (all substeps, the actuation-delay select and the kinematics at the new state)
is captured once as a CUDA graph and replayed. Warp computes in float32 (CPU MuJoCo: float64); the measured
agreement with the CPU backend is in docs/installation.md.

Not imported unless ``backend="warp"`` is asked for: ``pip install omninet[warp]`` provides mujoco-warp and warp-lang.
"""

import contextlib
import warnings
from collections.abc import Iterator

import mujoco
import mujoco_warp as mjw
import numpy as np
import torch
import warp as wp

from omninet_gym.sim.base import ModelIndex, SimBackend, SimState

# no "Module ... load" line per kernel module (the env loads ~100); a stricter level set by the user is kept
wp.config.log_level = max(wp.config.log_level, wp.LOG_WARNING)

_MAX_QVEL = 1e3
"""A world whose |qvel| exceeds this (rad/s, m/s) has blown up (same bound as the CPU backend)."""
_WORLD_OVERFLOW = int(mjw.OverflowType.NEFC | mjw.OverflowType.NJMAX_NNZ)
"""Per-world overflow bits: constraint rows were dropped, so the world's physics is wrong from here on."""
_POOL_OVERFLOW = int(mjw.OverflowType.BROADPHASE | mjw.OverflowType.NARROWPHASE)
"""Overflow bits of the shared contact pool (set in every world: the culprit is unknown)."""
_OVERFLOW_CHECK_EVERY = 100
"""Steps between host reads of the contact-pool overflow flag (a device sync on CUDA)."""
_INERTIAL_FIELDS = ("body_mass", "body_inertia", "body_ipos", "body_iquat")
_DERIVED_FIELDS = ("body_subtreemass", "dof_invweight0", "body_invweight0", "actuator_acc0")
"""Constants ``set_const`` derives from the inertial fields; made per-world with them so each world keeps its own."""


@wp.kernel
def _select_ctrl(
    # Warp's kernel annotations are calls (its own type syntax), which pyright cannot read as types
    k: int,
    delay_in: wp.array(dtype=wp.int32),  # pyright: ignore[reportInvalidTypeForm]
    prev_in: wp.array2d(dtype=wp.float32),  # pyright: ignore[reportInvalidTypeForm]
    next_in: wp.array2d(dtype=wp.float32),  # pyright: ignore[reportInvalidTypeForm]
    ctrl_out: wp.array2d(dtype=wp.float32),  # pyright: ignore[reportInvalidTypeForm]
):
    """Substep ``k`` control: the previous targets while the world's actuation delay lasts, then the new ones."""
    w, i = wp.tid()  # pyright: ignore  (a 2-D launch: tid() is a pair; its stub is a union of tuple sizes)
    if delay_in[w] > k:
        ctrl_out[w, i] = prev_in[w, i]
    else:
        ctrl_out[w, i] = next_in[w, i]


def _rows_per_contact(model: mujoco.MjModel) -> int:
    """Constraint rows of the largest contact dimension under the model's friction cone."""
    condim = int(model.geom_condim.max(initial=3))
    if model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL:
        return max(1, 2 * (condim - 1))
    return condim


class WarpBackend(SimBackend):
    """MuJoCo Warp backend; ``device`` is the torch device of the env (``cuda[:i]`` or ``cpu``)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        num_envs: int,
        device: torch.device | str = "cpu",
        nthread: int = 0,
        nconmax: int = 24,
        max_contacts_per_world: int = 40,
        use_graph: bool | None = None,
    ):
        """``nconmax``: contacts per world in the shared pool (worlds may exceed it as long as the pool holds);
        ``max_contacts_per_world`` sizes the per-world constraint rows (``njmax``); ``use_graph``: capture CUDA
        graphs (default: on CUDA). ``nthread`` is ignored (Warp's CPU device runs kernels on one thread)."""
        del nthread
        if int(nconmax) < 1:
            raise ValueError(f"nconmax must be a positive number of contacts per world, got {nconmax}")
        self.model = model
        self.num_envs = int(num_envs)
        self.device = torch.device(device)
        self.index = ModelIndex.of(model)
        tdev = self.device
        if tdev.type == "cuda" and tdev.index is None:
            tdev = torch.device("cuda", torch.cuda.current_device())
        self._tdev = tdev
        self._wdev = wp.get_device(str(tdev)) if tdev.type == "cuda" else wp.get_device("cpu")
        self._cuda = self._wdev.is_cuda
        self._use_graph = self._cuda if use_graph is None else bool(use_graph and self._cuda)
        self._graphs: dict[int, wp.Graph] = {}
        self._graph_failed = False
        if self._cuda:
            self._tstream = torch.cuda.Stream(device=tdev)
            self._wstream = wp.stream_from_torch(self._tstream)
        n, nu = self.num_envs, model.nu
        # constraint rows: contacts, one frictionloss row per dof, joint limits
        self.njmax = max_contacts_per_world * _rows_per_contact(model) + 2 * model.nv
        with wp.ScopedDevice(self._wdev):
            self._m = mjw.put_model(model)
            self._d = mjw.make_data(model, nworld=n, nconmax=nconmax, njmax=self.njmax)
            self._new = wp.zeros((n, nu), dtype=wp.float32)
            self._prev = wp.zeros((n, nu), dtype=wp.float32)
            self._delay = wp.zeros(n, dtype=wp.int32)
            self._mask = wp.zeros(n, dtype=wp.bool)
        d = self._d
        # zero-copy torch views of the live Warp arrays
        self._qpos = wp.to_torch(d.qpos)
        self._qvel = wp.to_torch(d.qvel)
        self._ctrl = wp.to_torch(d.ctrl)
        self._sensordata = wp.to_torch(d.sensordata)
        self._site_xpos = wp.to_torch(d.site_xpos)
        self._actuator_force = wp.to_torch(d.actuator_force)
        self._overflow = wp.to_torch(d.overflow)
        self._t_new = wp.to_torch(self._new)
        self._t_prev = wp.to_torch(self._prev)
        self._t_delay = wp.to_torch(self._delay)
        self._t_mask = wp.to_torch(self._mask)
        dev = self._tdev
        self._foot_sites = torch.as_tensor(self.index.foot_site_ids, device=dev)
        fadr = torch.as_tensor(self.index.foot_sensor_adr, device=dev)
        self._foot_force_cols = (fadr[:, None] + torch.arange(1, 4, device=dev)[None, :]).reshape(-1)
        badr = torch.as_tensor(self.index.body_sensor_adr, device=dev)
        self._body_force_cols = (badr[:, None] + torch.arange(1, 4, device=dev)[None, :]).reshape(-1)
        self._fields: dict[str, np.ndarray] = {}
        self._dirty: set[str] = set()
        self._pool_overflow = torch.zeros((), dtype=torch.bool, device=dev)
        self._steps = 0
        with self._on_device():
            mjw.reset_data(self._m, d)
            mjw.forward(self._m, d)
        self._t_prev.copy_(self._ctrl)

    # -- device plumbing ------------------------------------------------------------------------------
    @contextlib.contextmanager
    def _on_device(self) -> Iterator[None]:
        """Run Warp work on this backend's device; on CUDA on a side stream ordered after and before the caller's."""
        if not self._cuda:
            with wp.ScopedDevice(self._wdev):
                yield
            return
        caller = torch.cuda.current_stream(self._tdev)
        self._tstream.wait_stream(caller)
        with wp.ScopedDevice(self._wdev), wp.ScopedStream(self._wstream):
            yield
        caller.wait_stream(self._tstream)

    def _control_step(self, decimation: int) -> None:
        """``decimation`` substeps (delayed worlds keep their previous targets first), then kinematics at the new
        state so that site positions describe it (as the CPU backend's mjSTAGE_VEL)."""
        m, d, n, nu = self._m, self._d, self.num_envs, self.model.nu
        for k in range(decimation):
            wp.launch(_select_ctrl, dim=(n, nu), inputs=[k, self._delay, self._prev, self._new], outputs=[d.ctrl])
            mjw.step(m, d)
        wp.copy(d.ctrl, self._new)
        mjw.kinematics(m, d)

    def _run_control_step(self, decimation: int) -> None:
        if not (self._use_graph and not self._graph_failed):
            self._control_step(decimation)
            return
        graph = self._graphs.get(decimation)
        if graph is None:
            try:
                with wp.ScopedCapture(device=self._wdev, stream=self._wstream) as cap:
                    self._control_step(decimation)
            except Exception as e:  # capture is an optimisation: fall back to eager launches
                warnings.warn(f"CUDA graph capture failed ({e}); stepping without graphs", RuntimeWarning, stacklevel=3)
                self._graph_failed = True
                self._control_step(decimation)
                return
            if cap.graph is None:
                raise RuntimeError("CUDA graph capture produced no graph")
            graph = self._graphs[decimation] = cap.graph
        wp.capture_launch(graph, stream=self._wstream)

    # -- stepping ---------------------------------------------------------------------------------------
    def step(self, targets: torch.Tensor, decimation: int, delay_substeps: torch.Tensor | None) -> torch.Tensor:
        self._sync_model()
        self._t_new.copy_(targets.detach().to(self._tdev, torch.float32))
        if delay_substeps is None:
            self._t_delay.zero_()
        else:
            self._t_delay.copy_(delay_substeps.detach().to(self._tdev).clamp(0, decimation))
        with self._on_device():
            self._run_control_step(int(decimation))
        self._t_prev.copy_(self._t_new)
        qpos, qvel = self._qpos, self._qvel
        diverged = ~torch.isfinite(qpos).all(dim=1) | ~torch.isfinite(qvel).all(dim=1)
        diverged |= qvel.abs().amax(dim=1) > _MAX_QVEL
        overflow = self._overflow
        diverged |= (overflow & _WORLD_OVERFLOW) != 0
        self._pool_overflow |= ((overflow & _POOL_OVERFLOW) != 0).any()
        overflow.zero_()
        self._steps += 1
        if self._steps % _OVERFLOW_CHECK_EVERY == 0 and bool(self._pool_overflow):
            warnings.warn(
                f"MuJoCo Warp contact pool overflowed (nconmax={self._d.naconmax // self.num_envs} per world): "
                "contacts were dropped; raise EnvCfg.sim.warp_nconmax (--env.sim.warp_nconmax N)",
                RuntimeWarning,
                stacklevel=2,
            )
            self._pool_overflow.zero_()
        return diverged.to(self.device)

    def reset(self, env_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        ids = env_ids.detach().to(self._tdev).long().reshape(-1)
        if ids.numel() == 0:
            return
        self._sync_model()
        self._t_mask.zero_()
        self._t_mask[ids] = True
        with self._on_device():
            mjw.reset_data(self._m, self._d, reset=self._mask)
        q = qpos.detach().to(self._tdev, torch.float32)
        self._qpos[ids] = q
        self._qvel[ids] = qvel.detach().to(self._tdev, torch.float32)
        # hold the reset pose until the policy acts
        self._ctrl[ids] = q[:, 7:]
        self._t_prev[ids] = q[:, 7:]
        # mj_forward has no per-world mask: it recomputes every world, which only refreshes the derived fields of
        # the others (their state and warm start are untouched; their next step recomputes them anyway)
        with self._on_device():
            mjw.forward(self._m, self._d)

    def set_base_velocity(self, env_ids: torch.Tensor, vel_xy: torch.Tensor, yaw_rate: torch.Tensor | None = None
                          ) -> None:
        ids = env_ids.detach().to(self._tdev).long().reshape(-1)
        self._qvel[ids, :2] = vel_xy.detach().to(self._tdev, torch.float32)
        if yaw_rate is not None:  # free-joint angular velocity is in the body frame: [3:6] = (wx, wy, wz)
            self._qvel[ids, 5] = yaw_rate.detach().to(self._tdev, torch.float32)

    def state(self) -> SimState:
        dev, n = self.device, self.num_envs
        sensor = self._sensordata
        foot_force = sensor[:, self._foot_force_cols].reshape(n, 4, 3)
        body_force = sensor[:, self._body_force_cols].reshape(n, -1, 3).norm(dim=-1)
        return SimState(
            qpos=self._qpos.clone().to(dev),
            qvel=self._qvel.clone().to(dev),
            foot_pos=self._site_xpos[:, self._foot_sites].to(dev),
            foot_force=foot_force.to(dev),
            body_contact_force=body_force.to(dev),
            joint_torque=self._actuator_force.clone().to(dev),
        )

    # -- per-env model fields (domain randomisation) ---------------------------------------------------
    def model_field(self, name: str) -> np.ndarray:
        """A host array (N, ...) of the field, float64; it is uploaded to the device at the next
        ``commit_model_fields``, ``step`` or ``reset`` (call ``model_field`` again before writing it later)."""
        if name not in self._fields:
            if not hasattr(self._m, name) or not isinstance(getattr(self._m, name), wp.array):
                raise ValueError(f"{name!r} is not a MuJoCo Warp model array")
            value = np.asarray(getattr(self.model, name), dtype=np.float64)
            self._fields[name] = np.broadcast_to(value, (self.num_envs, *value.shape)).copy()
        self._dirty.add(name)
        return self._fields[name]

    def _per_world(self, name: str, values: np.ndarray) -> None:
        """Write (N, ...) values into the Warp model field ``name``, allocating it per-world the first time."""
        old = getattr(self._m, name)
        host = values.astype(np.float32)
        if old.shape[0] == self.num_envs:
            old.assign(host)
            return
        with wp.ScopedDevice(self._wdev):
            setattr(self._m, name, wp.array(host, dtype=old.dtype, shape=(self.num_envs, *old.shape[1:])))
        self._graphs.clear()  # captured graphs hold the old array

    def _sync_model(self) -> None:
        for name in sorted(self._dirty):
            self._per_world(name, self._fields[name])
        self._dirty.clear()

    def commit_model_fields(self) -> None:
        self._sync_model()
        if any(name in self._fields for name in _INERTIAL_FIELDS):
            for name in _DERIVED_FIELDS:
                arr = getattr(self._m, name)
                if arr.shape[0] != self.num_envs:
                    tiled = np.broadcast_to(arr.numpy(), (self.num_envs, *arr.numpy().shape[1:]))
                    self._per_world(name, np.ascontiguousarray(tiled))
        with self._on_device():
            mjw.set_const(self._m, self._d)

    def warp_model_field(self, name: str) -> np.ndarray:
        """The device values of a Warp model field as a host array (tests, debugging)."""
        return getattr(self._m, name).numpy()

    def close(self) -> None:
        self._graphs.clear()
