"""The stable import path of the rsl-rl-facing classes (``omninet_rl.rsl``): configs and checkpoints name them
as ``omninet_rl.adapter:EstimatorPPO`` / ``omninet_rl.adapter:EstimatorActorModel``, so this module re-exports
the package. New code imports from :mod:`omninet_rl.rsl`."""

from . import rsl
from .rsl import *  # noqa: F403

__all__ = rsl.__all__  # pyright: ignore[reportUnsupportedDunderAll]
