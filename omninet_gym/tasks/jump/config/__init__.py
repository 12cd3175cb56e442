"""Per-robot jump configs."""
