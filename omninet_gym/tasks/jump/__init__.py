"""The jump task (paper Sec. III-A): ``jump_env_cfg`` is its base config, ``recipes`` its training recipes,
``config/<robot>`` each robot's configs and registered ids."""
