"""Unitree Go2."""

from .robot import GO2

__all__ = ["GO2"]
