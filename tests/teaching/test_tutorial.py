"""docs/tutorial.md runs top to bottom: its file is written, every command is run in order
in a fresh folder (by the CLI's ``main``, in this process: 13 interpreter start-ups cost a
minute on a busy machine), and every output line it shows is printed (``...`` skips)."""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TUTORIAL = ROOT / "docs" / "tutorial.md"


def _blocks(text: str) -> list[tuple[str, str]]:
    """(info string, body) of every fenced block, in order."""
    return re.findall(r"^```([^\n]*)\n(.*?)^```$", text, flags=re.M | re.S)


def _commands(body: str) -> list[tuple[str, list[str]]]:
    """(command, the output lines shown under it) of a console block."""
    out: list[tuple[str, list[str]]] = []
    for line in body.splitlines():
        if line.startswith("$ "):
            out.append((line[2:], []))
        elif out:
            out[-1][1].append(line)
    return out


def _shown_in_order(shown: list[str], printed: list[str]) -> bool:
    at = 0
    for line in shown:
        if line.strip() == "...":
            continue
        while at < len(printed) and printed[at] != line:
            at += 1
        if at == len(printed):
            return False
        at += 1
    return True


def _run(args: list[str], cwd: Path) -> tuple[int, str, str]:
    import matplotlib

    matplotlib.use("Agg")
    from ve_circuits.cli import main

    out, err = io.StringIO(), io.StringIO()
    here = Path.cwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(args)
    finally:
        os.chdir(here)
    return code, out.getvalue(), err.getvalue()


@pytest.mark.slow
def test_the_tutorial_runs_top_to_bottom(tmp_path):
    work = tmp_path / "course"
    work.mkdir()
    (tmp_path / "netlists").symlink_to(ROOT / "netlists")
    ran = 0
    for info, body in _blocks(TUTORIAL.read_text(encoding="utf-8")):
        if info.startswith("text ") and info.split()[1].endswith(".net"):
            (work / info.split()[1]).write_text(body, encoding="utf-8")
            continue
        if info != "console":
            continue
        for command, shown in _commands(body):
            words = shlex.split(command)
            assert words[0] == "ve-circuits", command  # a student's command, nothing else
            target = None
            if ">" in words:
                target = work / words[words.index(">") + 1]
                words = words[:words.index(">")]
            code, out, err = _run(words[1:], work)
            assert code == 0, (command, err)
            if target is not None:
                target.write_text(out, encoding="utf-8")
            printed = (out + err).splitlines()
            assert _shown_in_order(shown, printed), (command, shown, printed)
            ran += 1
    assert ran >= 10
    for made in ("first.png", "first.tex", "step.csv", "step.png", "phase.png", "bode.png",
                 "poles.png", "loop.png"):
        assert (work / made).stat().st_size > 0, made
    assert (work / "first.tex").read_text().startswith(r"\documentclass")
    # what the tutorial says of the step: it overshoots and settles at W/k = 10/8 = 1.25 m
    # (damping ratio c/(2 sqrt(k m)) = 0.2: overshoot exp(-pi 0.2/sqrt(0.96)) = 53 %)
    rows = [line.split(",") for line in (work / "step.csv").read_text().splitlines()[1:]]
    x = [float(r[1]) for r in rows]
    assert abs(x[-1] - 1.25) < 0.01 * 1.25
    assert max(x) == pytest.approx(1.25 * (1 + math.exp(-math.pi * 0.2 / math.sqrt(0.96))),
                                   rel=1e-3)
