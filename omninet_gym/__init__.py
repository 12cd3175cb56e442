"""omninet_gym: batched MuJoCo envs for OmniNet quadruped jumping (``gym.make("OmniJump-Go2-v0", num_envs=N)``)."""

from .config import EnvCfg
from .env import OBS_GROUPS, OmniJumpEnv
from .jump import Phase
from .registry import TASK_IDS, make_env, register_all, task_id
from .tasks import make_cfg

register_all()

__all__ = ["OBS_GROUPS", "TASK_IDS", "EnvCfg", "OmniJumpEnv", "Phase", "make_cfg", "make_env", "task_id"]
