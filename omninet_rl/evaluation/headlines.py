"""The shipped policies' headline numbers, kept once: ``robots/<robot>/policies/<task>.headline.json``.

Every page that quotes them (the README, docs/notes/results.md, the model cards) holds a generated block between
``<!-- headline:NAME -->`` and ``<!-- /headline:NAME -->``; :func:`render` writes each block from the JSON files and
:func:`check` reports a page whose block disagrees (a test runs it). After re-measuring a policy, edit its JSON and
regenerate the pages:

    python -m omninet_rl.evaluation.headlines --write        # rewrite the blocks; without --write: report disagreements
"""

from __future__ import annotations

import argparse
import json
import re
import textwrap
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from omninet_robots import get_robot

REPO = Path(__file__).resolve().parents[2]


def _policies(robot: str) -> Path:
    return get_robot(robot).model_dir / "policies"


PAGES: tuple[Path, ...] = (REPO / "README.md", REPO / "docs" / "notes" / "results.md", _policies("go2") / "jump.md",
                           _policies("aliengo") / "jump.md")
"""The pages with headline blocks (the README and results page of a checkout, the shipped model cards)."""

_BLOCK = re.compile(r"(?P<open>(?P<indent>[ ]*)<!-- headline:(?P<name>[\w-]+) -->\n)(?P<body>.*?)"
                    r"(?P<close>(?P=indent)<!-- /headline:(?P=name) -->)", re.S)


def load(robot: str, task: str) -> dict[str, Any]:
    """The headline JSON of ``robot``'s shipped ``task`` policy."""
    return json.loads((_policies(robot) / f"{task}.headline.json").read_text(encoding="utf-8"))


def _span(v: Any, unit: str = "", digits: int = 2) -> str:
    """``[0.53, 0.75]`` -> ``0.53–0.75 m``; a number -> ``0.94 m``."""
    def f(x: float) -> str:
        return f"{x:.{digits}f}" if isinstance(x, float) else str(x)

    text = f"{f(v[0])}–{f(v[1])}" if isinstance(v, list) else f(v)
    return f"{text} {unit}".rstrip() if unit not in ("%", "°") else f"{text}{' ' if unit == '%' else ''}{unit}"


def _falls(v: list[int]) -> str:
    return f"{v[0]} fall{'s' if v[0] != 1 else ''} in {v[1]}"


def _go2_jump(h: dict[str, Any]) -> str:
    return (f"0.45–0.66 m up-jumps ({_span(h['vertical_success_pct'], '%')} success, the first jump from a stand "
            f"included), forward jumps of {_span(h['forward_per_cycle_m'], 'm')} per cycle at a 0.55 m apex and up to "
            f"{_span(h['forward_fast_per_cycle_m'], 'm')} (best {_span(h['best_cycle_m'], 'm')}, "
            f"{h['best_cycle_body_lengths']} body lengths) when commanded faster, side jumps of "
            f"{_span(h['side_05_per_cycle_m'], 'm')} at 0.5 m/s and {_span(h['side_08_per_cycle_m'], 'm')} at 0.8 m/s, "
            f"turning jumps of {_span(h['yaw_25_per_cycle_deg'], '°')} per cycle at 2.5 rad/s and "
            f"{_span(h['yaw_35_per_cycle_deg'], '°')} at 3.5 rad/s, legs tucked to {h['tuck_at_066_m']} m (body frame) "
            f"at 0.66 m, a quiet stand ({_span(h['stand_std_cm'], 'cm', 1)} std), {_falls(h['falls_flat'])} trials on "
            f"flat ground and {_falls(h['falls_rough'])} on 4 and 8 cm bumps; the paper's demo through the controller: "
            f"{_falls(h['demo_falls'])} trials ({_falls(h['demo_falls_more'])} on other seeds)")


def _aliengo_jump(h: dict[str, Any]) -> str:
    return (f"0.45–0.66 m up-jumps at {_span(h['vertical_success_pct'], '%')}, forward "
            f"{_span(h['forward_per_cycle_m'], 'm')} per cycle at a 0.55 m apex and "
            f"{_span(h['forward_fast_per_cycle_m'], 'm')} commanded higher or faster, side "
            f"{_span(h['side_per_cycle_m'], 'm')} at 0.5 m/s and {_span(h['side_08_per_cycle_m'], 'm')} at 0.8 m/s, "
            f"turning {_span(h['yaw_per_cycle_deg'], '°')} per cycle at 2.5 rad/s and "
            f"{_span(h['yaw_35_per_cycle_deg'], '°')} at 3.5 rad/s, a quiet stand at a {_span(h['stand_height_m'], 'm')} "
            f"base ({_span(h['stand_std_cm'], 'cm')} std), {_falls(h['falls_flat'])} trials; the paper's demo through the "
            f"controller: {_falls(h['demo_falls'])} trials ({_falls(h['demo_falls_more'])} on other seeds)")


RENDERERS: dict[str, tuple[str, str, Callable[[dict[str, Any]], str]]] = {
    "go2-jump": ("go2", "jump", _go2_jump),
    "aliengo-jump": ("aliengo", "jump", _aliengo_jump),
}
"""Block name -> (robot, task, sentence maker)."""


def render(name: str, indent: str = "") -> str:
    """The text of block ``name`` from its policy's headline JSON, wrapped at 118 columns after ``indent``."""
    if name not in RENDERERS:
        raise ValueError(f"unknown headline block {name!r}; valid: {sorted(RENDERERS)}")
    robot, task, make = RENDERERS[name]
    h = load(robot, task)
    text = (f"{make(h)} (on the `{h['motor']}` motors it was trained on; measured on {h['hardware']}; "
            f"`robots/{robot}/policies/{task}.headline.json` names each command).")
    return textwrap.fill(text, width=118, initial_indent=indent, subsequent_indent=indent,
                         break_on_hyphens=False) + "\n"


def check(pages: Iterable[Path] = PAGES) -> list[str]:
    """One message per headline block that differs from :func:`render` (and per page without any block)."""
    problems = []
    for page in pages:
        text = page.read_text(encoding="utf-8")
        found = list(_BLOCK.finditer(text))
        if not found:
            problems.append(f"{page}: no headline block")
        for m in found:
            if m.group("body") != render(m.group("name"), m.group("indent")):
                problems.append(f"{page}: headline block {m.group('name')!r} disagrees with its headline JSON "
                                "(python -m omninet_rl.evaluation.headlines --write)")
    return problems


def write(pages: Iterable[Path] = PAGES) -> None:
    """Rewrite every headline block of ``pages`` from the JSON files."""
    for page in pages:
        text = page.read_text(encoding="utf-8")
        new = _BLOCK.sub(lambda m: m.group("open") + render(m.group("name"), m.group("indent")) + m.group("close"),
                         text)
        if new != text:
            page.write_text(new, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--write", action="store_true", help="rewrite the blocks instead of reporting disagreements")
    a = p.parse_args(argv)
    if a.write:
        write()
    problems = check()
    for msg in problems:
        print(msg)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
