"""The motor model: which torque a joint can deliver at which speed, read from the compiled MuJoCo model.

Three models are shipped (``omninet_robots.MOTORS``; one MJCF each, written by ``robots/make_models.py``). All three
are the paper's PD law ``tau = kp (q* - q) - kd qdot`` (II-B-2) below saturation; they differ in the torque a joint
can give at a speed ``w``. In the direction of motion the bound is

    ``min(Y1, S (1 - w / X2))``  (``0 <= w <= X2``),

with the peak torque ``Y1``, the line's stall-torque intercept ``S >= Y1`` and the no-load speed ``X2``; the curve
is flat at ``Y1`` up to the knee speed ``X1 = X2 (1 - Y1 / S)``. Against the motion (braking) the bound is
``min(Y1, S (1 + w / X2))``, i.e. the full peak ``Y1``.

* ``unitree``: the vendor's curve (Unitree's actuator model, docs/notes/sources.md): ``S = Y1 X2 / (X2 - X1)``, MuJoCo's
  ``<dcmotor>`` with the voltage line through (X1, Y1) and (X2, 0), its force range capped at Y1. The vendor's
  braking peak Y2 > Y1 is not expressible with a symmetric force range; braking is capped at Y1 (conservative).
* ``dcmotor``: the pure motor line, ``S = Y1`` (``X1 = 0``): from the URDF effort at rest to zero at the URDF
  velocity limit.
* ``ideal``: a position servo clipped at ``+-Y1`` at any speed (``X1 = X2 = inf``, no armature).

Everything that depends on the motor model (limits, the curve, the motor-strength randomisation) is here.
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
_FLAT_TOL = 1e-4
"""Relative gap between the line's stall intercept and the force cap above which a ``<dcmotor>`` has a flat region
(``unitree``) rather than being the pure line (``dcmotor``)."""


@dataclass(frozen=True)
class MotorLimits:
    """Per-actuator torque-speed curve of a compiled model, in policy joint order (module docstring)."""

    motor: str
    """``unitree``, ``dcmotor`` or ``ideal``."""
    peak_torque: np.ndarray
    """(12,) peak torque Y1 [N m]: the most the joint gives at any speed (the actuator's force range)."""
    stall_torque: np.ndarray
    """(12,) stall-torque intercept S [N m] of the motor line (= ``peak_torque`` for ``dcmotor`` and ``ideal``)."""
    no_load_speed: np.ndarray
    """(12,) speed X2 [rad/s] at which the available torque reaches zero (inf for ``ideal``)."""

    @property
    def knee_speed(self) -> np.ndarray:
        """(12,) speed X1 [rad/s] up to which the full peak torque is available (0 for ``dcmotor``, inf for
        ``ideal``)."""
        with np.errstate(invalid="ignore"):
            x1 = self.no_load_speed * (1.0 - self.peak_torque / self.stall_torque)
        return np.where(np.isfinite(self.no_load_speed), np.maximum(x1, 0.0), np.inf)

    def torque_bounds(self, joint_vel: torch.Tensor, strength: torch.Tensor | float = 1.0
                      ) -> tuple[torch.Tensor, torch.Tensor]:
        """(lower, upper) torque the motors can deliver at ``joint_vel``, for a motor-strength factor.

        Args:
            joint_vel: joint speeds [rad/s], shape (..., 12).
            strength: a factor on every torque of the curve (same speeds), scalar or broadcastable to (..., 12).

        Returns:
            Two tensors of the shape of ``joint_vel`` [N m].
        """
        like = {"dtype": joint_vel.dtype, "device": joint_vel.device}
        s = torch.as_tensor(self.stall_torque, **like) * strength
        cap = torch.as_tensor(self.peak_torque, **like) * strength
        ratio = joint_vel / torch.as_tensor(self.no_load_speed, **like)
        lo = torch.maximum(-s * (1.0 + ratio), -cap).clamp(max=cap)
        hi = torch.minimum(s * (1.0 - ratio), cap).clamp(min=-cap)
        return lo, hi

    def at_limit(self, joint_vel: torch.Tensor, torque: torch.Tensor, strength: torch.Tensor | float = 1.0,
                 tol: float = 0.01) -> torch.Tensor:
        """Bool (..., 12): the joint delivers (within ``tol`` of its peak torque) the most its motor allows."""
        lo, hi = self.torque_bounds(joint_vel, strength)
        margin = tol * torch.as_tensor(self.peak_torque, dtype=torque.dtype, device=torque.device)
        return (torque >= hi - margin) | (torque <= lo + margin)

    def to_dict(self) -> dict:
        """JSON form for the deployment contract: the curve per joint (``null`` where a speed is unbounded)."""

        def vec(v: np.ndarray) -> list[float | None]:
            return [float(x) if np.isfinite(x) else None for x in v]

        return {
            "model": self.motor,
            "curve": "|tau| <= Y1 for |w| <= X1, then linear to 0 at X2 in the direction of motion; braking "
                     "(torque against the motion) <= Y2",
            "X1": vec(self.knee_speed),
            "X2": vec(self.no_load_speed),
            "Y1": vec(self.peak_torque),
            "Y2": vec(self.peak_torque),
            "stall_torque": vec(self.stall_torque),
            "no_load_speed": vec(self.no_load_speed),
            "torque_speed_line": "tau in [max(-Y1, -S (1 + w / X2)), min(Y1, S (1 - w / X2))]; S = stall_torque",
        }


def motor_of(model: mujoco.MjModel) -> str:
    """The motor model of a compiled omninet model (every actuator must use the same one)."""
    dc = np.asarray(model.actuator_gaintype) == _DC
    if dc.all():
        g = np.asarray(model.actuator_gainprm, dtype=np.float64)
        cap = np.abs(np.asarray(model.actuator_forcerange, dtype=np.float64)[:, 1])
        flat = g[:, _K] * g[:, _VMAX] / g[:, _R] > cap * (1.0 + _FLAT_TOL)
        if flat.all():
            return "unitree"
        if not flat.any():
            return "dcmotor"
    elif not dc.any() and (np.asarray(model.actuator_biastype) == _AFFINE_BIAS).all():
        return "ideal"
    raise ValueError("the model mixes motor models or uses actuators omninet does not know (need <dcmotor> or "
                     "<position> on every joint)")


def motor_limits(model: mujoco.MjModel) -> MotorLimits:
    """The torque-speed curve of every actuator of ``model``."""
    motor = motor_of(model)
    peak = np.abs(np.asarray(model.actuator_forcerange, dtype=np.float64)[:, 1]).copy()
    if motor == "ideal":
        return MotorLimits(motor, peak, peak.copy(), np.full(model.nu, np.inf))
    g = np.asarray(model.actuator_gainprm, dtype=np.float64)
    w0 = g[:, _VMAX] / g[:, _K]  # back-EMF equals the voltage limit
    stall = peak.copy() if motor == "dcmotor" else g[:, _K] * g[:, _VMAX] / g[:, _R]
    return MotorLimits(motor, peak, stall, w0)


def apply_strength(model: mujoco.MjModel, field, factor: np.ndarray) -> None:
    """Scale every env's motors by ``factor`` (N, 12): the torque at a given tracking error and speed, and for
    ``unitree`` / ``dcmotor`` the whole torque-speed curve with it (same knee and no-load speeds). ``field(name)`` is
    the backend's per-env model field (``SimBackend.model_field``); the caller commits them."""
    motor = motor_of(model)
    gain = field("actuator_gainprm")
    if motor == "ideal":
        bias = field("actuator_biasprm")
        gain[:, :, 0] = model.actuator_gainprm[None, :, 0] * factor
        bias[:, :, 1] = model.actuator_biasprm[None, :, 1] * factor
        bias[:, :, 2] = model.actuator_biasprm[None, :, 2] * factor
        return
    # <dcmotor>: torque = K (V - K w) / R for a commanded voltage V; PD gains x s and resistance / s scale every
    # torque by s (the stall intercept K V_max / R and the cap included), the no-load speed V_max / K stays
    gain[:, :, _KP] = model.actuator_gainprm[None, :, _KP] * factor
    gain[:, :, _KD] = model.actuator_gainprm[None, :, _KD] * factor
    gain[:, :, _R] = model.actuator_gainprm[None, :, _R] / factor
    force = field("actuator_forcerange")
    force[:, :, :] = model.actuator_forcerange[None, :, :] * factor[:, :, None]


__all__ = ["MotorLimits", "apply_strength", "motor_limits", "motor_of"]
