"""train.py: flags, torchrun argument handling, a tiny run with the dummy env, and --resume latest."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import sys
from pathlib import Path

import pytest
import yaml
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from omninet_rl.checkpoints import list_checkpoints, read_checkpoint
from tests.omninet_rl.dummy_env import make_dummy_env
from tests.omninet_rl.helpers import one_thread

__all__ = ["one_thread"]

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def train():
    spec = importlib.util.spec_from_file_location("omninet_train_cli", REPO / "train.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses needs the module registered
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


def test_help_documents_every_flag(train):
    text = train.build_parser().format_help()
    for flag in ("--task", "--robot", "--num-envs", "--max-iterations", "--device", "--seed", "--resume",
                 "--run-name", "--logger", "--preset", "--obs-variant", "--warm-start", "--terminations", "--commands"):
        assert flag in text
    action_help = {a.dest: a.help for a in train.build_parser()._actions}
    assert all(action_help.values()), "every flag has a help text"


def test_single_process_keeps_device_and_seed(train):
    d = train.resolve_distributed("cpu", 7, environ={})
    assert (d.device, d.seed, d.rank, d.world_size) == ("cpu", 7, 0, 1)


def test_torchrun_rank_gets_its_gpu_and_seed(train):
    env = {"WORLD_SIZE": "4", "RANK": "6", "LOCAL_RANK": "2", "LOCAL_WORLD_SIZE": "4"}
    env["RANK"] = "2"
    d = train.resolve_distributed("cuda", 1, environ=env)
    assert (d.device, d.seed, d.rank, d.local_rank, d.world_size) == ("cuda:2", 3, 2, 2, 4)
    assert train.resolve_distributed("cuda:0", 1, environ=env).device == "cuda:2"  # rsl-rl demands cuda:LOCAL_RANK


def test_torchrun_on_cpu_keeps_cpu_and_rejects_bad_devices_and_ranks(train):
    d = train.resolve_distributed("cpu", 1, environ={"WORLD_SIZE": "2", "RANK": "1", "LOCAL_RANK": "1"})
    assert (d.device, d.seed, d.rank, d.world_size) == ("cpu", 2, 1, 2)
    with pytest.raises(SystemExit, match="needs --device cuda or cpu"):
        train.resolve_distributed("mps", 1, environ={"WORLD_SIZE": "2", "RANK": "0", "LOCAL_RANK": "0"})
    with pytest.raises(SystemExit, match="bad torchrun ranks"):
        train.resolve_distributed("cuda", 1, environ={"WORLD_SIZE": "2", "RANK": "3", "LOCAL_RANK": "0"})


def test_presets_and_overrides(train):
    args = train.build_parser().parse_args(["--device", "cpu"])
    cfg = train.resolve_cfg(args)
    from omninet_rl.config import native_bf16

    assert cfg.preset == "cpu" and cfg.algorithm.use_mixed_precision == native_bf16()
    args = train.build_parser().parse_args(["--device", "cpu", "--preset", "paper", "--num-envs", "8",
                                            "--obs-variant", "no-vel", "--recipe", "none"])
    cfg = train.resolve_cfg(args)
    assert (cfg.preset, cfg.num_envs, cfg.max_iterations, cfg.obs_variant) == ("paper", 8, 5000, "no-vel")
    cfg = train.resolve_cfg(train.build_parser().parse_args(["--device", "cpu"]))
    assert (cfg.recipe, cfg.max_iterations, cfg.chain_total, cfg.save_interval) == ("omni", 2750, True, 25)
    assert cfg.init_policy is None  # from nothing
    cfg = train.resolve_cfg(train.build_parser().parse_args(["--device", "cpu", "--recipe", "paper"]))
    assert (cfg.recipe, cfg.max_iterations) == ("paper", 5000)
    cfg = train.resolve_cfg(train.build_parser().parse_args(["--device", "cpu", "--recipe", "none"]))
    assert cfg.recipe is None and cfg.max_iterations == 1500
    cfg = train.resolve_cfg(train.build_parser().parse_args(["--device", "cpu", "--max-iterations", "7",
                                                             "--save-interval", "100"]))
    assert (cfg.recipe, cfg.max_iterations, cfg.chain_total, cfg.save_interval) == ("omni", 7, False, 100)
    assert train.resolve_cfg(train.build_parser().parse_args(["--device", "cpu", "--task", "trot"])).recipe is None
    with pytest.raises(SystemExit, match="no recipe 'fast'"):
        train.resolve_cfg(train.build_parser().parse_args(["--device", "cpu", "--recipe", "fast"]))
    with pytest.raises(SystemExit, match="has no recipes"):
        train.resolve_cfg(train.build_parser().parse_args(["--device", "cpu", "--task", "trot", "--recipe", "omni"]))


def test_epochs_and_mini_batches_flags(train):
    parse = train.build_parser().parse_args
    cfg = train.resolve_cfg(parse(["--device", "cpu", "--epochs", "2", "--mini-batches", "3"]))
    assert (cfg.algorithm.num_learning_epochs, cfg.algorithm.num_mini_batches) == (2, 3)
    cfg = train.resolve_cfg(parse(["--device", "cpu"]))
    assert (cfg.algorithm.num_learning_epochs, cfg.algorithm.num_mini_batches) == (5, 4)
    assert train.resolve_cfg(parse(["--device", "cpu", "--desired-kl", "0.02"])).algorithm.desired_kl == 0.02
    for bad in (["--epochs", "0"], ["--desired-kl", "0"], ["--desired-kl", "nan"]):
        with pytest.raises(SystemExit):
            parse(bad)
    with pytest.raises(SystemExit, match="smaller than num_mini_batches"):
        train.resolve_cfg(parse(["--device", "cpu", "--num-envs", "1", "--mini-batches", "100"]))


def test_run_then_resume_latest(train, tmp_path, one_thread):
    def factory(**kw):
        env = make_dummy_env(**kw)
        assert kw["num_envs"] == 6 and kw["device"] == "cpu"
        return env

    argv = ["--task", "jump", "--num-envs", "6", "--max-iterations", "1", "--device", "cpu", "--seed", "3",
            "--recipe", "none"]
    with contextlib.redirect_stdout(io.StringIO()) as out:
        run1 = train.main([*argv, "--run-name", "first"], log_root=tmp_path, env_factory=factory)
    assert run1 is not None and run1.parent == tmp_path / "jump-go2" and run1.name.endswith("_first")
    assert [p.name for p in list_checkpoints(run1)] == ["model_0.pt"]
    assert (run1 / "exported" / "policy.onnx").is_file() and (run1 / "exported" / "policy.json").is_file()
    assert f"saved {run1 / 'model_0.pt'}; exported to {run1 / 'exported'}" in out.getvalue()
    events = EventAccumulator(str(run1))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"Loss/estimator", "Loss/estimator_com", "Loss/estimator_feet", "Loss/estimator_vel"} <= tags
    assert {"Loss/surrogate", "Perf/total_fps", "Episode_Reward/dummy_tracking"} <= tags
    assert [e.step for e in events.Scalars("Loss/estimator_com")] == [0]
    cfg = yaml.safe_load((run1 / "config.yaml").read_text())
    assert cfg["train"]["num_envs"] == 6 and cfg["rsl_rl"]["obs_groups"]["critic"][0] == "estimator_target"
    assert "Steps per second" in out.getvalue() and "ETA" in out.getvalue()

    with contextlib.redirect_stdout(io.StringIO()) as out:
        run2 = train.main([*argv, "--resume", "latest"], log_root=tmp_path, env_factory=factory)
    assert run2 is not None and run2 != run1
    assert run2.name.endswith("_first")  # the resumed piece keeps the run's name
    assert "Learning iteration 1/2" in out.getvalue() and "resumed from" in out.getvalue()
    assert [p.name for p in list_checkpoints(run2)] == ["model_1.pt"]  # the iteration after run1's model_0
    assert read_checkpoint(run2 / "model_1.pt")["iter"] == 1
    assert yaml.safe_load((run2 / "config.yaml").read_text())["resumed_from"] == str(run1 / "model_0.pt")

    # the resumed run continued run1's optimizer (Adam step counts add up), it did not start from scratch
    def adam_steps(path: Path) -> int:
        return int(read_checkpoint(path)["optimizer_state_dict"]["state"][0]["step"])

    per_run = 1 * 5 * 4  # iterations x epochs x mini-batches
    assert adam_steps(run1 / "model_0.pt") == per_run and adam_steps(run2 / "model_1.pt") == 2 * per_run
    assert json.loads((run2 / "exported" / "policy.json").read_text())["network"]["iteration"] == 1

    with contextlib.redirect_stdout(io.StringIO()):  # a name given with --resume wins
        run3 = train.main([*argv, "--resume", str(run2), "--run-name", "second"], log_root=tmp_path,
                          env_factory=factory)
    assert run3 is not None and run3.name.endswith("_second")


def test_a_chain_preset_resumes_to_its_end(train, tmp_path, one_thread, monkeypatch):
    """``chain_total``: the preset's max_iterations is the whole chain, so a --resume without --max-iterations
    runs only what is left of it (an explicit --max-iterations still means this many more)."""
    from omninet_rl.cli import train as train_cli
    from omninet_rl.config import make_train_cfg

    assert not make_train_cfg("cpu").chain_total
    argv = ["--num-envs", "4", "--device", "cpu", "--seed", "3", "--recipe", "none"]
    with contextlib.redirect_stdout(io.StringIO()):
        run1 = train.main([*argv, "--max-iterations", "2"], log_root=tmp_path, env_factory=make_dummy_env)
    assert run1 is not None
    real = train_cli.resolve_cfg

    def chain_of_four(args):  # a 4-iteration chain preset
        cfg = real(args)
        cfg.chain_total = True
        if args.max_iterations is None:
            cfg.max_iterations = 4
        return cfg

    monkeypatch.setattr(train_cli, "resolve_cfg", chain_of_four)
    with contextlib.redirect_stdout(io.StringIO()) as out:
        run2 = train_cli.main([*argv, "--resume", str(run1 / "model_1.pt")], log_root=tmp_path,
                              env_factory=make_dummy_env)
    assert "iterations 2..3" in out.getvalue()
    assert run2 is not None and [p.name for p in list_checkpoints(run2)][-1] == "model_3.pt"


def test_preset_task_pairs(train):
    parse = train.build_parser().parse_args
    assert train.resolve_cfg(parse(["--preset", "trot", "--device", "cpu"])).task == "trot"
    assert train.resolve_cfg(parse(["--device", "cpu"])).task == "jump"
    for argv, match in ((["--preset", "trot", "--task", "jump"], "trains the trot task"),
                        (["--recipe", "omni", "--preset", "trot"], "both define the run")):
        with pytest.raises(SystemExit, match=match):
            train.resolve_cfg(parse([*argv, "--device", "cpu"]))


def test_resume_errors_are_clear(train, tmp_path):
    with pytest.raises(SystemExit, match="no checkpoint"):
        train.main(["--device", "cpu", "--resume", "latest"], log_root=tmp_path, env_factory=make_dummy_env)
    with pytest.raises(SystemExit, match="does not exist"):
        train.main(["--device", "cpu", "--resume", str(tmp_path / "nope.pt")], log_root=tmp_path,
                   env_factory=make_dummy_env)


@pytest.mark.parametrize(("argv", "match"), [
    (["--num-envs", "0"], "must be a positive integer"),
    (["--max-iterations", "-3"], "must be a positive integer"),
    (["--max-iterations", "0"], "must be a positive integer"),
    (["--save-interval", "0"], "must be a positive integer"),
])
def test_bad_numbers_are_refused_by_the_parser(train, argv, match, capsys):
    with pytest.raises(SystemExit):
        train.build_parser().parse_args(argv)
    assert match in capsys.readouterr().err


def test_cuda_without_cuda_is_a_clear_error(train):
    import torch

    if torch.cuda.is_available():
        pytest.skip("CUDA is available here")
    with pytest.raises(SystemExit, match="CUDA is not available"):
        train.resolve_cfg(train.build_parser().parse_args(["--device", "cuda"]))


def test_task_accepts_a_registered_id_and_help_lists_every_reward_preset(train):
    from omninet_gym.tasks.presets import REWARD_PRESETS

    args = train.build_parser().parse_args(["--task", "OmniTrot-Aliengo-v0", "--device", "cpu"])
    cfg = train.resolve_cfg(args)
    assert (cfg.task, cfg.robot) == ("trot", "aliengo")
    with pytest.raises(SystemExit, match="not a task"):
        train.resolve_cfg(train.build_parser().parse_args(["--task", "Backflip-v0", "--device", "cpu"]))
    with pytest.raises(SystemExit, match="is a go2 task"):
        train.resolve_cfg(train.build_parser().parse_args(["--task", "OmniJump-Go2-v0", "--robot", "aliengo"]))
    text = train.build_parser().format_help()
    assert all(name in text for name in REWARD_PRESETS) and "--terrain" in text


def test_console_scripts_are_installed_and_resolve():
    from importlib.metadata import entry_points

    eps = {e.name: e for e in entry_points(group="console_scripts") if e.name.startswith("omninet-")}
    assert set(eps) == {"omninet-train", "omninet-play", "omninet-eval"}
    for e in eps.values():
        assert callable(e.load())


def test_a_recipe_runs_from_nothing_and_resumes_in_the_middle(train, tmp_path, one_thread, monkeypatch):
    """``train.py`` with the jump task's default recipe (compressed to one iteration per stage, no warm start): the
    run goes through every stage, records them in ``stages.yaml``, stores the recipe in its checkpoints, and a
    ``--resume`` in the middle continues at the stage it stopped in, to the recipe's end."""
    import dataclasses

    from omninet_gym import registry as recipes

    declared = recipes.RECIPES[("jump", "go2", "omni")]
    stages = tuple(dataclasses.replace(s, start=k, warm_start=False) for k, s in enumerate(declared.stages))
    small = dataclasses.replace(declared, stages=stages, total=len(stages) + 1)
    monkeypatch.setitem(recipes.RECIPES, ("jump", "go2", "omni"), small)
    built = []

    def factory(**kw):
        built.append(kw.get("cfg"))
        return make_dummy_env(**kw)

    argv = ["--task", "jump", "--num-envs", "4", "--device", "cpu", "--seed", "3"]
    with contextlib.redirect_stdout(io.StringIO()) as out:
        run1 = train.main([*argv, "--max-iterations", "4"], log_root=tmp_path, env_factory=factory)
    assert run1 is not None and "recipe omni" in out.getvalue() and "stage 4/9 quiet_stand" in out.getvalue()
    done = yaml.safe_load((run1 / "stages.yaml").read_text())["segments"]
    assert [s["stage"] for s in done] == ["in_place", "omni", "progress", "quiet_stand"]
    assert built[-1].terrain.type == "rough" and built[0].terrain.type == "flat"
    assert read_checkpoint(run1 / "model_3.pt")["omninet"]["recipe"]["stages"][1]["name"] == "omni"
    events = EventAccumulator(str(run1))
    events.Reload()
    assert [(e.step, e.value) for e in events.Scalars("Recipe/stage")] == [(0, 0.0), (1, 1.0), (2, 2.0), (3, 3.0)]
    with contextlib.redirect_stdout(io.StringIO()) as out:
        run2 = train.main([*argv, "--resume", str(run1 / "model_3.pt")], log_root=tmp_path, env_factory=factory)
    assert run2 is not None and f"iterations 4..{small.total - 1}" in out.getvalue()
    done = yaml.safe_load((run2 / "stages.yaml").read_text())["segments"]
    assert [s["stage"] for s in done] == ["stepping_stand", "tuck", "stand_poses", "stand_starts", "steady"]
    assert done[-1]["last"] == small.total - 1 and (run2 / f"model_{small.total - 1}.pt").is_file()
    assert f"saved {run2 / f'model_{small.total - 1}.pt'}" in out.getvalue()


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_finishes_the_iteration_saves_and_exits_non_zero(train, tmp_path, one_thread, sig):
    """SIGINT / SIGTERM during training: the iteration in progress ends, its checkpoint and export are written, the
    final line says where, and the process exits with 128 + the signal number; --resume continues after it."""
    import os
    import signal

    calls = {"n": 0}

    def factory(**kw):
        env = make_dummy_env(**kw)
        step = env.step

        def step_then_signal(actions):
            calls["n"] += 1
            if calls["n"] == 30:  # inside iteration 1 (24 steps per iteration)
                os.kill(os.getpid(), getattr(signal, sig))
            return step(actions)

        env.step = step_then_signal
        return env

    argv = ["--task", "jump", "--num-envs", "4", "--max-iterations", "50", "--device", "cpu", "--recipe", "none",
            "--save-interval", "100"]
    with contextlib.redirect_stdout(io.StringIO()) as out, pytest.raises(SystemExit) as stop:
        train.main(argv, log_root=tmp_path, env_factory=factory)
    assert stop.value.code == 128 + int(getattr(signal, sig))
    run = next((tmp_path / "jump-go2").iterdir())
    assert [p.name for p in list_checkpoints(run)] == ["model_0.pt", "model_1.pt"]
    assert (run / "exported" / "policy.onnx").is_file()
    text = out.getvalue()
    assert f"{sig}: stopped after iteration 1: saved {run / 'model_1.pt'}" in text and "--resume" in text
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handlers are restored


