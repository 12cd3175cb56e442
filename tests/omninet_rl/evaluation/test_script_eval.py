"""Scoring a timed script: segment kinds, per-segment scores on a real env, the CLI's files and its errors."""

from __future__ import annotations

import json

from omninet_rl import evaluation as ev
from omninet_rl.evaluation.commands import SCRIPTS, Segment
from omninet_rl.evaluation.scripts import SegmentKind, evaluate_script, segment_kind
from tests.omninet_rl.play_helpers import HopAgent


def test_segment_kinds_of_the_paper_script():
    kinds = [segment_kind(s, 0.38) for s in SCRIPTS["paper"]]
    assert kinds[:4] == [SegmentKind.STAND, SegmentKind.TROT, SegmentKind.STAND, SegmentKind.JUMP]
    assert kinds.count(SegmentKind.JUMP) == 4 and kinds.count(SegmentKind.TROT) == 2
    labels = [s.label for s in SCRIPTS["paper"] if segment_kind(s, 0.38) == SegmentKind.JUMP]
    assert labels == ["up jump 0.66", "forward jump", "side jump", "yaw-turning jump"]


def test_script_scores_every_segment_on_a_real_env():
    script = (Segment("stand", duration_s=0.8), Segment("hop", duration_s=1.6, height=0.55),
              Segment("stand", duration_s=0.8))
    cfg = ev.EvalCfg(trials=2, settle_s=0.3)
    report = evaluate_script(HopAgent(), script, "jump", "go2", cfg, env_seed=10_000)
    stand, hop, _ = report["segments"]
    assert [g["kind"] for g in report["segments"]] == ["stand", "jump", "stand"]
    assert hop["num_jumps"] >= 2 and hop["apex"] > 0.4, "the hop agent hops in the jump segment"
    assert 0.2 < stand["height_mean"] < 0.4 and stand["height_std"] >= 0.0
    assert report["summary"]["trials"] == 2 and report["summary"]["duration_s"] == 3.2
    assert len(report["trials"]) == 2 and all(len(t["segments"]) == 3 for t in report["trials"])


def test_evaluate_cli_script_writes_json_and_markdown(tmp_path, capsys):
    script = tmp_path / "s.json"
    script.write_text(json.dumps([{"label": "stand", "duration_s": 0.5}, {"label": "up", "duration_s": 0.5,
                                                                            "height": 0.5}]))
    assert ev.main(["--agent", "zero", "--script", str(script), "--trials", "1", "--out", str(tmp_path / "o")]) == 0
    report = json.loads((tmp_path / "o" / "script.json").read_text())
    assert [g["label"] for g in report["segments"]] == ["stand", "up"] and report["meta"]["script"] == str(script)
    assert "| up |" in (tmp_path / "o" / "script.md").read_text()
    assert ev.main(["--agent", "zero", "--script", "nope", "--out", str(tmp_path / "o")]) == 2
    assert "unknown script" in capsys.readouterr().err
