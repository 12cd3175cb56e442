"""The interface every simulation backend implements, so the env never sees MuJoCo's batching API.

A backend owns N independent copies of one MuJoCo model. Per policy step the env writes joint targets,
asks for ``decimation`` substeps, and reads the state below as float32 torch tensors on the env's device.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import mujoco
import numpy as np
import torch
from omninet_robots import FOOT_NAMES, JOINT_NAMES, LEGS
from omninet_robots.spec import JOINT_PARTS


@dataclass
class SimState:
    """Simulator outputs after a step, float32 on the env device (fresh tensors each step)."""

    qpos: torch.Tensor
    """(N, 19): base position, base quaternion (w, x, y, z), 12 joint angles."""
    qvel: torch.Tensor
    """(N, 18): base linear velocity (world), base angular velocity (body), 12 joint velocities."""
    foot_pos: torch.Tensor
    """(N, 4, 3): foot points in the world."""
    foot_force: torch.Tensor
    """(N, 4, 3): net contact force on each foot from the ground (world)."""
    body_contact_force: torch.Tensor
    """(N, 13): contact force norm of trunk, 4 hips, 4 thighs, 4 calves (in that order)."""
    joint_torque: torch.Tensor
    """(N, 12): actuator torques applied in the last substep."""


@dataclass(frozen=True)
class ModelIndex:
    """Where the things the env reads sit in the compiled model."""

    foot_site_ids: np.ndarray
    foot_sensor_adr: np.ndarray
    body_sensor_adr: np.ndarray
    base_body_id: int
    robot_geom_ids: np.ndarray
    foot_geom_ids: np.ndarray
    joint_range: np.ndarray

    @staticmethod
    def of(model: mujoco.MjModel) -> ModelIndex:
        """Look everything up by name and check the joint/actuator order is the policy order."""
        names = [model.joint(i).name for i in range(model.njnt)]
        if names[0] != "root" or tuple(names[1:]) != JOINT_NAMES:
            raise ValueError(f"model joints {names} are not the free joint followed by {JOINT_NAMES}")
        act_joints = tuple(model.joint(int(model.actuator_trnid[i, 0])).name for i in range(model.nu))
        if act_joints != JOINT_NAMES:
            raise ValueError(f"actuators drive {act_joints}, expected {JOINT_NAMES}")

        def sensor_adr(name: str) -> int:
            s = model.sensor(name)
            if int(s.dim[0]) != 4:
                raise ValueError(f"contact sensor {name} must give (found, force xyz)")
            return int(s.adr[0])

        foot_sensors = [sensor_adr(f"{f}_contact") for f in FOOT_NAMES]
        body_sensors = [sensor_adr("trunk_contact")]
        for part in JOINT_PARTS:
            body_sensors += [sensor_adr(f"{leg}_{part}_contact") for leg in LEGS]
        base = model.body("base").id
        robot_geoms = np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] != 0], dtype=np.int64)
        foot_geoms = np.array([model.geom(f).id for f in FOOT_NAMES], dtype=np.int64)
        return ModelIndex(
            foot_site_ids=np.array([model.site(f).id for f in FOOT_NAMES], dtype=np.int64),
            foot_sensor_adr=np.array(foot_sensors, dtype=np.int64),
            body_sensor_adr=np.array(body_sensors, dtype=np.int64),
            base_body_id=int(base),
            robot_geom_ids=robot_geoms,
            foot_geom_ids=foot_geoms,
            joint_range=model.jnt_range[1:].copy(),
        )


class SimBackend(abc.ABC):
    """N copies of a model stepped together. Implementations: ``cpu`` (MuJoCo batch), ``warp`` (GPU)."""

    num_envs: int
    model: mujoco.MjModel
    index: ModelIndex
    device: torch.device

    @abc.abstractmethod
    def step(self, targets: torch.Tensor, decimation: int, delay_substeps: torch.Tensor | None) -> torch.Tensor:
        """Apply joint targets (N, 12) for ``decimation`` substeps; envs with ``delay_substeps`` > 0 keep their
        previous targets for that many substeps first. Returns a bool (N,) mask of envs whose physics diverged
        (non-finite state or a MuJoCo instability warning) during the call."""

    @abc.abstractmethod
    def reset(self, env_ids: torch.Tensor, qpos: torch.Tensor, qvel: torch.Tensor) -> None:
        """Reset the given envs to the given state (qpos (n, 19), qvel (n, 18)) with zero warm-start."""

    @abc.abstractmethod
    def set_base_velocity(self, env_ids: torch.Tensor, vel_xy: torch.Tensor, yaw_rate: torch.Tensor | None = None
                          ) -> None:
        """Overwrite the planar base velocity (world, (n, 2)) of ``env_ids`` and, if given, the base angular velocity
        about its own z axis ((n,); a push, the take-off assist)."""

    @abc.abstractmethod
    def state(self) -> SimState:
        """The current state as fresh float32 tensors."""

    @abc.abstractmethod
    def model_field(self, name: str) -> np.ndarray:
        """Per-env values (N, ...) of an MjModel field, made per-env on first access; writes take effect after
        ``commit_model_fields``."""

    @abc.abstractmethod
    def commit_model_fields(self) -> None:
        """Recompute the model constants derived from fields written through ``model_field``."""

    def close(self) -> None:  # noqa: B027  (optional hook, a no-op by default)
        """Release native resources."""
