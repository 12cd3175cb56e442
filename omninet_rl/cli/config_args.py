"""Command-line flags generated from the config dataclasses: ``--env.<path>`` and ``--train.<path>``.

Every leaf of a config tree (:func:`omninet_rl.cli.fielddocs.leaf_fields`) gets a flag named by its dotted path, e.g.
``--env.commands.height 0.4 0.6``, ``--env.terrain.type rough``, ``--env.rewards.successful_jump.weight=30`` or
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
import copy
import dataclasses
import difflib
import sys
import typing
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

from .fielddocs import REWARD_TERM, Leaf, leaf_fields, optional_inner, type_name

T = TypeVar("T")

TRUE_WORDS = ("true", "1", "yes", "y", "on")
FALSE_WORDS = ("false", "0", "no", "n", "off")
NONE_WORDS = ("none", "null")
"""Values (any case) that a bool flag reads as True / False, and an ``X | None`` flag as None."""

HELP_CONFIG = "--help-config"


@dataclass(frozen=True)
class _Section:
    prefix: str
    title: str
    leaves: tuple[Leaf, ...]


_SECTIONS: weakref.WeakKeyDictionary[argparse.ArgumentParser, list[_Section]] = weakref.WeakKeyDictionary()
_HELP_ADDED: weakref.WeakSet[argparse.ArgumentParser] = weakref.WeakSet()


# --- values -------------------------------------------------------------------------------------------------------


def _sequence_args(tp: Any) -> tuple[type, int | None] | None:
    """(item type, fixed length or None) of a tuple / list leaf type, else None."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is tuple and args:
        if len(args) == 2 and args[1] is Ellipsis:
            return args[0], None
        return args[0], len(args)
    if origin is list and len(args) == 1:
        return args[0], None
    return None


def format_value(value: Any) -> str:
    """A value as it is typed on the command line: ``0.45 0.7``, ``true``, ``none``; ``required`` for MISSING."""
    if value is dataclasses.MISSING:
        return "required"
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (tuple, list)):
        return " ".join(format_value(v) for v in value)
    if isinstance(value, str):
        return value if value and not any(c.isspace() for c in value) else repr(value)
    return repr(value)


def _expected(tp: Any) -> str:
    seq = _sequence_args(optional_inner(tp) or tp)
    if seq is not None and seq[1] is not None:
        return f"{type_name(tp)} ({seq[1]} values)"
    return type_name(tp)


def _parse_scalar(text: str, tp: Any) -> Any:
    if tp is bool:
        if text.lower() in TRUE_WORDS:
            return True
        if text.lower() in FALSE_WORDS:
            return False
        raise ValueError(text)
    if typing.get_origin(tp) is Literal:
        for choice in typing.get_args(tp):
            try:
                if _parse_scalar(text, type(choice)) == choice:
                    return choice
            except ValueError:
                continue
        raise ValueError(text)
    return tp(text)  # int, float, str: their own constructors raise ValueError


def parse_value(tokens: Sequence[str], tp: Any) -> Any:
    """Convert command-line tokens to a value of a leaf type.

    Args:
        tokens: The strings given after the flag; a sequence leaf also takes one comma-separated token.
        tp: The leaf's type (see :func:`omninet_rl.cli.fielddocs.is_leaf_type`).

    Returns:
        The converted value (tuples for tuple types, None for ``none`` / ``null`` where the type allows it).

    Raises:
        ValueError: naming the expected type and the tokens, when they do not convert.
    """
    tokens = list(tokens)
    inner = optional_inner(tp)
    if inner is not None:
        if len(tokens) == 1 and tokens[0].lower() in NONE_WORDS:
            return None
        try:
            return parse_value(tokens, inner)
        except ValueError:
            _bad(tokens, tp)
    seq = _sequence_args(tp)
    if seq is not None:
        item, length = seq
        if len(tokens) == 1 and "," in tokens[0]:
            tokens = [t for t in tokens[0].split(",") if t]
        if not tokens or (length is not None and len(tokens) != length):
            _bad(tokens, tp)
        try:
            items = [_parse_scalar(t, item) for t in tokens]
        except ValueError:
            _bad(tokens, tp)
        return list(items) if typing.get_origin(tp) is list else tuple(items)
    if len(tokens) != 1:
        _bad(tokens, tp)
    try:
        return _parse_scalar(tokens[0], tp)
    except ValueError:
        _bad(tokens, tp)


def _bad(tokens: Sequence[str], tp: Any) -> typing.NoReturn:
    raise ValueError(f"expected {_expected(tp)}, got {' '.join(tokens)!r}")


