"""Jump bookkeeping: filtered foot contacts, phases, apex, aerial time and the success rule (paper eq. 5).

One ``JumpTracker.update`` per policy step, after physics, in this order (docs/notes/sources.md §S12):

1. raw contact: the vertical contact force on a foot exceeds ``contact_force``; filtered contact is the OR
   of this step and the previous one (a foot must be free for two steps to count as airborne);
2. ``settled`` latches once all four feet are down after a reset (a spawn drop is not a jump);
3. ``mid_air``: no foot in filtered contact; ``in_flight`` latches when the robot is mid-air after settling;
4. ``touchdown`` is the first step with contact after a flight: the apex of that flight is judged there;
5. success: |apex - h_cmd| < tolerance at touch-down, for jump commands only; ``jumped``: the flight rose at least
   ``MIN_RISE`` above its lift-off height (the evaluation's rule for a jump; a lower one is a shuffle of the feet);
6. on the step after touch-down the apex resets to the nominal standing height and a new jump can start
   (so on the touch-down step itself ``apex`` is still that flight's apex, for rewards and evaluation).

Heights are base heights above the ground under the base.
"""

from __future__ import annotations

import enum

import torch

from omninet_gym.config import JumpCfg

NO_TUCK = -1.0
"""``JumpTracker.tuck`` outside a flight: below any foot height a leg reaches [m]."""


class Phase(enum.IntEnum):
    """Jump phase of an env (paper Fig. 7 colours: standing, take-off, flight, landing)."""

    STANCE = 0
    """On the ground, not taking off or landing."""
    TAKEOFF = 1
    """On the ground, base moving up fast: pushing off."""
    FLIGHT_ASCENDING = 2
    """All feet off the ground, base rising (the aerial pose term's phase)."""
    FLIGHT_DESCENDING = 3
    """All feet off the ground, base falling: the pre-landing phase."""
    LANDING = 4
    """Touch-down and the ``landing_window_s`` after it."""


FROM_STAND_S = 0.4
"""A jump taken at least this long [s] after the last jump landed is a jump from a stand (a hop's stance:
~0.1-0.25 s): ``jump_from_stand`` pays it, the ``from_stand_apex_error`` log follows it."""

MIN_RISE = 0.02
"""A flight is a jump when its apex is at least this far [m] above its lift-off height (the evaluation's rule,
``omninet_rl.evaluation.metrics.find_jumps``): a stand's feet often leave the ground together for a step or two
while the base does not rise."""


