"""Unitree Aliengo."""

from .robot import ALIENGO

__all__ = ["ALIENGO"]
