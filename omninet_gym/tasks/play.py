"""What every -Play variant shares: hour-long episodes, no randomisation, commands held as set."""

from __future__ import annotations

from omninet_gym.config import DomainRandCfg, TerminationsCfg

HELD = 1e9
"""Command resampling period [s] of the -Play variants: commands stay as set."""


def play_terminations() -> TerminationsCfg:
    """Hour-long episodes."""
    return TerminationsCfg(episode_length_s=3600.0)


def play_randomization() -> DomainRandCfg:
    """No Table II randomisation and no initial-state noise: every robot of a -Play env is the same."""
    return DomainRandCfg(payload=False, friction=False, com_shift=False, motor_strength=False, actuation_delay=False,
                         joint_friction=False, push=False, init_joint_scale=(1.0, 1.0), init_base_velocity=0.0)
