"""Setting config fields by dotted path: value parsing and type checks, and a checked copy of a config tree with
overrides applied (what ``--env.<path>`` / ``--train.<path>`` and a run's stored overrides go through). Stdlib only."""

from __future__ import annotations

import copy
import dataclasses
import difflib
import typing
from collections.abc import Mapping, Sequence
from typing import Any, Literal, TypeVar

from omninet_rl.overrides.fielddocs import REWARD_TERM, leaf_fields, optional_inner, type_name

T = TypeVar("T")

TRUE_WORDS = ("true", "1", "yes", "y", "on")
FALSE_WORDS = ("false", "0", "no", "n", "off")
NONE_WORDS = ("none", "null")
"""Values (any case) that a bool flag reads as True / False, and an ``X | None`` flag as None."""


# --- values -------------------------------------------------------------------------------------------------------


def sequence_args(tp: Any) -> tuple[type, int | None] | None:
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
    seq = sequence_args(optional_inner(tp) or tp)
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
        tp: The leaf's type (see :func:`omninet_rl.overrides.fielddocs.is_leaf_type`).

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
    seq = sequence_args(tp)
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
            return parse_value(value.split() if sequence_args(base) else [value], tp)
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
    elif (seq := sequence_args(base)) is not None and isinstance(value, (tuple, list)):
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


# --- overrides ----------------------------------------------------------------------------------------------------


def _unknown(path: str, paths: list[str]) -> ValueError:
    close = difflib.get_close_matches(path, paths, n=3, cutoff=0.6)
    if not close:  # match on the last component: "heigth" -> commands.height
        tail = path.rsplit(".", 1)[-1]
        close = [p for p in paths if difflib.get_close_matches(tail, [p.rsplit(".", 1)[-1]], cutoff=0.75)][:5]
    hint = (f"; did you mean {', '.join(close)}?" if close
            else f"; valid fields start with {sorted({p.split('.')[0] for p in paths})}")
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


__all__ = ["apply_overrides", "coerce_value", "format_value", "parse_value", "sequence_args"]
