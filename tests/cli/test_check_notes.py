"""What ``check`` says runs a nonlinear netlist, against the commands themselves: its note
named only ``simulate`` after ``phase`` and ``loop`` took friction, stops and the smooth
kinds too (fifteenth session)."""

from __future__ import annotations

import pytest

_LOAD = "t [s],F [N]\n0,0\n0.5,2\n1,0\n"


@pytest.mark.parametrize("text, kind", [
    ("M1 a 1\nK1 a 0 100\nY1 a 0 Fs=0.5\nF1 a 0 0\n.ic v(a)=1\n", "friction/stops Y1"),
    ("M1 a 1\nK1 a 0 poly=100,0,1e4\nD1 a 0 10\nF1 a 0 0\n.ic v(a)=1\n", "smooth nonlinear K1"),
])
def test_the_commands_the_note_names_run_the_netlist(cli, tmp_path, text, kind):
    net = tmp_path / "n.net"
    net.write_text(text)
    (tmp_path / "load.csv").write_text(_LOAD)
    checked = cli("check", str(net))
    note = " ".join((checked.stderr + checked.stdout).split())
    assert f"{kind}:" in note and "run by simulate, phase and loop" in note
    runs = [("simulate", "--t-end", "1", "--to", "x(a)"),
            ("phase", "--node", "a", "--t-end", "1"),
            ("loop", "--to", "x(a)", "--input-csv", f"F1={tmp_path / 'load.csv'}")]
    for argv in runs:
        done = cli(argv[0], str(net), *argv[1:])
        assert done.returncode == 0, (argv, done.stderr)