class JumpTracker:
    """Per-env jump state, updated once per policy step."""

    def __init__(self, cfg: JumpCfg, num_envs: int, step_dt: float, nominal_height: float, device: torch.device):
        self.cfg = cfg
        self.step_dt = step_dt
        self.nominal_height = nominal_height
        n = num_envs
        z = lambda dtype=torch.bool: torch.zeros(n, dtype=dtype, device=device)  # noqa: E731
        self.contact = torch.zeros(n, 4, dtype=torch.bool, device=device)
        """Raw foot contact this step."""
        self.contact_filt = torch.zeros(n, 4, dtype=torch.bool, device=device)
        """Foot contact OR'ed with the previous step."""
        self.settled = z()
        self.in_flight = z()
        """A flight has started since the last touch-down."""
        self.mid_air = z()
        self.touchdown = z()
        """True on the touch-down step of a flight."""
        self.liftoff = z()
        """True on the first airborne step of a flight."""
        self.success = z()
        """True on a touch-down step whose apex is within tolerance of the command."""
        self.jumped = z()
        """True on a touch-down step whose flight rose at least ``MIN_RISE`` above its lift-off height."""
        self.liftoff_height = torch.full((n,), nominal_height, device=device)
        """Base height on the last step with a foot on the ground (in a flight: where it lifted off)."""
        self.apex = torch.full((n,), nominal_height, device=device)
        """Highest base height of the current flight (nominal height on the ground)."""
        self.air_time = torch.zeros(n, device=device)
        """Seconds since the current flight started (0 on the ground)."""
        self.since_touchdown = torch.full((n,), 1e6, device=device)
        """Seconds since the last touch-down."""
        self.since_landing = torch.zeros(n, device=device)
        """Seconds since the last jump (``jumped``) touched down, or since the episode's start; flights that do not
        rise (shuffles) do not restart it."""
        self.wait_time = torch.zeros(n, device=device)
        """Seconds of the current jump command without a jump: since the last jump (``jumped``) touched down or the
        command became a jump command, whichever is later; 0 on stand commands."""
        self.stance_time = torch.zeros(n, device=device)
        """``since_landing`` at the current/last flight's lift-off: a jump from a stand follows a long stance, a
        hop a short one."""
        self.phase = torch.zeros(n, dtype=torch.long, device=device)
        self.takeoff_xy = torch.zeros(n, 2, device=device)
        """Base position where the current/last flight started (world)."""
        self.jump_displacement = torch.zeros(n, 2, device=device)
        """World (x, y) base displacement of the last completed flight."""
        self.num_jumps = torch.zeros(n, dtype=torch.long, device=device)
        """Jumps (``jumped``: shuffles of the feet do not count) that landed on jump commands this episode."""
        self.num_success = torch.zeros(n, dtype=torch.long, device=device)
        """Successful jumps this episode."""
        self.feet_air_time = torch.zeros(n, 4, device=device)
        """Seconds each foot has been off the ground (filtered contact)."""
        self.feet_air_time_at_contact = torch.zeros(n, 4, device=device)
        """On a foot's first contact step: how long it was in the air; 0 otherwise (the gait reward's input)."""
        self.tuck = torch.full((n,), NO_TUCK, device=device)
        """Highest mean foot height in the body frame [m] of the current flight (``NO_TUCK`` on the ground): how far
        the legs were drawn up; kept on the touch-down step like ``apex`` (``evaluate``'s min_feet_height_body)."""

    def reset(self, env_ids: torch.Tensor) -> None:
        """Forget all jump state of ``env_ids`` (episode start)."""
        for t in (
            self.contact,
            self.contact_filt,
            self.settled,
            self.in_flight,
            self.mid_air,
            self.touchdown,
            self.success,
            self.jumped,
        ):
            t[env_ids] = False
        self.apex[env_ids] = self.nominal_height
        self.tuck[env_ids] = NO_TUCK
        self.air_time[env_ids] = 0.0
        self.since_touchdown[env_ids] = 1e6
        self.liftoff_height[env_ids] = self.nominal_height
        self.since_landing[env_ids] = 0.0
        self.wait_time[env_ids] = 0.0
        self.stance_time[env_ids] = 0.0
        self.phase[env_ids] = Phase.STANCE
        self.jump_displacement[env_ids] = 0.0
        self.num_jumps[env_ids] = 0
        self.num_success[env_ids] = 0
        self.feet_air_time[env_ids] = 0.0
        self.feet_air_time_at_contact[env_ids] = 0.0

    def update(
        self,
        foot_force_z: torch.Tensor,
        base_height: torch.Tensor,
        base_vel_z: torch.Tensor,
        base_xy: torch.Tensor,
        height_cmd: torch.Tensor,
        is_jump_cmd: torch.Tensor,
        feet_z_body: torch.Tensor | None = None,
    ) -> None:
        """Advance one policy step. ``foot_force_z`` (N, 4) vertical contact force magnitudes, the others (N,);
        ``feet_z_body`` the mean foot height in the body frame (N,), for ``tuck`` (left at ``NO_TUCK`` without)."""
        c = self.cfg
        # the previous touch-down closed its flight (kept until now so rewards could read its apex)
        closed = self.touchdown
        self.in_flight = self.in_flight & ~closed
        self.apex = torch.where(closed, torch.full_like(self.apex, self.nominal_height), self.apex)
        self.tuck = torch.where(closed, torch.full_like(self.tuck, NO_TUCK), self.tuck)
        self.air_time = torch.where(closed, 0.0, self.air_time)
        contact = foot_force_z > c.contact_force
        self.contact_filt = contact | self.contact
        self.contact = contact
        any_contact = self.contact_filt.any(dim=1)
        self.settled |= self.contact_filt.all(dim=1)
        self.mid_air = ~any_contact
        starting = self.mid_air & self.settled & ~self.in_flight
        self.liftoff = starting
        self.stance_time = torch.where(starting, self.since_landing, self.stance_time)
        self.takeoff_xy = torch.where(starting[:, None], base_xy, self.takeoff_xy)
        self.in_flight |= self.mid_air & self.settled
        self.touchdown = self.in_flight & any_contact
        flying = self.in_flight & self.mid_air
        self.apex = torch.where(flying, torch.maximum(self.apex, base_height), self.apex)
        if feet_z_body is not None:
            self.tuck = torch.where(flying, torch.maximum(self.tuck, feet_z_body), self.tuck)
        self.air_time = torch.where(flying, self.air_time + self.step_dt, self.air_time)
        td = self.touchdown
        self.jumped = td & (self.apex >= self.liftoff_height + MIN_RISE)
        self.since_landing = torch.where(self.jumped, 0.0, self.since_landing + self.step_dt)
        self.wait_time = torch.where(is_jump_cmd & ~self.jumped, self.wait_time + self.step_dt, 0.0)
        self.liftoff_height = torch.where(any_contact, base_height, self.liftoff_height)
        self.success = td & is_jump_cmd & ((self.apex - height_cmd).abs() < c.success_tolerance)
        self.num_jumps += (self.jumped & is_jump_cmd).long()
        self.num_success += self.success.long()
        self.jump_displacement = torch.where(td[:, None], base_xy - self.takeoff_xy, self.jump_displacement)
        self.since_touchdown = torch.where(td, 0.0, self.since_touchdown + self.step_dt)
        # per-foot air time (the trot task's gait term)
        foot_down = self.contact_filt
        first = (self.feet_air_time > 0) & foot_down
        air = self.feet_air_time + self.step_dt
        self.feet_air_time_at_contact = torch.where(first, air, torch.zeros_like(air))
        self.feet_air_time = torch.where(foot_down, torch.zeros_like(air), air)
        # phases
        phase = torch.full_like(self.phase, int(Phase.STANCE))
        phase = torch.where(any_contact & (base_vel_z > c.takeoff_velocity), int(Phase.TAKEOFF), phase)
        phase = torch.where(any_contact & (self.since_touchdown < c.landing_window_s - 1e-6), int(Phase.LANDING), phase)
        phase = torch.where(self.mid_air & (base_vel_z >= 0), int(Phase.FLIGHT_ASCENDING), phase)
        phase = torch.where(self.mid_air & (base_vel_z < 0), int(Phase.FLIGHT_DESCENDING), phase)
        self.phase = phase

    def phase_mask(self, *phases: Phase) -> torch.Tensor:
        """(N,) bool: the env is in one of ``phases``."""
        mask = torch.zeros_like(self.mid_air)
        for p in phases:
            mask |= self.phase == int(p)
        return mask


