"""Hostile input to the smooth nonlinear kinds (issue 21): the gas chamber of ``predict``
and the netlist's nonlinear springs, dashpots, orifices and gas springs.  Bad values are
exit 2 naming what is wrong, never a traceback."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize(("args", "says"), [
    (["--gas", "0.2", "--gas-n", "0.9"], ["gas_exponent", "[1, 1.67]"]),
    (["--gas", "0.2", "--gas-n", "1.8"], ["gas_exponent"]),
    (["--gas", "0.2", "--gas-n", "nan"], ["gas_exponent"]),
    (["--gas", "nan"], ["--gas", "free-gas fraction"]),
    (["--gas", "-0.1"], ["--gas", "free-gas fraction"]),
    (["--gas-n", "1.4"], ["--gas-n 1.4", "this well has none", "give --gas"]),  # was ignored
    (["--gas", "0", "--gas-n", "1.2"], ["--gas-n 1.2", "this well has none"]),
])
def test_predict_refuses_a_gas_no_chamber_has(args, says, cli, h):
    h.refused(cli("predict", "--steps", "100", *args), *says)


SPRINGS = [
    ("K1 a 0 poly=-100", ["net:2", "k1 must be > 0"]),
    ("K1 a 0 poly=100,0,-1e4", ["net:2", "not monotone"]),
    ("K1 a 0 poly=nan", ["net:2", "nan"]),
    ("K1 a 0 poly=100,inf", ["net:2"]),
    ("K1 a 0 table=0:0,0.02:5,0.01:10", ["net:2", "not strictly increasing"]),
    ("K1 a 0 table=0:0,0.01:10,0.02:5", ["net:2", "not strictly increasing"]),
    ("K1 a 0 table=0:0", ["net:2", "at least two points"]),
    ("K1 a 0 poly=1 table=0:0,1:1", ["net:2", "one of poly= or table="]),
    ("K1 a 0 stiff=3", ["net:2", "no option 'stiff'"]),
    ("D1 a 0 poly=-0.5", ["net:2", ">= 0"]),
    ("D1 a 0 table=-1:-1,1:2", ["net:2", "through velocity 0"]),
]


def _netlists(template: str, lines: list[str]):
    """``make`` for :func:`batch_once`: each bad line in its own netlist file, simulated."""
    def make(folder) -> dict[str, list[str]]:
        cases = {}
        for i, line in enumerate(lines):
            (folder / f"bad{i}.net").write_text(template.format(line=line))
            cases[line] = ["simulate", f"bad{i}.net", "--t-end", "1"]
        return cases

    return make


# each case its own test and file; the cases of a family in one child (batch_once): one
# process a case waited ~1 s a case on sympy's import before its refusal
@pytest.mark.parametrize(("line", "says"), SPRINGS)
def test_nonlinear_spring_and_dashpot_bad_lines(line, says, batch_once, h):
    done = batch_once("springs", _netlists("M1 a 1\n{line}\nF1 a 0 1\n",
                                           [case for case, _ in SPRINGS]))
    h.refused(done[line], *says)


def test_a_table_file_that_turns_back_is_refused_at_its_own_line(cli, h, tmp_path):
    (tmp_path / "k.csv").write_text("stretch [m], force [N]\n0, 0\n0.01, 10\n# a comment\n"
                                    "0.02, 5\n")
    net = tmp_path / "bad.net"
    net.write_text("M1 a 1\nK1 a 0 table=k.csv\n")
    h.refused(cli("simulate", str(net), "--t-end", "1"), "k.csv:5", "not strictly increasing")


@pytest.mark.slow
def test_a_table_file_with_a_bad_row_or_missing(cli, h, tmp_path):
    (tmp_path / "k.csv").write_text("e,f\n0,0\n0.01,ten\n")
    net = tmp_path / "bad.net"
    net.write_text("M1 a 1\nK1 a 0 table=k.csv\n")
    h.refused(cli("simulate", str(net), "--t-end", "1"), "k.csv:3", "not two numbers")
    net.write_text("M1 a 1\nK1 a 0 table=missing.csv\n")
    h.refused(cli("simulate", str(net), "--t-end", "1"), "bad.net:2", "no such file")


CHAMBERS = [
    ("C1 a V=1e-3 p0=2e5 n=0.9", ["net:3", "outside [1, 1.67]"]),
    ("C1 a V=1e-3 p0=2e5 n=1.8", ["net:3", "outside [1, 1.67]"]),
    ("C1 a V=-1e-3 p0=2e5", ["net:3", "gas volume"]),
    ("C1 a V=1e-3 p0=-2e5", ["net:3", "vacuum"]),
    ("C1 a V=nan p0=2e5", ["net:3", "nan"]),
    ("C1 a p0=2e5", ["net:3", "no V="]),
    ("R1 a 0 quad=-1", ["net:3", "quad"]),
    ("R1 a 0 quad=1e9 lam=-5", ["net:3", "lam"]),
]


@pytest.mark.parametrize(("line", "says"), CHAMBERS)
def test_gas_chamber_and_orifice_bad_lines(line, says, batch_once, h):
    done = batch_once("chambers", _netlists(".domain hydraulic\nQ1 a 0 1e-6\n{line}\n"
                                            "R9 a 0 1e9\n", [case for case, _ in CHAMBERS]))
    h.refused(done[line], *says)


def test_ss_and_spice_refuse_a_smooth_kind_with_the_reason(cli_batch, h, tmp_path):
    # the five refusals in one child (the start-up paid once)
    (tmp_path / "duffing.net").write_text("M1 a 1\nK1 a 0 poly=100,0,1e4\nF1 a 0 1\n")
    (tmp_path / "inerter.net").write_text("M1 a 1\nK1 a 0 table=0:0,1:100\nB1 a 0 0.1\n")
    spice = ["--t-end", "1", "--dt", "0.01"]
    runs = cli_batch([["ss", "duffing.net"],
                      ["spice", "duffing.net", "--analogy", "force-voltage", *spice],
                      ["spice", "inerter.net", "--analogy", "force-current", *spice],
                      ["ss", "duffing.net", "--at", "x(K1)=nan"],
                      ["ss", "duffing.net", "--at", "x(K9)=0.1"]])
    h.refused(runs[0], "duffing.net:2", "--at")
    h.refused(runs[1], "force-current")
    h.refused(runs[2], "inerter.net:3", "not written")
    h.refused(runs[3], "--at")
    h.refused(runs[4], "not a smooth element")
