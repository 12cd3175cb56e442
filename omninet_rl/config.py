"""Typed training configuration of the OmniNet learner, its presets, and the conversion to rsl-rl's dict.

Every number from the paper or the authors' release appears once, here, with its source. ``TrainCfg.to_rsl_rl()``
produces the flat dict ``rsl_rl.runners.OnPolicyRunner`` expects (5.5.1 layout: no "runner" sub-dict; models and
algorithm by ``class_name`` string so the dict stays YAML-serialisable). This module does not import rsl_rl.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from omninet_robots import ROBOTS as ROBOT_SPECS

from omninet_rl.modules.estimator import OBS_VARIANTS, estimate_index

TASKS: tuple[str, ...] = ("jump", "trot")
"""Task names (the same as ``omninet_gym.registry.task_names()``; kept here so this module imports without MuJoCo, and
a test checks the two agree)."""
ROBOTS: tuple[str, ...] = tuple(ROBOT_SPECS)
"""Robot names: the specs of ``omninet_robots``."""
LOGGERS = ("tensorboard", "wandb")
PRESETS = ("paper", "cpu", "trot")
PRESET_TASKS = {"trot": "trot"}
"""Presets that train one task only."""

ALGORITHM_CLASS = "omninet.EstimatorPPO"
ACTOR_CLASS = "omninet.EstimatorActorModel"
SYMMETRY_FUNC = "omninet.mirror_augment"
CRITIC_CLASS = "rsl_rl.MLPModel"
"""Registry keys of the classes the rsl-rl config names (``omninet_rl.rsl.registry``): checkpoints store these."""


@dataclass
class NetworkCfg:
    """Sizes of the three networks (paper III-A)."""

    actor_hidden_dims: list[int] = field(default_factory=lambda: [512, 256, 128])
    """Actor MLP hidden layers; paper [512, 256, 128, 12]."""
    critic_hidden_dims: list[int] = field(default_factory=lambda: [512, 256, 128])
    """Critic MLP hidden layers; paper [512, 256, 128, 1]."""
    activation: str = "elu"
    """Actor and critic hidden activation (paper: ELU)."""
    estimator_hidden_dims: list[int] = field(default_factory=lambda: [258, 128])
    """Estimator hidden layers; paper [258, 128, 10]."""
    estimator_activation: str = "relu"
    """Estimator hidden activation (paper: ReLU); the 10-output head is linear (docs/notes/sources.md §S11 #9)."""
    init_std: float = 1.0
    """Initial std of the Gaussian policy (authors' init_noise_std, docs/notes/sources.md §S7)."""
    obs_normalization: bool = True
    """Running mean/std normalisation of the actor's o_t and of the critic input (rsl-rl EmpiricalNormalization)."""
    history_normalization: bool = True
    """Separate running normalisation of the 920-D history before the estimator."""


@dataclass
class AlgorithmCfg:
    """PPO hyper-parameters (docs/notes/sources.md §S7, the authors' legged_gym values) plus the estimator weight β."""

    estimator_beta: float = 0.5
    """β of eq. 4: Loss = β·L_reg + (1−β)·L_policy (paper: 0.5)."""
    num_learning_epochs: int = 5
    """Epochs over each rollout."""
    num_mini_batches: int = 4
    """Mini-batches per epoch (4096·24/4 = 24 576 samples each at paper size)."""
    clip_param: float = 0.2
    """PPO ratio clip ε (also the value clip)."""
    gamma: float = 0.99
    """Discount."""
    lam: float = 0.95
    """GAE λ."""
    value_loss_coef: float = 1.0
    """Weight of the value loss inside L_policy."""
    entropy_coef: float = 0.01
    """Weight of the entropy bonus inside L_policy."""
    learning_rate: float = 1.0e-3
    """Initial Adam learning rate (adapted by the KL schedule)."""
    estimator_learning_rate: float | None = None
    """The estimator's own fixed Adam learning rate; None (the paper): it shares the KL-adapted rate."""
    estimator_height_network: bool = False
    """The base height (``base_z``) from a network of its own, a copy of the estimator when it is attached (at a
    recipe stage's start, or set here: at the first rollout step, after any checkpoint is loaded), trained on L_reg
    alone: the actor reads it detached (False, the paper: the estimator's channel 0, with the policy gradient).
    Once attached it stays."""
    height_network_learning_rate: float | None = None
    """The base height's own network's fixed Adam learning rate (with ``estimator_height_network``); None: it
    trains in the estimator's group, at the estimator's rate."""
    policy_std_max: float | None = None
    """Upper bound on the Gaussian policy's std (every action dimension), enforced when set and after every
    optimizer step and checkpoint load; None (the paper): unbounded. The deployed policy acts with the mean action:
    a small std keeps the rollouts close to it (docs/notes/training.md, "The `steady` stage")."""
    max_grad_norm: float = 1.0
    """Gradient-norm clip, applied to actor+estimator and to the critic separately (rsl-rl 5.5.1)."""
    schedule: str = "adaptive"
    """"adaptive" (KL-driven lr) or "fixed"."""
    desired_kl: float = 0.01
    """Target KL of the adaptive schedule."""
    use_clipped_value_loss: bool = True
    """Clip the value loss around the rollout values."""
    normalize_advantage_per_mini_batch: bool = False
    """False: normalise advantages over the whole rollout (authors)."""
    use_mixed_precision: bool = False
    """bf16 autocast for the update's forward pass (rsl-rl 5.5.1); ~2x faster on a CPU with AMX."""
    symmetry: bool = False
    """rsl-rl's left/right mirror data augmentation (``omninet_rl.modules.symmetry``): every mini-batch also trains on
    its mirrored copy (twice the samples per simulated step, twice the update cost)."""
    rollout_mixed_precision: bool = False
    """bf16 autocast for the rollout's policy and value inference too (actions, values and log-probs stored in
    fp32); the update then compares log-probs computed at the same precision."""
    fused_optimizer: bool = True
    """Adam's fused kernel (``torch.optim.Adam(fused=True)``): the same update rule in one pass over the parameters
    instead of a loop of small ops (docs/notes/benchmarks.md: about 4x faster optimizer steps on the CPU)."""


@dataclass
class TrainCfg:
    """Everything ``train.py`` resolves before building the runner; dumped as YAML into the run folder."""

    task: str = "jump"
    """Env task: "jump" or "trot"."""
    robot: str = "go2"
    """Env robot: "go2" or "aliengo"."""
    preset: str = "paper"
    """Name of the preset these values came from (one of ``PRESETS``); informational once resolved."""
    obs_variant: str = "ours"
    """Actor input of paper Fig. 9: "ours" | "no-vel" | "only-vel" | "pure-ppo"."""
    num_envs: int = 4096
    """Parallel envs (per rank under torchrun)."""
    max_iterations: int = 5000
    """PPO iterations to run in this invocation (paper: 5000 "episodes")."""
    chain_total: bool = False
    """``max_iterations`` is the whole run's length (a recipe's total): a ``--resume`` without ``--max-iterations``
    runs only what is left of it (up to iteration ``max_iterations - 1``)."""
    num_steps_per_env: int = 24
    """Rollout length per iteration (docs/notes/sources.md §S7)."""
    save_interval: int = 50
    """Checkpoint (and export) every this many iterations, and once at the end (authors: 50)."""
    seed: int = 1
    """Base seed; rank r under torchrun uses seed + r (authors' default 1)."""
    device: str = "cpu"
    """Torch device of learner and env, e.g. "cpu", "cuda", "cuda:0"."""
    logger: str = "tensorboard"
    """"tensorboard" or "wandb" (the latter needs the wandb package)."""
    wandb_project: str = "omninet"
    """W&B project name when logger is "wandb"."""
    run_name: str = ""
    """Suffix of the run folder ``<timestamp>_<run_name>``; printed on the console."""
    init_at_random_ep_len: bool = True
    """Start envs at random episode lengths so resets do not stay synchronised (rsl-rl/legged_gym default)."""
    check_for_nan: bool = True
    """Let rsl-rl check every env step for NaNs."""
    torch_threads: int | None = None
    """``torch.set_num_threads`` for the learner; None keeps torch's default (one per core)."""
    recipe: str | None = None
    """The training recipe (``omninet_gym.tasks.<task>.config.<robot>``) this run follows, by name; None: the preset
    alone (the trot task, or ``--recipe none``). With a recipe ``max_iterations`` is the recipe's total."""
    env_fields: dict[str, Any] = field(default_factory=dict)
    """``EnvCfg`` fields by dotted path (``--env.<path> VALUE``: ``{"commands.height": (0.4, 0.6)}``), set on every
    env the run builds, each recipe stage's included (they win over a stage's deltas)."""
    init_policy: str | None = None
    """An exported ONNX policy whose actor and estimator start the run (a fine-tune; not with ``--resume``; in place
    of a recipe's warm start); ``shipped`` = the robot's shipped policy of the task (``omninet_rl.training.start``)."""
    init_policy_std: float = 0.3
    """Policy std set after ``init_policy`` is loaded (exploration around the loaded mean)."""
    init_policy_learning_rate: float = 1e-4
    """PPO learning rate after ``init_policy`` is loaded: a fresh Adam at 1e-3 undoes a loaded policy in one update
    (docs/training.md); the KL schedule adapts it from there."""
    critic_warmup_iterations: int = 20
    """First iterations of a run started from ``init_policy`` that train only the value function (an export has no
    critic: advantages from an untrained one would push the loaded policy anywhere)."""
    algorithm: AlgorithmCfg = field(default_factory=AlgorithmCfg)
    """PPO and β."""
    network: NetworkCfg = field(default_factory=NetworkCfg)
    """Network sizes."""

    def validate(self) -> TrainCfg:
        """Raise ValueError naming the bad field; returns self for chaining."""
        checks = {"task": TASKS, "robot": ROBOTS, "logger": LOGGERS, "preset": PRESETS}
        for name, valid in checks.items():
            if getattr(self, name) not in valid:
                raise ValueError(f"unknown {name} {getattr(self, name)!r}; valid: {list(valid)}")
        need = PRESET_TASKS.get(self.preset, self.task)
        if self.task != need:
            raise ValueError(f"preset {self.preset!r} trains the {need} task, got task {self.task!r} "
                             f"(use --task {need})")
        if self.obs_variant not in OBS_VARIANTS:
            raise ValueError(f"unknown obs_variant {self.obs_variant!r}; valid: {list(OBS_VARIANTS)}")
        for name in ("num_envs", "num_steps_per_env", "save_interval"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.max_iterations < 0:
            raise ValueError(f"max_iterations must be >= 0, got {self.max_iterations}")
        if not 0.0 <= self.algorithm.estimator_beta <= 1.0:
            raise ValueError(f"estimator_beta must be in [0, 1], got {self.algorithm.estimator_beta}")
        lr = self.algorithm.estimator_learning_rate
        if lr is not None and not 0.0 < lr < 1.0:
            raise ValueError(f"estimator_learning_rate must be in (0, 1) or None, got {lr}")
        lr = self.algorithm.height_network_learning_rate
        if lr is not None and not 0.0 < lr < 1.0:
            raise ValueError(f"height_network_learning_rate must be in (0, 1) or None, got {lr}")
        std_max = self.algorithm.policy_std_max
        if std_max is not None and not std_max > 0.0:
            raise ValueError(f"policy_std_max must be > 0 or None, got {std_max}")
        batch = self.num_envs * self.num_steps_per_env
        if batch < self.algorithm.num_mini_batches:
            raise ValueError(f"num_envs*num_steps_per_env = {batch} is smaller than num_mini_batches")
        return self

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (for YAML and checkpoints)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainCfg:
        """Inverse of :meth:`to_dict` (unknown keys raise TypeError)."""
        d = dict(d)
        alg = AlgorithmCfg(**d.pop("algorithm", {}))
        net = NetworkCfg(**d.pop("network", {}))
        return cls(**d, algorithm=alg, network=net)

    def to_rsl_rl(self) -> dict[str, Any]:
        """The flat rsl-rl 5.5.1 train_cfg dict for ``OnPolicyRunner``."""
        self.validate()
        net, alg = self.network, self.algorithm
        if self.logger == "wandb":
            logger: Any = {"class_name": "WandbLogWriter", "project_name": self.wandb_project}
        else:
            logger = "tensorboard"
        return {
            "num_steps_per_env": self.num_steps_per_env,
            "save_interval": self.save_interval,
            "run_name": self.run_name or None,
            "logger": logger,
            "check_for_nan": self.check_for_nan,
            "obs_groups": {
                "actor": ["policy"],  # o_t (46); the estimates are prepended inside the actor model -> 56
                "critic": ["estimator_target", "policy", "height_scan"],  # s_t of eq. 3: 10 + 46 + 187 = 243
                "estimator": ["history"],  # o_t^H, 20 x 46 = 920
                "estimator_target": ["estimator_target"],  # ground truth P_CoM, H_feet, v (10)
            },
            "algorithm": {"class_name": ALGORITHM_CLASS,
                          **{k: v for k, v in dataclasses.asdict(alg).items() if k != "symmetry"},
                          "symmetry_cfg": {"use_data_augmentation": True, "use_mirror_loss": False,
                                           "data_augmentation_func": SYMMETRY_FUNC} if alg.symmetry else None},
            "actor": {
                "class_name": ACTOR_CLASS,
                "hidden_dims": list(net.actor_hidden_dims),
                "activation": net.activation,
                "obs_normalization": net.obs_normalization,
                "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": net.init_std},
                "estimator_hidden_dims": list(net.estimator_hidden_dims),
                "estimator_activation": net.estimator_activation,
                "history_normalization": net.history_normalization,
                "estimate_index": estimate_index(self.obs_variant),
                "obs_variant": self.obs_variant,
            },
            "critic": {
                "class_name": CRITIC_CLASS,
                "hidden_dims": list(net.critic_hidden_dims),
                "activation": net.activation,
                "obs_normalization": net.obs_normalization,
            },
        }


def _paper(robot: str) -> TrainCfg:
    # paper III-A: 4096 envs, 5000 iterations; PPO values of docs/notes/sources.md §S7; fp32 as the authors trained
    return TrainCfg(preset="paper", num_envs=4096, max_iterations=5000)


def native_bf16() -> bool:
    """Whether this CPU computes bf16 matmuls natively (AVX-512 BF16 or AMX): there bf16 autocast roughly halves a
    PPO update; elsewhere (AVX2 only) it is emulated and many times slower than fp32 (docs/notes/benchmarks.md)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            flags = next((line for line in f if line.startswith("flags")), "").split()
    except OSError:
        return False
    return "avx512_bf16" in flags or "amx_bf16" in flags


def _cpu(robot: str) -> TrainCfg:
    # Sized for a 2-core CPU; numbers and reasoning in docs/notes/design.md ("Configuration and presets").
    # 1024 envs x 24 steps = 24 576 samples/iteration, mini-batches of 6 144; bf16 autocast for the update where the
    # CPU has native bf16, fp32 elsewhere.
    cfg = TrainCfg(preset="cpu", num_envs=1024, max_iterations=1500, device="cpu")
    cfg.algorithm.use_mixed_precision = native_bf16()
    return cfg


def _trot(robot: str) -> TrainCfg:
    # The trot partner on a CPU (docs/notes/training.md, "The trot partner"): the cpu preset's update at 512 envs (a
    # trot needs fewer samples per iteration than a jump; the estimator frame is the trot task's own, OmniTrot-*); with
    # --init-policy a critic warm-up first. The task stays a flag: python train.py --task trot --preset trot.
    cfg = _cpu(robot)
    cfg.preset = "trot"
    cfg.task = "trot"
    cfg.num_envs = 512
    cfg.max_iterations = 1500
    return cfg


def make_train_cfg(preset: str = "paper", **overrides: Any) -> TrainCfg:
    """A preset with top-level field overrides applied (``None`` values are ignored), validated."""
    makers = {"paper": _paper, "cpu": _cpu, "trot": _trot}
    if preset not in makers:
        raise ValueError(f"unknown preset {preset!r}; valid: {list(makers)}")
    robot = overrides.get("robot") or "go2"
    if robot not in ROBOT_SPECS:
        raise ValueError(f"unknown robot {robot!r}; valid robots: {sorted(ROBOT_SPECS)}")
    cfg = makers[preset](robot)
    for key, value in overrides.items():
        if value is None:
            continue
        if not hasattr(cfg, key) or key in ("algorithm", "network"):
            raise ValueError(f"unknown TrainCfg field {key!r}")
        setattr(cfg, key, value)
    return cfg.validate()
