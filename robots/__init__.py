"""Robot models shipped with omninet (installed as the package ``omninet_robots``)."""

from .aliengo import ALIENGO
from .go2 import GO2
from .spec import FOOT_NAMES, JOINT_NAMES, LEGS, MOTORS, SDK_ORDER, RobotSpec, check_motor

ROBOTS: dict[str, RobotSpec] = {"go2": GO2, "aliengo": ALIENGO}
"""All robots by name."""


def get_robot(name: str) -> RobotSpec:
    """Look a robot up by name, with an error listing the valid names."""
    try:
        return ROBOTS[name.lower()]
    except KeyError:
        raise ValueError(f"unknown robot {name!r}; valid robots: {sorted(ROBOTS)}") from None


__all__ = ["ALIENGO", "FOOT_NAMES", "GO2", "JOINT_NAMES", "LEGS", "MOTORS", "ROBOTS", "SDK_ORDER",
           "RobotSpec", "check_motor", "get_robot"]
