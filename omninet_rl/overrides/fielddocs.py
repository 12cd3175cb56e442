"""Attribute docstrings of config dataclasses, and the settable leaves of a nested config tree.

A config field is documented by the string literal right after it (the convention of ``omninet_gym.config`` and
``omninet_rl.config``, as in mjlab). :func:`field_docs` reads those strings back from the source; :func:`leaf_fields`
walks a tree of dataclasses and lists every field a flag or an override can set, with its dotted path, resolved type,
default and doc. Both are what ``omninet_rl.overrides.flags`` (the ``--env.*`` / ``--train.*`` flags) and
``omninet_rl.cli.config_reference`` (``docs/configuration.md``) are generated from. Standard library only.
"""

from __future__ import annotations

import ast
import collections.abc
import dataclasses
import functools
import inspect
import textwrap
import types
import typing
from dataclasses import dataclass
from typing import Any, Literal, Union

SCALARS: tuple[type, ...] = (bool, int, float, str)
"""Scalar types a leaf (or the items of a sequence leaf) may have."""

REWARD_TERM = "RewardTerm"
"""Class name of ``omninet_gym.config.RewardTerm`` (matched by name so this module imports nothing of the env)."""


@dataclass(frozen=True)
class Leaf:
    """One settable field of a config tree."""

    path: str
    """Dotted path from the root, e.g. ``commands.height`` or ``rewards.successful_jump.weight``."""
    type: Any
    """Resolved type annotation (``float``, ``tuple[float, float]``, ``str | None``, ...)."""
    default: Any
    """Value in the walked instance (or the class default; ``dataclasses.MISSING`` for a required field)."""
    doc: str
    """First paragraph of the field's docstring, on one line ("" if it has none)."""
    owner: type
    """The dataclass that declares the field (for a reward term's weight or parameter: the rewards class)."""
    group: str
    """Dotted path of the dataclass holding the field ("" for the root); ``owner`` and ``group`` name a table."""


@dataclass(frozen=True)
class Skipped:
    """A field of a config tree that cannot be set by a flag."""

    path: str
    """Dotted path from the root."""
    type: Any
    """Resolved type annotation."""
    reason: str
    """Why it is not a leaf, e.g. ``dict[str, float]`` or ``callable``."""


def _first_paragraph(text: str) -> str:
    return " ".join(inspect.cleandoc(text).split("\n\n")[0].split())


@functools.cache
def _own_docs(cls: type) -> dict[str, str]:
    try:
        source = textwrap.dedent(inspect.getsource(cls))
    except (OSError, TypeError):  # built in, defined in a REPL, or source not shipped
        return {}
    node = next((n for n in ast.walk(ast.parse(source)) if isinstance(n, ast.ClassDef) and n.name == cls.__name__),
                None)
    if node is None:
        return {}
    docs: dict[str, str] = {}
    for stmt, nxt in zip(node.body, node.body[1:]):
        if (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name) and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str)):
            docs[stmt.target.id] = _first_paragraph(nxt.value.value)
    return docs


