"""Checkpoints: exact round trip, resume numbering, clear errors on mismatch/corruption, atomic writes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import torch

from omninet_rl.checkpoints import (
    CheckpointError,
    CheckpointMismatchError,
    atomic_torch_save,
    find_latest_checkpoint,
    list_checkpoints,
    read_checkpoint,
    remove_stale_temp_files,
    resolve_checkpoint,
    slim_checkpoint,
)
from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg, state_tensors

__all__ = ["one_thread"]

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture
def trained(tmp_path, one_thread):
    """A runner after one update (so optimizer state, normalisers and lr are non-trivial), saved once."""
    runner = make_runner(small_cfg(num_envs=16))
    fill_rollout(runner)
    runner.alg.update()
    runner.alg.learning_rate = 3.3e-4
    for group in runner.alg.optimizer.param_groups:
        group["lr"] = 3.3e-4
    runner.current_learning_iteration = 7
    path = tmp_path / "jump-go2" / "2026-01-01_00-00-00" / "model_7.pt"
    runner.save(str(path))
    return runner, path


def test_save_load_round_trip_is_exact(trained):
    runner, path = trained
    fresh = make_runner(small_cfg(num_envs=16), seed=99)
    before = state_tensors(runner)
    assert any(not torch.equal(before[k], v) for k, v in state_tensors(fresh).items() if k in before)
    fresh.load(str(path))
    after = state_tensors(fresh)
    assert before.keys() == after.keys()
    for key in before:
        assert torch.equal(before[key], after[key]), key
    assert fresh.alg.learning_rate == pytest.approx(3.3e-4)
    assert fresh.current_learning_iteration == 8  # continues at the iteration after the saved one
    assert "actor.estimator.0.weight" in before and "actor.history_normalizer._mean" in before


def test_resume_continues_at_next_iteration(trained, tmp_path):
    _, path = trained
    fresh = make_runner(small_cfg(num_envs=16), log_dir=tmp_path / "resumed", seed=5)
    fresh.load(str(path))
    fresh.learn(2)
    assert [p.name for p in list_checkpoints(tmp_path / "resumed")] == ["model_9.pt"]
    assert read_checkpoint(tmp_path / "resumed" / "model_9.pt")["iter"] == 9


def test_metadata_in_checkpoint(trained):
    _, path = trained
    meta = read_checkpoint(path)["omninet"]
    assert meta["robot"] == "go2" and meta["task"] == "jump" and meta["obs_variant"] == "ours"
    assert meta["obs_layout"] == {"policy": 46, "history": 920, "estimator_target": 10, "height_scan": 187}
    assert meta["deployment_info"]["joint_names"][0] == "FL_hip_joint"


@pytest.mark.parametrize(
    ("change", "message"),
    [({"robot": "aliengo"}, "robot: checkpoint has 'go2', this run has 'aliengo'"),
     ({"obs_variant": "no-vel"}, "obs_variant: checkpoint has 'ours', this run has 'no-vel'")],
)
def test_mismatched_checkpoint_names_the_mismatch(trained, change, message, one_thread):
    _, path = trained
    cfg = small_cfg(num_envs=4)
    for key, value in change.items():
        setattr(cfg, key, value)
    with pytest.raises(CheckpointMismatchError, match=message):
        make_runner(cfg).load(str(path))


def test_other_task_only_warns(trained, one_thread):
    _, path = trained
    cfg = small_cfg(num_envs=4)
    cfg.task = "trot"
    with pytest.warns(UserWarning, match="trained on task 'jump'"):
        make_runner(cfg).load(str(path))


def test_load_policy_for_inference(trained):
    from omninet_rl import load_policy

    runner, path = trained
    policy = load_policy(path)
    p, h = torch.randn(3, 46), torch.randn(3, 920)
    actions, estimates = policy(p, h)
    ref = runner.alg.actor.as_deploy()(p, h)
    assert torch.equal(actions, ref[0]) and torch.equal(estimates, ref[1])


def test_corrupt_and_foreign_checkpoints_raise_clear_errors(trained, tmp_path):
    runner, path = trained
    truncated = tmp_path / "model_8.pt"
    truncated.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(CheckpointError, match="corrupt"):
        runner.load(str(truncated))
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="corrupt"):
        runner.load(str(garbage))
    foreign = tmp_path / "foreign.pt"
    plain = runner.alg.save() | {"iter": 1, "infos": None}
    torch.save(plain, foreign)
    with pytest.raises(CheckpointError, match="not written by omninet"):
        runner.load(str(foreign))
    with pytest.raises(CheckpointError, match="does not exist"):
        runner.load(str(tmp_path / "missing.pt"))


def test_interrupted_save_keeps_previous_checkpoint(trained, monkeypatch):
    runner, path = trained
    good = path.read_bytes()

    def dying_save(obj, f, *args, **kwargs):
        f.write(b"PK\x03\x04 half a checkpoint")
        raise KeyboardInterrupt  # what a Ctrl-C or a kill in the middle of torch.save looks like to Python

    monkeypatch.setattr(torch, "save", dying_save)
    with pytest.raises(KeyboardInterrupt):
        runner.save(str(path))  # overwrite the same file
    with pytest.raises(KeyboardInterrupt):
        runner.save(str(path.with_name("model_8.pt")))  # a new file
    monkeypatch.undo()
    assert path.read_bytes() == good
    assert not path.with_name("model_8.pt").exists()
    assert list(path.parent.glob(".*.tmp")) == []  # the temp file was cleaned up
    assert find_latest_checkpoint(path.parent.parent) == path
    read_checkpoint(path)


def test_sigkill_during_save_leaves_last_checkpoint_loadable(tmp_path):
    """A real SIGKILL while torch.save is half-way through writing the next checkpoint."""
    run = tmp_path / "jump-go2" / "2026-01-01_00-00-00"
    script = textwrap.dedent(
        f"""
        import sys, time, torch
        sys.path.insert(0, {str(REPO)!r})
        from omninet_rl.checkpoints import atomic_torch_save
        atomic_torch_save({{"actor_state_dict": {{}}, "omninet": {{}}, "iter": 0}}, {str(run / "model_0.pt")!r})
        real_save = torch.save
        def slow_save(obj, f, *a, **k):
            f.write(b"PK\\x03\\x04 partial")
            f.flush()
            print("MID", flush=True)
            time.sleep(60)
        torch.save = slow_save
        atomic_torch_save({{"actor_state_dict": {{}}, "omninet": {{}}, "iter": 1}}, {str(run / "model_1.pt")!r})
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "MID"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert [p.name for p in list_checkpoints(run)] == ["model_0.pt"]
    assert len(list(run.glob(".model_1.pt.*.tmp"))) == 1  # the partial write is only a hidden temp file
    latest = resolve_checkpoint("latest", tmp_path / "jump-go2")
    assert latest == run / "model_0.pt"
    assert read_checkpoint(latest)["iter"] == 0


