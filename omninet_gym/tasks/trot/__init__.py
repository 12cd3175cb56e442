"""The trot task (paper Sec. III-D), the gait-switch partner: ``trot_env_cfg`` is its base config,
``config/<robot>`` each robot's configs and registered ids."""
