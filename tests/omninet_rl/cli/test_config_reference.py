"""docs/configuration.md: generated from the config dataclasses, checked in, and complete."""

from __future__ import annotations

from omninet_gym import make_cfg
from omninet_rl.cli.config_reference import COMMAND, REFERENCE_PATH, generate, main, summary
from omninet_rl.config import TrainCfg
from omninet_rl.overrides.fielddocs import leaf_fields


def test_checked_in_reference_is_current():
    """The staleness check CI runs: regenerate the file with the command in the message when this fails."""
    assert REFERENCE_PATH.exists(), f"docs/configuration.md is missing: run `{COMMAND}`"
    assert REFERENCE_PATH.read_text(encoding="utf-8") == generate(), f"docs/configuration.md is stale: run `{COMMAND}`"
    assert main(["--check"]) == 0


def test_reference_lists_every_leaf_once_per_table():
    text = generate()
    assert text == generate()  # deterministic
    rows = [line.split(" | ")[0] for line in text.splitlines() if line.startswith("`--")]
    for cfg, prefix in ((make_cfg("jump", "go2"), "env"), (TrainCfg(), "train")):
        for leaf in leaf_fields(cfg):
            assert f"`--{prefix}.{leaf.path}`" in rows, leaf.path
    trot_rewards = [leaf for leaf in leaf_fields(make_cfg("trot", "go2")) if leaf.group == "rewards"]
    assert all(f"`--env.{leaf.path}`" in rows for leaf in trot_rewards)
    assert "python train.py --env.commands.height 0.4 0.6" in text and COMMAND in text
    assert len(text.split()) <= 3000


def test_summary_cuts_long_sentences_at_a_clause():
    assert summary("Short one. Second sentence.") == "Short one."
    long = "The training recipe (``omninet_gym.recipes``) this run follows, by name; None: the preset alone, or more."
    assert summary(long, max_words=12) == "The training recipe (`omninet_gym.recipes`) this run follows, by name…"
    assert summary("a (b c d e f g h i j) k", max_words=4) == "a (b c d e f g h i j) k"  # no balanced cut: whole