def touchdown_log(jump: JumpTracker, height_cmd: torch.Tensor, is_jump_cmd: torch.Tensor) -> dict[str, float]:
    """TensorBoard scalars of the jumps (``JumpTracker.jumped``, the evaluation's rule: shuffles of the feet do not
    count) that landed on jump commands this step (``Jump/success_rate``, ``apex_error``, ``apex``, ``aerial_time``:
    means over those envs; ``from_stand_apex_error`` over the jumps taken at least ``FROM_STAND_S`` after the last
    one landed, when one landed: those ``jump_from_stand`` pays); empty when none landed."""
    td = jump.touchdown & jump.jumped & is_jump_cmd
    from_stand = td & (jump.stance_time >= FROM_STAND_S)
    error = (jump.apex - height_cmd).abs()
    zero = torch.zeros((), device=td.device)
    # one host transfer for all of them (a GPU env logs every step)
    n, n_stand, success, err, apex, air, err_stand = torch.stack([
        td.sum(), from_stand.sum(), (jump.success & td).sum(), torch.where(td, error, zero).sum(),
        torch.where(td, jump.apex, zero).sum(), torch.where(td, jump.air_time, zero).sum(),
        torch.where(from_stand, error, zero).sum()]).tolist()
    if n == 0:
        return {}
    log = {"Jump/success_rate": success / n, "Jump/apex_error": err / n, "Jump/apex": apex / n,
           "Jump/aerial_time": air / n}
    if n_stand > 0:
        log["Jump/from_stand_apex_error"] = err_stand / n_stand
    return log


def episode_jump_log(jump: JumpTracker, env_ids: torch.Tensor) -> dict[str, float]:
    """``Jump/episode_success_rate`` of the episodes of ``env_ids`` ending now (successes / jumps), if any jumped."""
    jumps = jump.num_jumps[env_ids].sum()
    return {"Jump/episode_success_rate": float(jump.num_success[env_ids].sum() / jumps)} if jumps > 0 else {}
