"""TrainCfg: presets, validation, round trip, and the rsl-rl dict it produces."""

from __future__ import annotations

import pytest
import torch
import yaml

from omninet_rl.config import TrainCfg, make_train_cfg


def test_presets():
    paper, cpu = make_train_cfg("paper"), make_train_cfg("cpu")
    assert (paper.num_envs, paper.max_iterations, paper.algorithm.use_mixed_precision) == (4096, 5000, False)
    assert (cpu.num_envs, cpu.algorithm.use_mixed_precision) == (1024, True)
    assert paper.algorithm.estimator_beta == 0.5 and paper.num_steps_per_env == 24
    assert make_train_cfg("cpu", num_envs=64, seed=None).num_envs == 64  # None keeps the preset value
    omni, trot = make_train_cfg("omni"), make_train_cfg("trot")
    assert omni.chain_total and omni.max_iterations == 4101 and omni.algorithm.entropy_coef_stages
    assert (trot.task, trot.num_envs, trot.critic_warmup_iterations) == ("trot", 512, 20)
    with pytest.raises(ValueError, match="use --task trot"):
        make_train_cfg("trot", task="jump")
    for cfg in (omni, trot):  # the rsl-rl dict and the YAML dump stay plain data
        d = cfg.to_rsl_rl()
        assert yaml.safe_load(yaml.safe_dump(d)) == d
        assert TrainCfg.from_dict(yaml.safe_load(yaml.safe_dump(cfg.to_dict()))).to_rsl_rl() == d


def test_omni_chain_takes_its_stage_iterations_from_the_robot_spec():
    """The omni preset's learner stage, chain length and env reward stages come from ``RobotSpec.omni_schedule``:
    the same preset structure on every robot, the numbers in each robot's spec."""
    from omninet_robots import ROBOTS, OmniSchedule

    from omninet_gym.tasks import STAND_START_PROBABILITY, STEPS_PER_ITERATION, make_cfg

    for name, spec in ROBOTS.items():
        at = spec.omni_schedule
        cfg = make_train_cfg("omni", robot=name)
        entropy = [] if at.low_entropy is None else [(at.low_entropy, 0.0025)]
        assert cfg.max_iterations == at.total and cfg.algorithm.entropy_coef_stages == entropy
        assert (cfg.algorithm.estimator_refit_from, cfg.algorithm.estimator_refit_to) == (at.estimator_refit,
                                                                                        at.estimator_refit_end)
        stages = make_cfg("jump", name, commands="omni").curriculum.reward_stages
        starts = [i for i in (at.tracking, at.progress, at.quiet_stand, at.stepping_stand, at.fall_penalty,
                              at.fall_penalty_end, at.tuck) if i is not None]
        assert [step for step, _ in stages] == [i * STEPS_PER_ITERATION for i in starts]
        starts = make_cfg("jump", name, commands="omni").curriculum.stand_start_stages
        expected = [] if at.stand_starts is None else [(at.stand_starts * STEPS_PER_ITERATION, STAND_START_PROBABILITY)]
        if at.stand_starts_end is not None:
            expected.append((at.stand_starts_end * STEPS_PER_ITERATION, 0.0))
        assert starts == tuple(expected)
        assert cfg.num_steps_per_env == STEPS_PER_ITERATION
    # a stage the robot does not take stays off on a fine-tune past the chain's end too
    assert ROBOTS["aliengo"].omni_schedule.quiet_stand is None
    assert ROBOTS["aliengo"].omni_schedule.stepping_stand is None
    assert make_train_cfg("omni", robot="aliengo").algorithm.entropy_coef_stages == []
    assert ROBOTS["go2"].omni_schedule == OmniSchedule(  # the Go2 chain as trained (docs/training.md)
        tuck=3150, stand_poses=3400, fall_penalty=3600, fall_penalty_end=3800, stand_starts=3950,
        stand_starts_at_rest=True, total=4101)
    assert ROBOTS["aliengo"].omni_schedule.stand_starts is None and ROBOTS["aliengo"].omni_schedule.tuck is None
    with pytest.raises(ValueError, match="OmniSchedule"):
        OmniSchedule(tracking=1600, progress=1500)
    OmniSchedule(stand_starts=3150, stand_starts_end=3400, total=3500)  # the optional stages 6 and 7: accepted
    with pytest.raises(ValueError, match="OmniSchedule"):
        OmniSchedule(fall_penalty=-1)
    for bad in ({"stand_starts_end": 3400}, {"stand_starts": 3150, "stand_starts_end": 3150}):
        with pytest.raises(ValueError, match="stand_starts_end needs stand_starts"):
            OmniSchedule(**bad)
    for bad in ({"fall_penalty_end": 3400}, {"fall_penalty": 3400, "fall_penalty_end": 3300}):
        with pytest.raises(ValueError, match="fall_penalty_end needs fall_penalty"):
            OmniSchedule(**bad)
    for bad in ({"estimator_refit_end": 4200}, {"estimator_refit": 4200, "estimator_refit_end": 4200}):
        with pytest.raises(ValueError, match="estimator_refit_end needs estimator_refit"):
            OmniSchedule(**bad)
    for bad in ({"stand_starts_at_rest": True, "stand_poses": 3400},
                {"stand_starts_at_rest": True, "stand_starts": 3400}):
        with pytest.raises(ValueError, match="stand_starts_at_rest needs"):
            OmniSchedule(**bad)
    with pytest.raises(ValueError, match="OmniSchedule"):  # stage 5 before stage 4 would end the chain at -4
        OmniSchedule(quiet_stand=2900, stepping_stand=2500)
    with pytest.raises(ValueError, match="unknown robot"):
        make_train_cfg("omni", robot="spot")


