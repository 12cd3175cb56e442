"""Using a trained policy: the deployment export (``export``: ONNX, TorchScript, JSON), policies as agents for play,
evaluation and the controller (``policy``: ONNX, checkpoints, zero and random agents), and the trot <-> jump
switching controller (``controller``, paper Fig. 2)."""
