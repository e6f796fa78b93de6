"""SPICE decks at size: a 600-segment rod ladder through `ve-circuits spice --run`.

The issue's case: a deck asking for ``x(n1)`` of a ladder of 600 or more
segments (x(n1) is then the sum of 600 spring stretches down to the bottom
spring: a long ``let``).  The CLI is run as a user runs it; ngspice's data must
match ve_circuits' own exact simulation to the cross-check's 1e-4 of each
output's peak, the far end (which the wave has not reached in 20 ms) is judged
against ngspice's absolute tolerance, and the deck grows linearly with the
ladder.  With REQUIRE_NGSPICE=1 a missing ngspice is a failure, not a skip.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ve_circuits.analog import spice

ROOT = Path(__file__).resolve().parents[2]

NGSPICE = spice.find_ngspice()
pytestmark = pytest.mark.skipif(NGSPICE is None and os.environ.get("REQUIRE_NGSPICE") != "1",
                                reason="ngspice not installed (REQUIRE_NGSPICE=1: a failure)")


def _ladder(n: int) -> str:
    """Polished-rod velocity at the top, n Kelvin segments with a mass at each node, a
    spring under the last (a pump held by the fluid)."""
    lines = ["* rod ladder", "V1 n0 0 SIN(0 1 1)"]
    for i in range(1, n + 1):
        lines += [f"K{i} n{i - 1} n{i} 1000", f"D{i} n{i - 1} n{i} 0.05", f"M{i} n{i} 0.1"]
    lines.append(f"KB n{n} 0 500")
    return "\n".join(lines) + "\n"


@pytest.mark.slow  # 11-28 s: ngspice on a 600-segment deck
def test_600_segment_ladder_runs_in_ngspice_and_matches(tmp_path: Path):
    assert NGSPICE is not None, "REQUIRE_NGSPICE=1 but ngspice is not on PATH"
    net = tmp_path / "ladder.net"
    net.write_text(_ladder(600))
    deck = tmp_path / "ladder.cir"
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "ve_circuits", "spice", str(net), "--analogy", "force-current",
         "--t-end", "0.02", "--dt", "0.002", "--to", "x(n1)", "--to", "v(n1)",
         "--to", "v(n600)", "-o", str(deck), "--run"],
        capture_output=True, text=True, timeout=300)
    elapsed = time.perf_counter() - start
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    out = done.stdout
    assert "agreement: yes" in out, out
    rows = {m.group(1): float(m.group(2))
            for m in re.finditer(r"^(\S+)\s.*\s(\S+)$", out, flags=re.MULTILINE)
            if m.group(1) in ("x(n1)", "v(n1)", "v(n600)")}
    assert set(rows) == {"x(n1)", "v(n1)", "v(n600)"}
    assert all(r <= 1e-4 for r in rows.values()), rows
    # docs/minimality.md says the worst of the resolved outputs, to its two digits
    said = re.search(r"agrees with ve_circuits to ([\d.]+e-\d+) of each output's peak",
                     " ".join((ROOT / "docs" / "minimality.md").read_text().split()))
    assert said, "docs/minimality.md: the 600-segment sentence changed: update this test"
    assert max(rows["x(n1)"], rows["v(n1)"]) == pytest.approx(float(said.group(1)), rel=0.1)
    assert "x(n1)          (1/1000)*i(LK2) + ... (600 terms)" in out  # the long sum, shown short
    assert "v(n600): at most" in out  # the far end: below ngspice's resolution, said so
    text = deck.read_text()
    assert text.count("\nlet ") >= 12  # the 600 terms in partial sums ngspice accepts
    assert len(text) < 400 * 1800, len(text)  # linear: a few hundred bytes per element
    assert elapsed < 240, elapsed


@pytest.mark.slow
def test_uniform_comparison_of_large_decks_agrees_with_the_exact_one(monkeypatch):
    """Above UNIFORM_REFERENCE_STATES the check compares at uniform times with ngspice's
    output interpolated; on a 150-segment ladder both ways give the same verdict, and the
    interpolation adds no deviation of its own: at the uniform times it is at most what
    the exact comparison finds at ngspice's points (it can be less: fewer times are
    looked at, 40 instead of ngspice's few hundred)."""
    from ve_circuits.netlist.parser import parse_netlist

    assert NGSPICE is not None, "REQUIRE_NGSPICE=1 but ngspice is not on PATH"
    net = parse_netlist(_ladder(150))
    outs = ["x(n1)", "v(n1)", "f(K10)"]
    monkeypatch.setattr(spice, "UNIFORM_REFERENCE_STATES", 10**9)
    exact = spice.cross_check(net, analogy="force-current", t_end=0.02, dt=0.002, outputs=outs)
    monkeypatch.setattr(spice, "UNIFORM_REFERENCE_STATES", 10)
    uniform = spice.cross_check(net, analogy="force-current", t_end=0.02, dt=0.002,
                                outputs=outs)
    assert not exact.interpolated and uniform.interpolated
    assert exact.agrees and uniform.agrees
    assert uniform.result.t.size == 40  # 4 per dt after the rise, inside ngspice's span
    for a, b in zip(exact.relative, uniform.relative, strict=True):
        assert b <= 1.05 * a, (exact.relative, uniform.relative)
    assert uniform.relative[0] >= 0.9 * exact.relative[0]  # x(n1): the same worst deviation
