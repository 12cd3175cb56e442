"""The generated --env.* / --train.* flags: one per config leaf, parsed, applied to a copy, listed by --help-config."""

from __future__ import annotations

import argparse
import dataclasses

import pytest

from omninet_gym import make_cfg
from omninet_rl.config import TrainCfg
from omninet_rl.overrides.apply import apply_overrides
from omninet_rl.overrides.fielddocs import field_docs, leaf_fields
from omninet_rl.overrides.flags import add_config_args, config_overrides

UNSETTABLE = {"env.reward_weights", "env.pose_targets", "train.env_fields"}
"""Config fields no flag can set (dicts, and ``Any = None``); a new field of an unsupported type fails the count."""


def _field_paths(obj: object, prefix: str) -> list[str]:
    """Every field of a config tree, walked with ``dataclasses.fields`` alone (independent of ``fielddocs``)."""
    paths: list[str] = []
    for f in dataclasses.fields(obj):  # type: ignore[arg-type]
        value, path = getattr(obj, f.name), f"{prefix}.{f.name}"
        if type(value).__name__ == "RewardTerm":
            paths += [f"{path}.weight", *(f"{path}.{k}" for k in value.params)]
        elif dataclasses.is_dataclass(value):
            paths += _field_paths(value, path)
        else:
            paths.append(path)
    return paths


def _parser(env_cfg: object | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="train.py")
    parser.add_argument("--task", default="jump")
    add_config_args(parser, "env", env_cfg if env_cfg is not None else make_cfg("jump", "go2"), "env config")
    add_config_args(parser, "train", TrainCfg(), "training config")
    return parser


def _flags(parser: argparse.ArgumentParser) -> list[str]:
    return [s[2:] for a in parser._actions for s in a.option_strings if s.startswith(("--env.", "--train."))]


def _leaf_values(cfg: object) -> dict[str, object]:
    return {leaf.path: leaf.default for leaf in leaf_fields(cfg)}


def test_every_leaf_gets_a_flag():
    flags = _flags(_parser())
    for cfg, prefix in ((make_cfg("jump", "go2"), "env"), (TrainCfg(), "train")):
        fields = _field_paths(cfg, prefix)
        settable = [p for p in fields if p not in UNSETTABLE]
        ours = [f for f in flags if f.startswith(f"{prefix}.")]
        assert ours == settable  # same leaves, same (declaration) order
        assert len(ours) == len(leaf_fields(cfg)) == len(fields) - len({p for p in UNSETTABLE if p in fields})
    assert len([f for f in flags if f.startswith("env.")]) > 90 and len([f for f in flags if f.startswith("train.")]) > 40
    assert len(flags) == len(set(flags))


def test_field_docs_read_the_docstrings():
    from omninet_gym.config import CommandsCfg

    docs = field_docs(CommandsCfg)
    assert docs["height"].startswith("Jump-height range [m]")
    assert "\n" not in docs["stand_start_probability"]  # one paragraph on one line
    assert field_docs(TrainCfg)["algorithm"] == "PPO and β."


