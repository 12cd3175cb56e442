"""The motor model: which torque a joint can deliver at which speed, read from the compiled MuJoCo model.

Two models are shipped (``omninet_robots.MOTORS``; one MJCF each, written by ``robots/make_models.py``):

* ``dcmotor`` (default): MuJoCo's ``<dcmotor>`` with position input. Below saturation it is the paper's PD law
  ``tau = kp (q* - q) - kd qdot`` (II-B-2); its voltage limit bounds the torque by the motor line
  ``tau_stall (1 - w / w_0)`` in the direction of motion and ``-tau_stall (1 + w / w_0)`` against it, both capped at
  ``+-tau_stall`` (a braking motor gives up to its stall torque). Rotor armature is part of the model.
* ``ideal``: a position servo clipped at ``+-tau_stall`` at any speed (no speed limit, no armature).

Everything that depends on the motor model (limits, the line, the motor-strength randomisation) is here.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import torch

_DC = int(mujoco.mjtGain.mjGAIN_DCMOTOR)
_AFFINE_BIAS = int(mujoco.mjtBias.mjBIAS_AFFINE)
# <dcmotor> gain parameters (MuJoCo 4): 0 resistance, 1 motor constant, 4 kp, 6 kd, 7 voltage limit
_R, _K, _KP, _KD, _VMAX = 0, 1, 4, 6, 7


@dataclass(frozen=True)
class MotorLimits:
    """Per-actuator limits of a compiled model, in policy joint order."""

    motor: str
    """``dcmotor`` or ``ideal``."""
    stall_torque: np.ndarray
    """(12,) peak torque tau_stall [N m]."""
    no_load_speed: np.ndarray
    """(12,) speed w_0 [rad/s] at which the available torque reaches zero (inf for ``ideal``)."""

    def torque_bounds(self, joint_vel: torch.Tensor, strength: torch.Tensor | float = 1.0
                      ) -> tuple[torch.Tensor, torch.Tensor]:
        """(lower, upper) torque the motors can deliver at ``joint_vel`` (..., 12), for a motor-strength factor."""
        t = torch.as_tensor(self.stall_torque, dtype=joint_vel.dtype, device=joint_vel.device) * strength
        w0 = torch.as_tensor(self.no_load_speed, dtype=joint_vel.dtype, device=joint_vel.device)
        ratio = joint_vel / w0
        return (-t * (1.0 + ratio)).clamp(-t, t), (t * (1.0 - ratio)).clamp(-t, t)

    def at_limit(self, joint_vel: torch.Tensor, torque: torch.Tensor, strength: torch.Tensor | float = 1.0,
                 tol: float = 0.01) -> torch.Tensor:
        """Bool (..., 12): the joint delivers (within ``tol`` of the stall torque) the most its motor allows."""
        lo, hi = self.torque_bounds(joint_vel, strength)
        margin = tol * torch.as_tensor(self.stall_torque, dtype=torque.dtype, device=torque.device)
        return (torque >= hi - margin) | (torque <= lo + margin)

    def to_dict(self) -> dict:
        """JSON form for the deployment contract (no-load speed ``null`` for an ideal servo)."""
        return {
            "model": self.motor,
            "stall_torque": [float(v) for v in self.stall_torque],
            "no_load_speed": [float(v) if np.isfinite(v) else None for v in self.no_load_speed],
            "torque_speed_line": "tau in [-t (1 + w / w0), t (1 - w / w0)] clipped to [-t, t]; t = stall_torque",
        }


def motor_of(model: mujoco.MjModel) -> str:
    """The motor model of a compiled omninet model (every actuator must use the same one)."""
    dc = np.asarray(model.actuator_gaintype) == _DC
    if dc.all():
        return "dcmotor"
    if not dc.any() and (np.asarray(model.actuator_biastype) == _AFFINE_BIAS).all():
        return "ideal"
    raise ValueError("the model mixes motor models or uses actuators omninet does not know (need <dcmotor> or "
                     "<position> on every joint)")


def motor_limits(model: mujoco.MjModel) -> MotorLimits:
    """Stall torque and no-load speed of every actuator of ``model``."""
    motor = motor_of(model)
    stall = np.abs(np.asarray(model.actuator_forcerange, dtype=np.float64)[:, 1]).copy()
    if motor == "dcmotor":
        g = np.asarray(model.actuator_gainprm, dtype=np.float64)
        w0 = g[:, _VMAX] / g[:, _K]  # back-EMF equals the voltage limit
    else:
        w0 = np.full(model.nu, np.inf)
    return MotorLimits(motor, stall, w0)


def apply_strength(model: mujoco.MjModel, field, factor: np.ndarray) -> None:
    """Scale every env's motors by ``factor`` (N, 12): the torque at a given tracking error and speed, and for
    ``dcmotor`` the whole torque-speed line with it (same no-load speed). ``field(name)`` is the backend's per-env
    model field (``SimBackend.model_field``); the caller commits them."""
    motor = motor_of(model)
    gain = field("actuator_gainprm")
    if motor == "ideal":
        bias = field("actuator_biasprm")
        gain[:, :, 0] = model.actuator_gainprm[None, :, 0] * factor
        bias[:, :, 1] = model.actuator_biasprm[None, :, 1] * factor
        bias[:, :, 2] = model.actuator_biasprm[None, :, 2] * factor
        return
    # dcmotor: torque = K (V - K w) / R for a commanded voltage V; PD gains x s and resistance / s scale every
    # torque by s (stall torque K V_max / R included), the no-load speed V_max / K stays
    gain[:, :, _KP] = model.actuator_gainprm[None, :, _KP] * factor
    gain[:, :, _KD] = model.actuator_gainprm[None, :, _KD] * factor
    gain[:, :, _R] = model.actuator_gainprm[None, :, _R] / factor
    force = field("actuator_forcerange")
    force[:, :, :] = model.actuator_forcerange[None, :, :] * factor[:, :, None]


__all__ = ["MotorLimits", "apply_strength", "motor_limits", "motor_of"]
