"""Every console example in the docs and the README that shows output (besides the
tutorial, run by tests/teaching/test_tutorial.py): its commands are run in a fresh folder beside the
repository's netlists (by the CLI's ``main``, in this process), and every output line shown
is printed, in order (a line ``...`` skips lines; ``...`` inside a line stands for any
text).  Inputs the text describes but does not ship are made here as it describes them
(``MADE``); a block whose input is made by hand elsewhere is skipped, saying so."""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [*sorted((ROOT / "docs").glob("*.md")), ROOT / "README.md"]
SKIP = {"tutorial.md"}  # run by test_tutorial
SLOW = ("fit-rods", "predict", "analyze", "design", "ladder10", "creep_kelvin2", "master-curve")


def _ladder(n: int) -> str:
    """docs/symbolic.md's N-segment rod string (benchmarks/symbolic_ladder.py's): mass and
    dashpot to the frame at every node, a spring to the next, the last to the frame."""
    lines = []
    for i in range(1, n + 1):
        nxt = f"n{i + 1}" if i < n else "0"
        lines += [f"M{i} n{i} m{i}", f"D{i} n{i} 0 c{i}", f"K{i} n{i} {nxt} k{i}"]
    return "\n".join([*lines, "F1 n1 0 1", ""])


def _two_decades() -> str:
    """docs/materials.md's refused example: relaxation data over two decades of time (a
    Maxwell arm with an equilibrium spring; the refusal reads only the span)."""
    rows = [f"{t:.6g},{1e6 + 1e6 * math.exp(-t / 10):.6g}" for t in np.logspace(0, 2, 21)]
    return "\n".join(["t [s],G [Pa]", *rows, ""])


#: inputs the text describes but does not ship, made here as it describes them
MADE = {"ladder10.net": lambda: _ladder(10),
        # docs/materials.md: "zener_bar.net is .include ve:models.lib and X1 a 0 ZENER ..."
        "zener_bar.net": lambda: ".include ve:models.lib\nX1 a 0 ZENER E0=10 E1=990 eta1=99\n",
        # docs/materials.md's comment on the command: "X1 a 0 ZENER E0=E0 E1=E1 eta1=eta1 /
        # PTH E1=P1 E2=P2 eta2=Q2"
        "zener.net": lambda: ".include ve:models.lib\nX1 a 0 ZENER E0=E0 E1=E1 eta1=eta1\n",
        "pth.net": lambda: ".include ve:models.lib\nX1 a 0 PTH E1=P1 E2=P2 eta2=Q2\n",
        "two_decades.csv": _two_decades}


def _blocks() -> list[tuple[str, int, list[tuple[str, list[str]]]]]:
    found = []
    for page in PAGES:
        if page.name in SKIP:
            continue
        text = page.read_text(encoding="utf-8")
        for match in re.finditer(r"^```([^\n]*)\n(.*?)^```$", text, flags=re.M | re.S):
            body = match.group(2).replace("\\\n", " ")
            steps: list[tuple[str, list[str]]] = []
            for line in body.splitlines():
                if line.startswith("$ "):
                    steps.append((line[2:], []))
                elif steps:
                    steps[-1][1].append(line)
            if any(shown for _, shown in steps):
                found.append((page.name, text[:match.start()].count("\n") + 1, steps))
    return found


BLOCKS = _blocks()


def _run(args: list[str], cwd: Path) -> tuple[int, str]:
    import matplotlib

    matplotlib.use("Agg")
    from ve_circuits.cli import main

    out = io.StringIO()
    here = Path.cwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            code = main(args)
    finally:
        os.chdir(here)
    return code, out.getvalue()


def _shown_in_order(shown: list[str], printed: list[str]) -> str | None:
    at = 0
    for line in (ln.rstrip() for ln in shown):
        if line.strip() in ("...", ""):
            continue
        pattern = re.compile(".*".join(re.escape(part) for part in line.split("...")) + r"\s*")
        while at < len(printed) and not pattern.fullmatch(printed[at]):
            at += 1
        if at == len(printed):
            return line
        at += 1
    return None


@pytest.mark.parametrize(("page", "line", "steps"), [
    pytest.param(p, n, s, id=f"{p}:{n}",
                 marks=[pytest.mark.slow] if any(w in c for c, _ in s for w in SLOW) else [])
    for p, n, s in BLOCKS])
def test_console_example_prints_what_it_shows(page, line, steps, tmp_path):
    (tmp_path / "netlists").symlink_to(ROOT / "netlists")
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "data").symlink_to(ROOT / "tests" / "data")  # pyvisco's sweeps
    for name, make in MADE.items():
        (tmp_path / name).write_text(make(), encoding="utf-8")
    for command, shown in steps:
        words = shlex.split(command, comments=True)  # a `# ...` note after a command
        if words[0] != "ve-circuits":
            pytest.skip(f"{page}:{line}: not a ve-circuits command ({words[0]})")
        outputs = {words[i + 1] for i, w in enumerate(words[:-1])
                   if w in ("-o", "--csv", "--plot", "--json", "--out")}
        missing = [w for w in words[1:] if re.fullmatch(r"[\w./-]+\.(csv|toml|net)", w)
                   and w not in outputs and not (tmp_path / w).exists()]
        if missing:
            pytest.skip(f"{page}:{line}: its input {missing[0]} is made by hand in the text")
        code, printed = _run(words[1:], tmp_path)
        lost = _shown_in_order(shown, printed.splitlines())
        assert lost is None, (f"{page}:{line}: `{command}` (exit {code}) did not print "
                              f"{lost!r}; it printed:\n{printed}")
