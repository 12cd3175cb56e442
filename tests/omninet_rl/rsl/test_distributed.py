"""The multi-process path (rsl-rl's all-reduce) on two CPU processes over gloo: train.py under torchrun, two
iterations; both ranks must end with identical weights (and differ from their start)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[3]


def _free_port() -> int:
    """A port the OS just handed out (a fixed one can still be in TIME_WAIT from the previous run)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_two_cpu_ranks_end_with_identical_weights(tmp_path):
    script = tmp_path / "rank.py"
    script.write_text(textwrap.dedent(f"""
        import os, sys, torch
        sys.path.insert(0, {str(REPO)!r})
        torch.set_num_threads(1)
        import train
        from omninet_rl.rsl import OmniNetRunner
        from tests.omninet_rl.dummy_env import DummyOmniEnv

        learn = OmniNetRunner.learn
        def learn_and_dump(self, *a, **k):
            rank = os.environ["RANK"]
            torch.save({{k: v.clone() for k, v in self.alg.actor.state_dict().items()}}, {str(tmp_path)!r} + f"/start{{rank}}.pt")
            learn(self, *a, **k)
            torch.save(self.alg.actor.state_dict(), {str(tmp_path)!r} + f"/rank{{rank}}.pt")
        OmniNetRunner.learn = learn_and_dump

        def factory(task, robot, num_envs, device, seed, **kw):
            return DummyOmniEnv(num_envs=num_envs, device=device, seed=seed, task=task, robot=robot)

        train.main(["--device", "cpu", "--num-envs", "8", "--max-iterations", "2", "--seed", "3", "--recipe", "none"],
                   log_root={str(tmp_path / "logs")!r}, env_factory=factory)
    """))
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node=2", f"--master_port={_free_port()}", str(script)]
    out = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    w0, w1 = (torch.load(tmp_path / f"rank{r}.pt") for r in (0, 1))
    s0 = torch.load(tmp_path / "start0.pt")
    assert w0.keys() == w1.keys()
    for k in w0:
        assert torch.equal(w0[k], w1[k]), k
    assert any(not torch.equal(w0[k], s0[k]) for k in w0 if "normalizer" not in k), "the ranks learned"
    assert len(list((tmp_path / "logs").rglob("model_*.pt"))) >= 1  # rank 0 writes checkpoints
