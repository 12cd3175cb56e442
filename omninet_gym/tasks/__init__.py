"""The declared tasks, mjlab-style: per task a base config (``jump/jump_env_cfg.py``, ``trot/trot_env_cfg.py``),
per robot a folder (``<task>/config/<robot>/``) with its env and -Play configs, its recipes and the registration
of its ids. Importing this package registers them all."""

from omninet_gym.tasks.jump.config import aliengo as _jump_aliengo  # noqa: F401  (registers its ids)
from omninet_gym.tasks.jump.config import go2 as _jump_go2  # noqa: F401
from omninet_gym.tasks.trot.config import aliengo as _trot_aliengo  # noqa: F401
from omninet_gym.tasks.trot.config import go2 as _trot_go2  # noqa: F401
