"""Headline numbers live once: the README's and the model cards' blocks are generated from each shipped policy's
headline JSON, and a page that disagrees is caught."""

from __future__ import annotations

from omninet_rl.evaluation import headlines


def test_every_page_agrees_with_the_headline_json():
    assert headlines.check() == []


def test_a_page_that_disagrees_is_caught(tmp_path, monkeypatch):
    page = tmp_path / "README.md"
    good = "* x\n  <!-- headline:go2-jump -->\n" + headlines.render("go2-jump", "  ") + "  <!-- /headline:go2-jump -->\n"
    page.write_text(good)
    assert headlines.check([page]) == []
    wrong = good.replace("0.45–0.66 m up-jumps", "0.45–0.67 m up-jumps", 1)
    assert wrong != good
    page.write_text(wrong)
    assert "disagrees" in headlines.check([page])[0]
    headlines.write([page])
    assert page.read_text() == good
    (tmp_path / "other.md").write_text("no block here\n")
    assert "no headline block" in headlines.check([tmp_path / "other.md"])[0]
    h = headlines.load("go2", "jump")
    monkeypatch.setattr(headlines, "load", lambda robot, task: {**h, "falls_flat": [2, 130]})
    assert "2 falls in 130 trials" in headlines.render("go2-jump")