def field_docs(cls: type) -> dict[str, str]:
    """The attribute docstrings of a class and its bases.

    Args:
        cls: A class (usually a dataclass) whose fields are followed by string literals.

    Returns:
        Field name -> first paragraph of its docstring, whitespace collapsed to single spaces. A subclass's docstring
        wins over its base's; a field a subclass redeclares without one keeps the base's. Fields without any
        docstring are absent. Classes whose source cannot be read contribute nothing.
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass is not object:
            docs.update(_own_docs(klass))
    return docs


def type_name(tp: Any) -> str:
    """A short, stable name of a type annotation: ``float``, ``tuple[float, ...] | None``, ``Literal['a', 'b']``."""
    if tp is type(None):
        return "None"
    if isinstance(tp, type) and not typing.get_args(tp):
        return tp.__name__
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (Union, types.UnionType):
        return " | ".join(type_name(a) for a in args)
    if origin is Literal:
        return f"Literal[{', '.join(repr(a) for a in args)}]"
    if origin is not None:
        name = getattr(origin, "__name__", str(origin))
        return f"{name}[{', '.join('...' if a is Ellipsis else type_name(a) for a in args)}]"
    return str(tp).replace("typing.", "")


def optional_inner(tp: Any) -> Any | None:
    """``X`` for an annotation ``X | None`` (``Optional[X]``), else None."""
    if typing.get_origin(tp) in (Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(tp)) == 2:
            return args[0]
    return None


def is_leaf_type(tp: Any) -> bool:
    """Whether a flag can set a field of this type.

    Leaves are the scalars (bool, int, float, str), ``Literal`` of scalars, ``tuple[T, ...]``, fixed ``tuple[T, T]``
    and ``list[T]`` of scalars, and ``X | None`` of any of those.
    """
    inner = optional_inner(tp)
    if inner is not None:
        return is_leaf_type(inner)
    if tp in SCALARS:
        return True
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is Literal:
        return all(isinstance(a, SCALARS) for a in args)
    if origin is tuple and args:
        items = args[:1] if len(args) == 2 and args[1] is Ellipsis else args
        return all(a in SCALARS for a in items)
    if origin is list and len(args) == 1:
        return args[0] in SCALARS
    return False


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _field_default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _reward_term_leaves(term: Any, path: str, doc: str, owner: type, group: str) -> list[Leaf]:
    func_name = getattr(term.func, "__name__", "func")
    if not doc:
        doc = _first_paragraph(inspect.getdoc(term.func) or "")
    leaves = [Leaf(f"{path}.weight", float, term.weight, doc, owner, group)]
    for key, value in term.params.items():
        if isinstance(value, SCALARS) and key != "weight":
            leaves.append(Leaf(f"{path}.{key}", type(value), value, f"``{key}`` argument of ``{func_name}``.", owner,
                               group))
    return leaves


def walk(root: type | object, prefix: str = "") -> tuple[list[Leaf], list[Skipped]]:
    """The leaves and the unsettable fields of a dataclass tree, in declaration order.

    Args:
        root: A dataclass or an instance of one. With an instance, defaults are its values and ``Any`` fields
            recurse into the dataclass they hold; with a class, defaults are the field defaults (a
            ``default_factory``'s product; ``dataclasses.MISSING`` for required fields).
        prefix: Dotted path prepended to every path (``"commands"`` -> ``commands.height``); "" for none.

    Returns:
        ``(leaves, skipped)``. A field whose declared type, or whose default's type, is a dataclass recurses; a
        ``RewardTerm`` yields ``<name>.weight`` (float) and ``<name>.<key>`` for each scalar entry of its
        ``params``; a field of a leaf type (:func:`is_leaf_type`) is a leaf; anything else (dicts, callables,
        ``Any`` without a dataclass default) is skipped.
    """
    cls: Any = root if isinstance(root, type) else type(root)
    if not _is_dataclass_type(cls):
        raise TypeError(f"{cls.__name__} is not a dataclass")
    instance = None if isinstance(root, type) else root
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    leaves: list[Leaf] = []
    skipped: list[Skipped] = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        path = f"{prefix}.{f.name}" if prefix else f.name
        tp = hints.get(f.name, Any)
        value = getattr(instance, f.name) if instance is not None else _field_default(f)
        if type(value).__name__ == REWARD_TERM or getattr(tp, "__name__", "") == REWARD_TERM:
            if value is dataclasses.MISSING:
                skipped.append(Skipped(path, tp, "reward term without a default"))
            else:
                leaves += _reward_term_leaves(value, path, docs.get(f.name, ""), cls, prefix)
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            sub_leaves, sub_skipped = walk(value, path)
            leaves += sub_leaves
            skipped += sub_skipped
        elif _is_dataclass_type(tp):
            sub_leaves, sub_skipped = walk(tp, path)
            leaves += sub_leaves
            skipped += sub_skipped
        elif is_leaf_type(tp):
            leaves.append(Leaf(path, tp, value, docs.get(f.name, ""), cls, prefix))
        elif callable(value) or typing.get_origin(tp) is collections.abc.Callable:
            skipped.append(Skipped(path, tp, "callable"))
        else:
            reason = type_name(tp) if tp is not Any else "Any" if value is dataclasses.MISSING else f"Any = {value!r}"
            skipped.append(Skipped(path, tp, reason))
    return leaves, skipped


def leaf_fields(cls: type | object, prefix: str = "") -> list[Leaf]:
    """Every settable leaf of a nested dataclass tree (see :func:`walk`).

    Args:
        cls: A dataclass or an instance of one (an instance resolves ``Any`` fields such as ``EnvCfg.rewards``).
        prefix: Dotted path prepended to every leaf path; "" for none.

    Returns:
        The leaves in declaration order, depth first.
    """
    return walk(cls, prefix)[0]


def skipped_fields(cls: type | object, prefix: str = "") -> list[Skipped]:
    """The fields of a dataclass tree that no flag can set (see :func:`walk`), in declaration order."""
    return walk(cls, prefix)[1]


__all__ = ["Leaf", "Skipped", "field_docs", "is_leaf_type", "leaf_fields", "optional_inner", "skipped_fields",
           "type_name", "walk"]
