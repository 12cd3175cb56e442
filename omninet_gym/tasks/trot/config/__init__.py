"""Per-robot trot configs."""
