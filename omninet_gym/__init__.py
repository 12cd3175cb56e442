"""omninet_gym: batched MuJoCo envs for OmniNet quadruped jumping (``gym.make("OmniJump-Go2-v0", num_envs=N)``).

Importing it registers every task id (``omninet_gym.tasks``) with gymnasium.
"""

from omninet_gym import tasks as _tasks  # noqa: F401  (registers the ids)
from omninet_gym.config import EnvCfg
from omninet_gym.env import OBS_GROUPS, OmniJumpEnv
from omninet_gym.factory import make_env
from omninet_gym.mdp.jump import Phase
from omninet_gym.registry import TASK_IDS, task_id
from omninet_gym.tasks.presets import make_cfg

__all__ = ["OBS_GROUPS", "TASK_IDS", "EnvCfg", "OmniJumpEnv", "Phase", "make_cfg", "make_env", "task_id"]
