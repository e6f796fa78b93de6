"""Where the springs start when a stretch is given in a loop of springs: one rule for every
engine, whatever the netlist's order (:func:`ve_circuits.timedomain.initial.spring_start`).

Until the sixteenth session each engine read the ``.ic`` stretches through its own state
assembly, whose tree of springs is the netlist's order:

* a stretch given for the spring the assembly leaves out of its states (the second of two
  springs in parallel) was refused by the linear and event engines ("fixed by other
  springs", "not a state"), and by the smooth one for a nonlinear spring, though the
  parallel spring has no choice but the same stretch;
* a stretch given in a loop with two paths back (a parallel spring on one, two springs in
  series on the other) was taken, and which of the two in series took up the loop was the
  netlist's order: the same network started with the middle node at 0.01 m or at 0;
* the event engine took a stretch given in a triangle of springs without any check.

The expected starts here are hand algebra on the loops; the refusals are checked in both
orders of the lines and in every engine.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ve_circuits.errors import AnalysisError, NetlistError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netfriction import simulate_nonlinear
from ve_circuits.timedomain.netsmooth import simulate_smooth
from ve_circuits.timedomain.timeresponse import simulate

#: a friction too weak to matter at t = 0 (the event engine runs the network)
WEAK = "Y1 a 0 Fs=1e-6\n"


def _engines():
    """(name, run, how K2 is written) of the three engines."""
    return [("linear", simulate, "50", ""), ("events", simulate_nonlinear, "50", WEAK),
            ("smooth", simulate_smooth, "poly=50", "")]


def _start(run, text: str, outputs: list[str]) -> dict[str, float]:
    r = run(parse_netlist(text), outputs=outputs, t_end=0.02, dt=0.01)
    return {o: float(r[o][0]) for o in outputs}


@pytest.mark.parametrize("engine", _engines(), ids=lambda e: e[0])
@pytest.mark.parametrize("order", [0, 1])
def test_a_stretch_given_for_either_of_two_parallel_springs_stretches_both(engine, order):
    """K1 (100 N/m) and K2 (50 N/m) both from node a to the frame: a stretch of 0.01 m
    given for either is x(a) = 0.01 m, f(K1) = 1 N and f(K2) = 0.5 N (by hand; a poly=50
    spring is linear)."""
    _, run, k2, extra = engine
    lines = ["K1 a 0 100", f"K2 a 0 {k2}"][::(-1) ** order]
    for which in ("K1", "K2"):
        text = (f"M1 a 0 1\n{lines[0]}\n{lines[1]}\nD1 a 0 1\n{extra}"
                f".ic x({which})=0.01\n")
        got = _start(run, text, ["x(a)", "f(K1)", "f(K2)"])
        assert got["x(a)"] == pytest.approx(0.01, rel=1e-12), which
        assert got["f(K1)"] == pytest.approx(1.0, rel=1e-12), which
        assert got["f(K2)"] == pytest.approx(0.5, rel=1e-12), which


def _two_paths(k2: str, swap: bool, extra: str) -> str:
    """K1 given from a to the frame; back from a: K4 in parallel, and K2 (a to b) then K3
    (b to the frame) in series."""
    series = [f"K2 a b {k2}", "K3 b 0 20"]
    if swap:
        series.reverse()
    return ("M1 a 0 1\nM2 b 0 1\nK1 a 0 100\nK4 a 0 10\n" + "\n".join(series) +
            f"\nD1 a 0 1\n{extra}.ic x(K1)=0.01\n")


@pytest.mark.parametrize("engine", _engines(), ids=lambda e: e[0])
@pytest.mark.parametrize("swap", [False, True])
def test_a_loop_with_two_ways_back_and_two_springs_open_is_refused_in_either_order(engine,
                                                                                   swap):
    """K4 is fixed (parallel to K1: 0.01 m), but K2 or K3 must take up the 0.01 m between
    a and the frame: x(b) = 0.01 m or 0, the engine's choice.  The linear engine gave
    x(b) = 0.01 m with K2 before K3 and 0 the other way round (the shortest loop through
    K1 is K1, K4 with one spring open: no refusal); now refused at the .ic line."""
    _, run, k2, extra = engine
    text = _two_paths(k2, swap, extra)
    line = text.count("\n")
    with pytest.raises(NetlistError, match=rf":{line}: .*K2, K3 \(not given\)"):
        _start(run, text, ["x(b)"])


def test_the_event_engine_refuses_a_triangle_with_one_stretch_given():
    """Only K1's stretch given in the triangle K1 (a to the frame), K2 (a to b), K3 (b to
    the frame): refused, as the linear engine refused it (the event engine started with
    x(b) = 0.01 m, its assembly's choice)."""
    text = ("M1 a 0 1\nM2 b 0 1\nK1 a 0 100\nK2 a b 50\nK3 b 0 20\nY1 b 0 Fs=1e-3\n"
            ".ic x(K1)=0.01\n")
    with pytest.raises(NetlistError, match=r":7: .*K2, K3 \(not given\)"):
        _start(simulate_nonlinear, text, ["x(b)"])
    both = text + ".ic x(K3)=0.004\n"  # two given: K2 = x(a) - x(b) = 0.01 - 0.004
    got = _start(simulate_nonlinear, both, ["x(a)", "x(b)", "f(K2)"])
    assert got["x(a)"] == pytest.approx(0.01, rel=1e-12)
    assert got["x(b)"] == pytest.approx(0.004, rel=1e-12)
    assert got["f(K2)"] == pytest.approx(50 * 0.006, rel=1e-12)


@pytest.mark.parametrize("engine", _engines(), ids=lambda e: e[0])
def test_three_given_stretches_that_do_not_close_their_loop_are_refused_at_the_last(engine):
    _, run, k2, extra = engine
    text = (f"M1 a 0 1\nM2 b 0 1\nK1 a 0 100\nK2 a b {k2}\nK3 b 0 20\n{extra}"
            ".ic x(K1)=0.01 x(K2)=0.004\n.ic x(K3)=0.5\n")
    line = text.count("\n")
    with pytest.raises(NetlistError, match=rf":{line}: .*x\(K3\) = 0.5 m: its stretch is "
                       r"fixed by .* of its loop \(0.006 m\)"):
        _start(run, text, ["x(b)"])
    closing = text.replace("x(K3)=0.5", "x(K3)=0.006")  # what the loop gives: accepted
    assert _start(run, closing, ["x(b)"])["x(b)"] == pytest.approx(0.006, rel=1e-9)


def test_a_given_stretch_through_the_library_is_refused_naming_the_value_given():
    net = parse_netlist(_two_paths("50", False, ""))
    with pytest.raises(AnalysisError, match=r"initial 'x\(K4\)': .*fixed by .*\(0.01 m\)"):
        simulate(net, outputs=["x(b)"], t_end=0.02, dt=0.01, initial={"x(K4)": 0.02})


def test_the_command_line_takes_the_parallel_spring_and_refuses_the_open_loop(tmp_path, cli):
    par = tmp_path / "par.net"
    par.write_text("M1 a 0 1\nK1 a 0 100\nK2 a 0 50\nD1 a 0 1\n")
    done = cli("simulate", str(par), "--t-end", "0.02", "--dt", "0.01", "--to", "f(K1)",
               "--ic", "x(K2)=0.01")
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[1] == "0,1"  # f(K1) = 100 N/m x 0.01 m at t = 0
    loop = tmp_path / "loop.net"
    loop.write_text(_two_paths("50", False, ""))
    done = cli("simulate", str(loop), "--t-end", "0.02", "--to", "x(b)")
    assert done.returncode == 2
    assert "loop.net:8:" in done.stderr and "K2, K3 (not given)" in done.stderr
    assert "Traceback" not in done.stderr


NODES = ["a", "b", "c", "0"]


@st.composite
def _spring_networks(draw):
    """3 masses and 2-6 springs between random pairs of nodes (the frame 0 among them,
    every mass tied to the frame by a path of springs), 1-3 of them with a stretch."""
    pairs = [(p, q) for p, q in itertools.combinations(NODES, 2)]
    chosen = draw(st.lists(st.sampled_from(pairs), min_size=2, max_size=6))
    chain = [("a", "0"), ("b", "a"), ("c", "b")]  # a path from every mass to the frame
    springs = [(f"K{i + 1}", p, q, draw(st.integers(1, 9)) * 10.0)
               for i, (p, q) in enumerate(chain + chosen)]
    names = [s[0] for s in springs]
    given = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
    values = {g: draw(st.sampled_from([0.0, 0.01, -0.02, 0.005])) for g in given}
    order = draw(st.permutations(list(range(len(springs)))))
    return springs, values, order


def _text(springs, values, order) -> str:
    lines = ["M1 a 0 1", "M2 b 0 2", "M3 c 0 3", "D1 a 0 1"]
    lines += [f"{springs[i][0]} {springs[i][1]} {springs[i][2]} {springs[i][3]}"
              for i in order]
    lines += [f".ic x({g})={v}" for g, v in values.items()]
    return "\n".join(lines) + "\n"


def _start_or_refusal(text: str, springs) -> tuple | str:
    outs = [f"f({s[0]})" for s in springs]
    try:
        r = simulate(parse_netlist(text), outputs=outs, t_end=0.02, dt=0.01)
    except (AnalysisError, NetlistError):
        return "refused"
    return tuple(float(r[o][0]) for o in outs)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_spring_networks())
