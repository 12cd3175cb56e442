# mujoco.batch (compiled): attributes type-check as Any, see typings/mujoco/__init__.pyi.
from typing import Any

def __getattr__(name: str) -> Any: ...