def test_generated_config_flags_reach_the_run(train, tmp_path, one_thread):
    """``--env.<path>`` reaches every env the run builds and is stored in the run's config; ``--train.<path>``
    overrides the preset (here a PPO coefficient); the named flags keep working beside them."""
    seen = []

    def factory(**kw):
        seen.append(kw.get("env_fields"))
        return make_dummy_env(**kw)

    argv = ["--task", "jump", "--recipe", "none", "--num-envs", "4", "--device", "cpu", "--max-iterations", "1",
            "--env.commands.height", "0.4", "0.6", "--env.rewards.successful_jump.weight", "30",
            "--train.algorithm.entropy_coef", "0.002", "--train.save_interval", "7"]
    with contextlib.redirect_stdout(io.StringIO()):
        run = train.main(argv, log_root=tmp_path, env_factory=factory)
    assert seen == [{"commands.height": (0.4, 0.6), "rewards.successful_jump.weight": 30.0}]
    meta = read_checkpoint(next(run.glob("model_*.pt")))["omninet"]["train_cfg"]
    assert meta["algorithm"]["entropy_coef"] == 0.002 and meta["save_interval"] == 7
    assert meta["env_fields"]["commands.height"] in ([0.4, 0.6], (0.4, 0.6))


def test_a_mistyped_config_flag_names_the_closest_fields(train, capsys):
    with pytest.raises(SystemExit):
        train.main(["--env.commands.heigth", "0.4", "0.6"])
    assert "did you mean commands.height" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        train.main(["--train.algorithm.entropy", "0.1"])
    assert "algorithm.entropy_coef" in capsys.readouterr().err


def test_make_gym_env_sets_env_fields_last():
    from omninet_rl.training.launch import make_gym_env

    env = make_gym_env("jump", "go2", num_envs=1, device="cpu", seed=0, terrain="rough",
                       env_fields={"terrain.roughness": 0.02, "commands.height": (0.4, 0.6)})
    cfg = env.unwrapped.cfg
    assert cfg.terrain.type == "rough" and cfg.terrain.roughness == 0.02 and cfg.commands.height == (0.4, 0.6)
    env.close()