def test_the_start_does_not_depend_on_the_order_of_the_lines(case):
    """Any network of springs with stretches given: the netlist in its order and in
    reverse is refused both times or starts alike, with each given stretch as given."""
    springs, values, order = case
    first = _start_or_refusal(_text(springs, values, order), springs)
    again = _start_or_refusal(_text(springs, values, order[::-1]), springs)
    if first == "refused" or again == "refused":
        assert first == again
        return
    np.testing.assert_allclose(first, again, rtol=1e-9, atol=1e-15)
    for (name, _, _, k), force in zip(springs, first, strict=True):
        if name in values:
            assert force == pytest.approx(k * values[name], rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("engine", _engines(), ids=lambda e: e[0])
def test_a_stretch_given_at_a_massless_node_is_honoured_or_refused_never_ignored(engine):
    """K1 (10 N/m, a to b) and K2 (30 N/m, b to the frame) in series, b without mass: the
    assembly keeps K2's force as the state and K1's force is the same by b's balance.
    x(K2) = 0.01 m is f(K1) = f(K2) = 0.3 N (by hand); x(K1) = 0.01 m cannot be given
    alone (K1 would carry 0.1 N against K2's 0: b's balance fixes it), and the start the
    loop rule makes (K2 unstretched) would drop it: refused, not ignored."""
    name, run, _, extra = engine
    other = "M2 c 0 1\nK5 c a poly=5,0,10\n" if name == "smooth" else ""
    text = f"M1 a 0 1\nK1 a b 10\nK2 b 0 30\nD1 a 0 1\n{other}{extra}"
    got = _start(run, text + ".ic x(K2)=0.01\n", ["f(K1)", "f(K2)"])
    assert got["f(K1)"] == pytest.approx(0.3, rel=1e-12)
    assert got["f(K2)"] == pytest.approx(0.3, rel=1e-12)
    with pytest.raises((AnalysisError, NetlistError), match=r"x\(K1\) = 0.01 m: K1 is no "
                       r"state of its own here, and its stretch follows from the others' "
                       r"\(0 m\)"):
        _start(run, text + ".ic x(K1)=0.01\n", ["f(K1)"])


def test_check_reads_the_start_as_simulate_does(tmp_path, cli):
    """``check`` read no ``.ic`` line before the sixteenth session: an unknown quantity or
    an open loop passed it (exit 0) and failed at ``simulate``."""
    par = tmp_path / "par.net"
    par.write_text("M1 a 0 1\nK1 a 0 100\nK2 a 0 50\nD1 a 0 1\n.ic x(K2)=0.01\n")
    done = cli("check", str(par))
    assert done.returncode == 0, done.stderr
    assert "Start: 1 .ic value, as simulate reads them." in done.stdout
    loop = tmp_path / "loop.net"
    loop.write_text(_two_paths("50", False, ""))
    done = cli("check", str(loop))
    assert done.returncode == 2 and "loop.net:8:" in done.stderr
    assert "K2, K3 (not given)" in done.stderr and "Traceback" not in done.stderr
    bad = tmp_path / "bad.net"
    bad.write_text("M1 a 0 1\nK1 a 0 100\n.ic x(zz)=0.01\n")
    done = cli("check", str(bad))
    assert done.returncode == 2 and "bad.net:3: cannot start from x(zz)" in done.stderr


def test_check_does_not_assemble_a_large_netlist_to_read_its_start(monkeypatch, capsys,
                                                                    tmp_path):
    """Above the element count at which check counts states from the tree (no assembly,
    bounded memory), it does not run the engine for the .ic lines either: it says so."""
    from ve_circuits.cli import check as app
    from ve_circuits.cli.app import main

    path = tmp_path / "loop.net"
    path.write_text(_two_paths("50", False, ""))  # an open loop: simulate refuses it
    monkeypatch.setattr(app, "_CHECK_ASSEMBLE_MAX", 3)
    assert main(["check", str(path)]) == 0
    assert "Start: 1 .ic value, not read here (over 3 elements: simulate reads them)." in \
        capsys.readouterr().out


def test_a_long_open_loop_is_named_in_one_line():
    """A ring of 40 springs through 40 masses, one stretched: the refusal names a few of
    the 39 others and how many more (not all of them: a rod string's loop can be thousands
    long)."""
    lines = [f"M{i} n{i} 0 1" for i in range(40)]
    lines += [f"K{i} n{i} n{(i + 1) % 40} 10" for i in range(40)]
    net = parse_netlist("\n".join(lines) + "\n.ic x(K0)=0.01\n")
    with pytest.raises(NetlistError, match=r"K1, K10, K11, K12, K13, K14, K15, K16 \.\.\. "
                       r"\(31 more\) \(not given\)") as err:
        simulate(net, outputs=["x(n1)"], t_end=0.01, dt=0.01)
    assert len(str(err.value).splitlines()[0]) < 400
