"""Command-line flags generated from the config dataclasses: ``--env.<path>`` and ``--train.<path>``.

Every leaf of a config tree (:func:`omninet_rl.overrides.fielddocs.leaf_fields`) gets a flag named by its dotted path,
e.g. ``--env.commands.height 0.4 0.6``, ``--env.terrain.type rough``, ``--env.rewards.successful_jump.weight=30`` or
``--train.algorithm.entropy_coef 0.002``. The flags stay out of plain ``--help`` (one line per config says they
exist); ``--help-config`` prints them all, grouped by config class, with their docstrings and defaults. Given flags
come back from :func:`config_overrides` as a ``{dotted.path: value}`` dict, which :func:`apply_overrides` applies to a
copy of the config. Standard library only.

Example::

    parser = argparse.ArgumentParser()
    add_config_args(parser, "env", variant_cfg("jump", "go2"), "env config")
    args = parser.parse_args(["--env.commands.height", "0.4", "0.6"])
    cfg = apply_overrides(variant_cfg("jump", "go2"), config_overrides(args, "env"))
"""

from __future__ import annotations

import argparse
import sys
import typing
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

from omninet_rl.overrides.apply import format_value, parse_value, sequence_args
from omninet_rl.overrides.fielddocs import Leaf, leaf_fields, optional_inner

T = TypeVar("T")


HELP_CONFIG = "--help-config"


@dataclass(frozen=True)
class _Section:
    prefix: str
    title: str
    leaves: tuple[Leaf, ...]


_SECTIONS: weakref.WeakKeyDictionary[argparse.ArgumentParser, list[_Section]] = weakref.WeakKeyDictionary()
_HELP_ADDED: weakref.WeakSet[argparse.ArgumentParser] = weakref.WeakSet()


class _LeafAction(argparse.Action):
    """Stores the converted value of one config leaf; a conversion error is an argparse usage error."""

    def __init__(self, option_strings: Sequence[str], dest: str, leaf_type: Any = str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, **kwargs)
        self.leaf_type = leaf_type

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: str | Sequence[Any] | None, option_string: str | None = None) -> None:
        tokens = [] if values is None else [values] if isinstance(values, str) else [str(v) for v in values]
        try:
            value = True if self.leaf_type is bool and not tokens else parse_value(tokens, self.leaf_type)
        except ValueError as err:
            raise argparse.ArgumentError(self, str(err)) from None
        setattr(namespace, self.dest, value)


def _metavar(tp: Any) -> str:
    inner = optional_inner(tp)
    if inner is not None:  # a sequence shows its items; none is named by the help's default or type
        return _metavar(inner) if sequence_args(inner) else f"{_metavar(inner)}|none"
    seq = sequence_args(tp)
    if seq is not None:
        return _metavar(seq[0])
    if typing.get_origin(tp) is Literal:
        return "{" + ",".join(str(a) for a in typing.get_args(tp)) + "}"
    return getattr(tp, "__name__", "value").upper()


def _nargs(tp: Any) -> str | int | None:
    if tp is bool:
        return "?"  # a bare --flag is true
    inner = optional_inner(tp)
    seq = sequence_args(tp if inner is None else inner)
    if seq is None:
        return None
    return seq[1] if seq[1] is not None and inner is None else "+"


def _help(leaf: Leaf) -> str:
    text = f"{leaf.doc} (default: {format_value(leaf.default)})"
    return text.replace("``", "").replace("%", "%%").strip()


def _add_leaf(group: argparse._ArgumentGroup, prefix: str, leaf: Leaf, visible: bool) -> None:
    name = f"{prefix}.{leaf.path}"
    group.add_argument(f"--{name}", dest=name, action=_LeafAction, leaf_type=leaf.type, nargs=_nargs(leaf.type),
                       metavar=_metavar(leaf.type), default=argparse.SUPPRESS,
                       help=_help(leaf) if visible else argparse.SUPPRESS)


def add_config_args(parser: argparse.ArgumentParser, prefix: str, root: type | object, title: str) -> None:
    """Add one hidden flag ``--<prefix>.<dotted.path>`` per leaf of a config tree, and ``--help-config``.

    Args:
        parser: The parser to extend.
        prefix: First component of every flag (``env``, ``train``); also the namespace key prefix.
        root: The config dataclass or instance (an instance resolves ``Any`` fields, e.g. an env's rewards class,
            and gives the defaults shown in the help).
        title: Title of the argument group (plain ``--help`` shows it with a one-line pointer to ``--help-config``).

    Flags default to ``argparse.SUPPRESS`` (only given flags reach the namespace); their values are converted and
    checked at parse time (a bad value is a usage error naming the expected type).
    """
    leaves = tuple(leaf_fields(root))
    cls = root if isinstance(root, type) else type(root)
    group = parser.add_argument_group(
        title, f"--{prefix}.<path> VALUE sets any of the {len(leaves)} fields of {cls.__name__}; "
               f"{HELP_CONFIG} lists them.")
    for leaf in leaves:
        _add_leaf(group, prefix, leaf, visible=False)
    _SECTIONS.setdefault(parser, []).append(_Section(prefix, title, leaves))
    add_help_config(parser)


def format_config_help(parser: argparse.ArgumentParser) -> str:
    """The ``--help-config`` text of a parser: every config flag with its doc, type and default, one group per
    config class, in the order :func:`add_config_args` added them."""
    listing = argparse.ArgumentParser(prog=parser.prog, usage=argparse.SUPPRESS, add_help=False,
                                      formatter_class=parser.formatter_class,
                                      description=f"Config flags of {parser.prog}: --flag VALUE or --flag=VALUE; "
                                                  "a tuple takes its values separated by spaces, a bool true/false "
                                                  "(a bare flag: true), an optional field none.")
    for section in _SECTIONS.get(parser, []):
        groups: dict[str, argparse._ArgumentGroup] = {}
        for leaf in section.leaves:
            if leaf.group not in groups:
                where = f"--{section.prefix}.{leaf.group}.*" if leaf.group else f"--{section.prefix}.*"
                groups[leaf.group] = listing.add_argument_group(f"{section.title}: {where} ({leaf.owner.__name__})")
            _add_leaf(groups[leaf.group], section.prefix, leaf, visible=True)
    return listing.format_help()


class _HelpConfigAction(argparse.Action):
    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: str | Sequence[Any] | None, option_string: str | None = None) -> None:
        sys.stdout.write(format_config_help(parser))
        parser.exit(0)


def add_help_config(parser: argparse.ArgumentParser) -> None:
    """Add ``--help-config`` (print :func:`format_config_help` and exit 0) unless the parser has it already."""
    if parser not in _HELP_ADDED:
        _HELP_ADDED.add(parser)
        parser.add_argument(HELP_CONFIG, action=_HelpConfigAction,
                            help="list the --env.* / --train.* config flags with their docs and defaults, and exit")


def config_overrides(namespace: argparse.Namespace, prefix: str) -> dict[str, Any]:
    """The config flags given on the command line.

    Args:
        namespace: Parsed arguments of a parser extended by :func:`add_config_args`.
        prefix: The prefix passed to :func:`add_config_args` (``env``, ``train``).

    Returns:
        Dotted path (without the prefix) -> converted value, in command-line order; flags not given are absent.
    """
    head = f"{prefix}."
    return {key[len(head):]: value for key, value in vars(namespace).items() if key.startswith(head)}


__all__ = ["add_config_args", "add_help_config", "config_overrides", "format_config_help"]