def test_optional_stages_set_their_terms_and_starts(monkeypatch):
    """``OmniSchedule.fall_penalty`` / ``tuck`` add the ``fall`` / ``flight_tuck`` rewards at their weights from
    their iterations on (``fall_penalty_end``: the fall weight back to 0) (the env keeps the terms at weight 0 before then); ``stand_poses`` switches the stand-pose
    starts on at ``STAND_POSE_FRACTION``; ``stand_starts_at_rest`` keeps the stand starts to them."""
    import dataclasses

    from omninet_robots import ROBOTS, OmniSchedule

    from omninet_gym import make_env
    from omninet_gym.tasks import FALL_PENALTY, STAND_POSE_FRACTION, STEPS_PER_ITERATION, TUCK_WEIGHT, make_cfg

    it = STEPS_PER_ITERATION
    schedule = OmniSchedule(stand_starts=3150, fall_penalty=3400, tuck=3500, stand_poses=3600, fall_penalty_end=3650,
                            total=3700)
    monkeypatch.setitem(ROBOTS, "go2", dataclasses.replace(ROBOTS["go2"], omni_schedule=schedule))
    cfg = make_cfg("jump", "go2", commands="omni")
    assert cfg.curriculum.reward_stages[-3:] == ((3400 * it, {"fall": FALL_PENALTY}), (3650 * it, {"fall": 0.0}),
                                                 (3500 * it, {"flight_tuck": TUCK_WEIGHT}))
    assert cfg.curriculum.stand_pose_stages == ((3600 * it, STAND_POSE_FRACTION),)
    assert not cfg.commands.stand_starts_at_rest_only
    at_rest = dataclasses.replace(schedule, stand_starts_at_rest=True)
    monkeypatch.setitem(ROBOTS, "go2", dataclasses.replace(ROBOTS["go2"], omni_schedule=at_rest))
    assert make_cfg("jump", "go2", commands="omni").commands.stand_starts_at_rest_only
    env = make_env("jump", "go2", num_envs=2, cfg=cfg)
    assert env.reward_manager.terms["fall"].weight == 0.0 and env.reward_manager.terms["flight_tuck"].weight == 0.0
    env.step(torch.zeros(2, 12))
    assert env.randomizer.stand_pose_fraction == 0.0
    env.common_step_counter = 3600 * it
    env.step(torch.zeros(2, 12))
    assert env.randomizer.stand_pose_fraction == STAND_POSE_FRACTION
    assert env.reward_manager.terms["fall"].weight == FALL_PENALTY
    assert env.reward_manager.terms["flight_tuck"].weight == TUCK_WEIGHT
    env.common_step_counter = 3650 * it
    env.step(torch.zeros(2, 12))
    assert env.reward_manager.terms["fall"].weight == 0.0 and env.reward_manager.terms["flight_tuck"].weight == TUCK_WEIGHT
    env.close()


def test_rsl_rl_dict_is_the_paper_architecture():
    d = make_train_cfg("paper").to_rsl_rl()
    assert d["obs_groups"]["critic"] == ["estimator_target", "policy", "height_scan"]
    assert d["obs_groups"]["estimator"] == ["history"] and d["obs_groups"]["actor"] == ["policy"]
    assert d["actor"]["hidden_dims"] == [512, 256, 128] and d["critic"]["hidden_dims"] == [512, 256, 128]
    assert d["actor"]["estimator_hidden_dims"] == [258, 128] and d["actor"]["estimator_activation"] == "relu"
    assert d["algorithm"]["class_name"] == "omninet_rl.adapter:EstimatorPPO"
    assert d["algorithm"]["estimator_beta"] == 0.5 and d["algorithm"]["num_mini_batches"] == 4
    assert yaml.safe_load(yaml.safe_dump(d)) == d  # plain data only


def test_round_trip_and_validation():
    cfg = make_train_cfg("cpu", obs_variant="only-vel")
    assert TrainCfg.from_dict(cfg.to_dict()) == cfg
    for bad, match in (({"robot": "spot"}, "unknown robot"), ({"obs_variant": "x"}, "obs_variant"),
                       ({"num_envs": 0}, "num_envs")):
        with pytest.raises(ValueError, match=match):
            make_train_cfg("paper", **bad)
    with pytest.raises(ValueError, match="unknown TrainCfg field"):
        make_train_cfg("paper", betaa=1)
    with pytest.raises(ValueError, match="unknown preset"):
        make_train_cfg("gpu")
    cfg = make_train_cfg("paper")
    cfg.algorithm.estimator_beta = 1.5
    with pytest.raises(ValueError, match="estimator_beta"):
        cfg.validate()


def test_task_and_robot_names_are_the_envs():
    from omninet_robots import ROBOTS as SPECS

    from omninet_gym.tasks import TASKS as ENV_TASKS
    from omninet_rl.config import ROBOTS, TASKS

    assert TASKS == ENV_TASKS and set(ROBOTS) == set(SPECS)
