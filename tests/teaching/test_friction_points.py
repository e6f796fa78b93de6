"""Friction a course meets: SPICE's M on a mechanical value, an energy report that adds up
as printed."""

from __future__ import annotations

import re

import pytest
import sympy as sp

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.energy import energy_balance
from ve_circuits.timedomain.timeresponse import simulate


@pytest.mark.parametrize("value", ["10M", "2.5M", "1e3M", "{2*10M}"])
def test_a_capital_m_on_a_mechanical_value_is_milli_and_said(value):
    net = parse_netlist(f"M1 a 1\nK1 a 0 {value}\nF1 a 0 1", source="k.net")
    number = re.search(r"[\d.e]+", value.strip("{}").split("*")[-1]).group(0)
    assert any(f"k.net:2: warning: spring K1: {number}M is {number} milli" in w
               and f"{number}MEG for mega" in w for w in net.warnings), net.warnings
    assert net.element("K1").value != sp.Integer(10) ** 7  # still SPICE's milli


@pytest.mark.parametrize("text", ["M1 a 1\nK1 a 0 10MEG\nD1 a 0 2m\nF1 a 0 1",
                                  ".domain electrical\nR1 a 0 10M\nV1 a 0 1",
                                  ".param M=2\nM1 a {M}\nK1 a 0 3\nF1 a 0 1"])
def test_mega_milli_and_electrical_values_are_not_warned_about(text):
    assert not [w for w in parse_netlist(text).warnings if "milli" in w]


def test_the_energy_report_adds_up_as_printed_with_the_initial_store_shown():
    """A spring stretched at the start (K1: 2 J stored at t = 0, k x^2/2 with k = 4,
    x = 1): the report's stored lines are the changes, from start to end, and work =
    stored + dissipated holds in the printed numbers."""
    net = parse_netlist("M1 a 1\nK1 a 0 4\nD1 a 0 0.5\nF1 a 0 1")
    report = energy_balance(simulate(net, outputs=["x(a)"], t_end=5.0, dt=0.01,
                                     initial={"x(a)": "1"})).report()
    start = re.search(r"stored in +K1 +\S+ +\(from (\S+) at the start", report)
    assert start and float(start.group(1)) == pytest.approx(2.0)
    work = sum(float(x) for x in re.findall(r"work done by +\S+ +(\S+)", report))
    stored = sum(float(x) for x in re.findall(r"stored in +\S+ +(\S+) ", report))
    lost = sum(float(x) for x in re.findall(r"dissipated in +\S+ +(\S+)", report))
    assert work == pytest.approx(stored + lost, rel=1e-5)
    total = re.search(r"work (\S+) = stored (\S+) \+ dissipated (\S+);", report)
    assert float(total.group(1)) == pytest.approx(work, rel=1e-5)


def test_examples_copies_the_shipped_netlists_and_never_overwrites(tmp_path, capsys):
    from pathlib import Path

    from ve_circuits.cli import main

    shipped = Path(__file__).resolve().parents[2] / "netlists"
    assert main(["examples", str(tmp_path / "ex")]) == 0
    assert (tmp_path / "ex" / "kelvin.net").read_bytes() == (shipped / "kelvin.net").read_bytes()
    assert (tmp_path / "ex" / "data" / "polished_rod_load.csv").is_file()
    assert main(["examples", str(tmp_path / "ex")]) == 2
    assert "--force" in capsys.readouterr().err
    assert main(["examples", str(tmp_path / "ex"), "--force"]) == 0


def test_every_example_file_goes_into_the_wheel():
    """pyproject's data-files (installed under <prefix>/share/ve_circuits, where
    netlists_dir() looks in a non-editable install) name every folder of netlists/ that
    holds files, with a pattern that matches each of them."""
    import fnmatch
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    config = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    data = config["tool"]["setuptools"]["data-files"]
    for path in (root / "netlists").rglob("*"):
        if not path.is_file() or "__pycache__" in path.parts:
            continue
        folder = path.parent.relative_to(root).as_posix()
        patterns = data.get(f"share/ve_circuits/{folder}", [])
        assert any(fnmatch.fnmatch(path.relative_to(root).as_posix(), p) for p in patterns), path