def test_find_latest_prefers_newest_run_with_a_checkpoint(tmp_path):
    exp = tmp_path / "jump-go2"
    old, new, empty = exp / "2026-01-01_00-00-00_a", exp / "2026-01-02_00-00-00_b", exp / "2026-01-03_00-00-00"
    for d in (old, new, empty):
        d.mkdir(parents=True)
    for d, its in ((old, (0, 50, 99)), (new, (0, 2, 10))):
        for it in its:
            atomic_torch_save({"iter": it}, d / f"model_{it}.pt")
    (new / "model_11.pt.tmp").write_bytes(b"")
    assert find_latest_checkpoint(exp) == new / "model_10.pt"  # numeric, not lexicographic; tmp ignored
    assert resolve_checkpoint(str(old), exp) == old / "model_99.pt"
    with pytest.raises(CheckpointError, match="no checkpoint"):
        find_latest_checkpoint(tmp_path / "trot-go2")


def test_other_motor_model_is_refused_unless_allowed(trained, tmp_path, one_thread):
    """A checkpoint of another motor model (or one written before motors were recorded: ideal) is refused like
    another robot; ``allow_motor_change`` (train.py --allow-motor-change) fine-tunes it with a warning."""
    _, path = trained
    ckpt = torch.load(path, weights_only=False)
    assert ckpt["omninet"]["motor"] == "unitree"  # the Go2's default
    ckpt["omninet"]["motor"] = "ideal"
    other = tmp_path / "ideal.pt"
    atomic_torch_save(ckpt, other)
    with pytest.raises(CheckpointMismatchError, match="motor: checkpoint has 'ideal', this run has 'unitree'"):
        make_runner(small_cfg(num_envs=4)).load(str(other))
    del ckpt["omninet"]["motor"]  # legacy checkpoint
    atomic_torch_save(ckpt, other)
    with pytest.raises(CheckpointMismatchError, match="motor"):
        make_runner(small_cfg(num_envs=4)).load(str(other))
    with pytest.warns(UserWarning, match="trained with 'ideal' motors"):
        make_runner(small_cfg(num_envs=4)).load(str(other), allow_motor_change=True)


def test_latest_is_the_most_recently_written_run_not_the_last_name(tmp_path):
    """A copied ``backup/`` folder sorts after every timestamp by name; the newest checkpoint wins, by time."""
    exp = tmp_path / "jump-go2"
    backup, run = exp / "backup", exp / "2026-01-02_00-00-00_b"
    for d in (backup, run):
        d.mkdir(parents=True)
    atomic_torch_save({"iter": 300}, backup / "model_300.pt")
    os.utime(backup / "model_300.pt", (1_000_000, 1_000_000))
    atomic_torch_save({"iter": 5}, run / "model_5.pt")
    assert find_latest_checkpoint(exp) == run / "model_5.pt"


def test_corrupt_checkpoint_error_gives_no_wrong_advice(tmp_path):
    bad = tmp_path / "model_1.pt"
    bad.write_bytes(os.urandom(4096))
    with pytest.raises(CheckpointError) as e:
        read_checkpoint(bad)
    assert "weights_only" not in str(e.value) and "corrupt" in str(e.value)


def test_weights_only_checkpoint_resumes_with_a_fresh_optimizer(trained, tmp_path, one_thread):
    runner, path = trained
    slim = slim_checkpoint(path, tmp_path / "slim.pt")
    assert slim.stat().st_size < 0.5 * path.stat().st_size
    assert "optimizer_state_dict" not in torch.load(slim, weights_only=True)
    fresh = make_runner(small_cfg(num_envs=16), seed=42)
    fresh.load(str(slim))
    before, after = state_tensors(runner), state_tensors(fresh)
    for k in before:
        if k.startswith(("actor.", "critic.")):
            assert torch.equal(before[k], after[k]), k
    assert fresh.current_learning_iteration == 8 and fresh.alg.learning_rate == pytest.approx(3.3e-4)
    fill_rollout(fresh)
    fresh.alg.update()  # and it trains on


def test_stale_temp_files_are_removed(tmp_path):
    (tmp_path / ".model_50.pt.abc123.tmp").write_bytes(b"partial")
    atomic_torch_save({"iter": 1}, tmp_path / "model_1.pt")
    assert remove_stale_temp_files(tmp_path) == 1
    assert [p.name for p in tmp_path.iterdir()] == ["model_1.pt"]
