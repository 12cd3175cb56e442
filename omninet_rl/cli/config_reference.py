"""Generate ``docs/configuration.md``: every ``--env.*`` / ``--train.*`` flag with its type, default and doc.

Usage::

    python -m omninet_rl.cli.config_reference           # print the reference
    python -m omninet_rl.cli.config_reference --write   # (re)write docs/configuration.md
    python -m omninet_rl.cli.config_reference --check   # exit 1 if docs/configuration.md is stale (CI)

The tables come from the config dataclasses themselves (:mod:`omninet_rl.overrides.fielddocs`): one per config class,
the env as declared for ``OmniJump-Go2-v0`` (plus the rewards of ``OmniTrot-Go2-v0``), the training config as
``TrainCfg()``. The output depends on nothing but the code, so it is byte-for-byte reproducible.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from omninet_gym import make_cfg
from omninet_rl.config import TrainCfg
from omninet_rl.overrides.apply import format_value
from omninet_rl.overrides.fielddocs import Leaf, leaf_fields, skipped_fields, type_name

REFERENCE_PATH = Path(__file__).resolve().parents[2] / "docs" / "configuration.md"
"""The checked-in reference (``docs/configuration.md`` of the repository)."""
COMMAND = "python -m omninet_rl.cli.config_reference --write"
"""The command that regenerates it."""

SUMMARY_WORDS = 14
"""Descriptions longer than this many words are cut at a clause boundary and end in "…" (``--help-config`` and
the dataclass docstrings have them whole)."""

_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z])")
_OPEN, _CLOSE = "([{", ")]}"
_WEAK_ENDS = frozenset("a an and are at by for in is of on or the to with".split())


def first_sentence(doc: str) -> str:
    """The first sentence of a docstring paragraph (up to a ``.``, ``!`` or ``?`` followed by a capital)."""
    return _SENTENCE_END.split(doc.strip(), maxsplit=1)[0]


def summary(doc: str, max_words: int = SUMMARY_WORDS) -> str:
    """The first sentence of ``doc`` (RST ````code```` turned into Markdown ```code```), at most ``max_words`` words.

    A longer sentence is cut within the limit, outside brackets and code: after its last ``;`` in the second half,
    else its last ``,`` or ``:`` there, else after the last word that is not an article or preposition; the cut
    is marked with "…". A sentence with no such place stays whole.
    """
    words = first_sentence(doc.replace("``", "`")).split()
    if len(words) <= max_words:
        return " ".join(words)
    depth, code = 0, False
    cuts: dict[str, int] = {";": 0, ",": 0, "": 0}  # last balanced cut by the punctuation that ends it
    for i, word in enumerate(words[:max_words], 1):
        depth += sum(word.count(c) for c in _OPEN) - sum(word.count(c) for c in _CLOSE)
        code ^= word.count("`") % 2 == 1
        if depth == 0 and not code:
            if word[-1] == ";":
                cuts[";"] = i
            elif word[-1] in ",:":
                cuts[","] = i
            elif word.lower() not in _WEAK_ENDS:
                cuts[""] = i
    half = max_words // 2
    cut = cuts[";"] if cuts[";"] > half else cuts[","] if cuts[","] > half else cuts[""]
    if cut == 0:
        return " ".join(words)
    return " ".join(words[:cut]).rstrip(",;:") + "…"


def _md(text: str) -> str:
    """Text as a Markdown table cell: RST ````code```` -> ```code```, ``|`` and ``*`` escaped."""
    parts = text.replace("``", "`").split("`")
    for i in range(0, len(parts), 2):  # outside code spans
        parts[i] = parts[i].replace("*", r"\*")
    return "`".join(parts).replace("|", r"\|")


def _row(prefix: str, leaf: Leaf) -> str:
    default = format_value(leaf.default)
    return f"`--{prefix}.{leaf.path}` | {_md(type_name(leaf.type))} | `{_md(default)}` | {_md(summary(leaf.doc))}"


def _tables(prefix: str, leaves: list[Leaf], level: str = "###") -> list[str]:
    """One table per (group, owner) of ``leaves``, in order of first appearance."""
    groups: dict[tuple[str, str], list[Leaf]] = {}
    for leaf in leaves:
        groups.setdefault((leaf.group, leaf.owner.__name__), []).append(leaf)
    lines: list[str] = []
    for (group, owner), rows in groups.items():
        where = f"--{prefix}.{group}.*" if group else f"--{prefix}.*"
        lines += [f"{level} `{owner}` (`{where}`)", "", "Flag | Type | Default | Description", "---|---|---|---",
                  *(_row(prefix, leaf) for leaf in rows), ""]
    return lines


def generate() -> str:
    """The text of ``docs/configuration.md`` (deterministic: the same code gives the same bytes)."""

    jump, trot = make_cfg("jump", "go2"), make_cfg("trot", "go2")
    env_leaves, trot_leaves = leaf_fields(jump), leaf_fields(trot)
    train_cfg = TrainCfg()
    train_leaves = leaf_fields(train_cfg)
    jump_defaults = {leaf.path: leaf.default for leaf in env_leaves}
    trot_rewards = [leaf for leaf in trot_leaves if leaf.group == "rewards"]
    trot_other = [leaf for leaf in trot_leaves if leaf.group not in ("rewards", "")
                  and leaf.path in jump_defaults and jump_defaults[leaf.path] != leaf.default]
    skipped = [(f"env.{s.path}", s.reason) for s in skipped_fields(jump)]
    skipped += [(f"train.{s.path}", s.reason) for s in skipped_fields(train_cfg)]
    lines = [
        "# Configuration reference",
        "",
        f"<!-- Generated by `{COMMAND}` from the config dataclasses' docstrings; do not edit by hand. "
        "CI runs it with `--check`. -->",
        "",
        "Every field of the env config (`omninet_gym.config.EnvCfg`) and of the training config "
        "(`omninet_rl.config.TrainCfg`) is a command-line flag, named by its dotted path:",
        "",
        "```bash",
        "python train.py --env.commands.height 0.4 0.6 --env.rewards.successful_jump.weight 30 \\",
        "    --train.algorithm.entropy_coef 0.002",
        "```",
        "",
        "`--flag VALUE` and `--flag=VALUE` both work; a tuple takes its values separated by spaces, a bool "
        "`true`/`false` (a bare flag is `true`), an optional field `none`. `--help-config` lists the flags with their "
        "whole docstrings; below is the first sentence of each. Defaults are those of `OmniJump-Go2-v0` and of "
        "`TrainCfg()`; the task, robot and preset of a run change some of them.",
        "",
        "## Env (`--env.*`, `OmniJump-Go2-v0`)",
        "",
        *_tables("env", env_leaves),
        "### Trot task (`OmniTrot-Go2-v0`)",
        "",
        "The same fields; its defaults that differ from the jump task: "
        + ", ".join(f"`--env.{leaf.path}` `{_md(format_value(leaf.default))}`" for leaf in trot_other)
        + ". Its rewards replace the jump rewards:",
        "",
        *_tables("env", trot_rewards, level="####"),
        "## Training (`--train.*`)",
        "",
        *_tables("train", train_leaves),
        "## Not settable by a flag",
        "",
        *(f"- `{path}` ({_md(reason)})" for path, reason in skipped),
        "- `RewardTerm.func` of every reward term (a function)",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print, write (``--write``) or check (``--check``) ``docs/configuration.md``.

    Returns:
        0, or 1 when ``--check`` finds the file missing or different from the generated text.
    """
    parser = argparse.ArgumentParser(prog="python -m omninet_rl.cli.config_reference",
                                     description="Generate docs/configuration.md from the config dataclasses.")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help=f"write {REFERENCE_PATH.name} into docs/")
    mode.add_argument("--check", action="store_true", help="exit 1 if the checked-in file is stale or missing")
    args = parser.parse_args(argv)
    text = generate()
    if args.write:
        REFERENCE_PATH.write_text(text, encoding="utf-8", newline="\n")
        print(f"wrote {REFERENCE_PATH} ({len(text.split())} words)")
    elif args.check:
        current = REFERENCE_PATH.read_text(encoding="utf-8") if REFERENCE_PATH.exists() else None
        if current != text:
            state = "missing" if current is None else "stale"
            print(f"docs/configuration.md is {state}: run `{COMMAND}` and commit it", file=sys.stderr)
            return 1
        print("docs/configuration.md is up to date")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
