"""Small shared helpers: batched rotations (``rotations``), how the env runs its torch math (``torch_ops``) and
the checked inputs of its public methods (``checks``)."""