def test_parse_and_apply_representative_flags():
    argv = ["--env.commands.height", "0.4", "0.6", "--env.commands.lin_vel_x", "-0.5", "1.0",
            "--env.terrain.type=rough", "--env.randomization.push=yes", "--env.randomization.friction", "false",
            "--env.commands.height_levels=0.5,0.68", "--env.motor", "ideal",
            "--env.rewards.successful_jump.weight", "30", "--env.terminations.contact_bodies", "trunk", "hip",
            "--train.algorithm.entropy_coef", "0.002", "--train.network.actor_hidden_dims", "256", "128",
            "--train.torch_threads", "none", "--train.seed=7", "--task", "jump"]
    args = _parser().parse_args(argv)
    env_over, train_over = config_overrides(args, "env"), config_overrides(args, "train")
    assert env_over == {"commands.height": (0.4, 0.6), "commands.lin_vel_x": (-0.5, 1.0), "terrain.type": "rough",
                        "randomization.push": True, "randomization.friction": False,
                        "commands.height_levels": (0.5, 0.68), "motor": "ideal", "rewards.successful_jump.weight": 30.0,
                        "terminations.contact_bodies": ("trunk", "hip")}
    assert train_over == {"algorithm.entropy_coef": 0.002, "network.actor_hidden_dims": [256, 128],
                          "torch_threads": None, "seed": 7}
    for cfg, over in ((make_cfg("jump", "go2"), env_over), (TrainCfg(), train_over)):
        before = _leaf_values(cfg)
        out = apply_overrides(cfg, over)
        after = _leaf_values(out)
        assert {p for p in before if before[p] != after[p]} == {p for p, v in over.items() if before[p] != v}
        assert all(after[p] == v for p, v in over.items())
        assert _leaf_values(cfg) == before  # the input is unchanged ...
        assert out is not cfg and all(getattr(out, f.name) is not getattr(cfg, f.name)  # ... and shares nothing
                                      for f in dataclasses.fields(cfg) if dataclasses.is_dataclass(getattr(cfg, f.name)))
    env = apply_overrides(make_cfg("jump", "go2"), env_over)
    assert env.rewards.successful_jump.weight == 30.0 and env.rewards.successful_jump.func.__name__ == "successful_jump"
    assert type(env).__name__ == "Go2JumpEnvCfg" and env.commands.height == (0.4, 0.6)
    assert config_overrides(_parser().parse_args([]), "env") == {}  # only given flags reach the namespace


def test_reward_term_parameters_are_flags():
    trot = make_cfg("trot", "go2")
    args = _parser(trot).parse_args(["--env.rewards.feet_air_time.threshold", "0.3"])
    out = apply_overrides(trot, config_overrides(args, "env"))
    assert out.rewards.feet_air_time.params == {"threshold": 0.3} and trot.rewards.feet_air_time.params == {"threshold": 0.25}
    assert out.rewards.feet_air_time.weight == trot.rewards.feet_air_time.weight


def test_unknown_path_names_close_valid_ones():
    cfg = make_cfg("jump", "go2")
    with pytest.raises(ValueError, match=r"'commands\.heigth'.*commands\.height"):
        apply_overrides(cfg, {"commands.heigth": (0.4, 0.6)})
    with pytest.raises(ValueError, match=r"rewards\.successful_jump\.weight"):
        apply_overrides(cfg, {"rewards.successful_jump": 30.0})
    with pytest.raises(ValueError, match=r"commands\.height"):
        apply_overrides(cfg, {"heigth": (0.4, 0.6)})  # a bare name: matched on the last component
    with pytest.raises(ValueError, match=r"network\.init_std"):
        apply_overrides(TrainCfg(), {"network.init_sdt": 0.5})


def test_bad_value_names_the_type(capsys):
    cfg = make_cfg("jump", "go2")
    with pytest.raises(ValueError, match=r"'commands\.height' expects tuple\[float, float\]"):
        apply_overrides(cfg, {"commands.height": (0.4, 0.5, 0.6)})
    with pytest.raises(ValueError, match=r"expects int"):
        apply_overrides(cfg, {"sim.decimation": 1.5})
    with pytest.raises(ValueError, match=r"expects bool"):
        apply_overrides(cfg, {"randomization.push": "maybe"})
    assert apply_overrides(cfg, {"sim.dt": 0.002, "commands.height": "0.4 0.6"}).commands.height == (0.4, 0.6)
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(["--env.sim.decimation", "1.5"])
    assert exc.value.code == 2 and "--env.sim.decimation: expected int, got '1.5'" in capsys.readouterr().err


def test_plain_help_is_short_and_help_config_lists_every_flag(capsys):
    parser = _parser()
    text = parser.format_help()
    assert len(text.splitlines()) < 80
    assert "--env.<path>" in text and "--train.<path>" in text and "--help-config" in text
    assert "--env.commands.height" not in text
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["--help-config"])
    listing = capsys.readouterr().out
    assert exc.value.code == 0
    assert "--env.commands.height FLOAT FLOAT" in listing and "Jump-height range [m]" in listing
    assert "--train.algorithm.entropy_coef" in listing and "(default: 0.45 0.7)" in listing
    assert all(f"--{flag} " in listing or f"--{flag}\n" in listing for flag in _flags(parser))