def coerce_value(value: Any, tp: Any, path: str = "") -> Any:
    """Check (and normalise) a Python value against a leaf type, as :func:`apply_overrides` does.

    Args:
        value: The value; a str for a non-str type is parsed like command-line tokens (split on whitespace).
        tp: The leaf's type.
        path: Dotted path named in the error message.

    Returns:
        The value, with ints widened to float for float fields and lists turned into tuples for tuple fields.

    Raises:
        ValueError: naming ``path``, the expected type and the value.
    """
    inner = optional_inner(tp)
    base = inner if inner is not None else tp
    if isinstance(value, str) and base is not str:
        try:
            return parse_value(value.split() if _sequence_args(base) else [value], tp)
        except ValueError:
            pass
    elif value is None and inner is not None:
        return None
    elif base is bool and isinstance(value, bool):
        return value
    elif base is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    elif base is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    elif base is str and isinstance(value, str):
        return value
    elif typing.get_origin(base) is Literal and value in typing.get_args(base):
        return value
    elif (seq := _sequence_args(base)) is not None and isinstance(value, (tuple, list)):
        item, length = seq
        if length is None or len(value) == length:
            try:
                items = [coerce_value(v, item, path) for v in value]
            except ValueError:
                items = None
            if items is not None:
                return list(items) if typing.get_origin(base) is list else tuple(items)
    where = f"config field {path!r}" if path else "value"
    raise ValueError(f"{where} expects {_expected(tp)}, got {value!r}")


# --- flags --------------------------------------------------------------------------------------------------------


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
        return _metavar(inner) if _sequence_args(inner) else f"{_metavar(inner)}|none"
    seq = _sequence_args(tp)
    if seq is not None:
        return _metavar(seq[0])
    if typing.get_origin(tp) is Literal:
        return "{" + ",".join(str(a) for a in typing.get_args(tp)) + "}"
    return getattr(tp, "__name__", "value").upper()


def _nargs(tp: Any) -> str | int | None:
    if tp is bool:
        return "?"  # a bare --flag is true
    inner = optional_inner(tp)
    seq = _sequence_args(tp if inner is None else inner)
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
        title, f"--{prefix}.<path> VALUE sets any of the {len(leaves)} fields of {cls.__name__}; {HELP_CONFIG} lists them.")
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


# --- overrides ----------------------------------------------------------------------------------------------------


def _unknown(path: str, paths: list[str]) -> ValueError:
    close = difflib.get_close_matches(path, paths, n=3, cutoff=0.6)
    if not close:  # match on the last component: "heigth" -> commands.height
        tail = path.rsplit(".", 1)[-1]
        close = [p for p in paths if difflib.get_close_matches(tail, [p.rsplit(".", 1)[-1]], cutoff=0.75)][:5]
    hint = f"; did you mean {', '.join(close)}?" if close else f"; valid fields start with {sorted({p.split('.')[0] for p in paths})}"
    return ValueError(f"unknown config field {path!r}{hint}")


def _replace_tree(obj: Any, overrides: dict[str, Any]) -> Any:
    direct: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for path, value in overrides.items():
        head, _, rest = path.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            direct[head] = value
    if type(obj).__name__ == REWARD_TERM:  # weight is a field, the rest are entries of params
        params = {**obj.params, **{k: v for k, v in direct.items() if k != "weight"}}
        weight = {"weight": direct["weight"]} if "weight" in direct else {}
        return dataclasses.replace(obj, params=params, **weight)
    for head, sub in nested.items():
        direct[head] = _replace_tree(getattr(obj, head), sub)
    return dataclasses.replace(obj, **direct)


def apply_overrides(cfg: T, overrides: Mapping[str, Any]) -> T:
    """A copy of a config tree with dotted-path overrides applied; the input is left unchanged.

    Args:
        cfg: A dataclass instance (e.g. an ``EnvCfg`` or ``TrainCfg``).
        overrides: Dotted leaf path -> value (``{"commands.height": (0.4, 0.6),
            "rewards.successful_jump.weight": 30.0}``), e.g. from :func:`config_overrides`. Values are checked with
            :func:`coerce_value` (strings are parsed like flag values).

    Returns:
        A deep copy of ``cfg`` whose named leaves are replaced (``dataclasses.replace`` level by level; a reward
        term's weight through its ``weight`` field, its parameters through ``params``).

    Raises:
        ValueError: for a path that is not a leaf of ``cfg`` (naming the closest valid paths) or a value of the wrong
            type (naming the expected type). Nothing is applied then.
    """
    leaves = {leaf.path: leaf for leaf in leaf_fields(cfg)}
    checked: dict[str, Any] = {}
    for path, value in overrides.items():
        if path not in leaves:
            raise _unknown(path, list(leaves))
        checked[path] = coerce_value(value, leaves[path].type, path)
    out = copy.deepcopy(cfg)
    return _replace_tree(out, checked) if checked else out


__all__ = ["add_config_args", "add_help_config", "apply_overrides", "coerce_value", "config_overrides",
           "format_config_help", "format_value", "parse_value"]
