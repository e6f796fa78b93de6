"""``phase`` starts where ``simulate`` starts: from the netlist's ``.ic`` (its help, the
data's docstring and the figure's title said "from rest"; a Coulomb oscillator released
at x(K1) = 0.105 m drew its spiral from there under a title saying rest)."""

from __future__ import annotations

import numpy as np

_RELEASED = "M1 a 1\nK1 a 0 100\nD1 a 0 0.5\n.ic x(K1)=0.105\n"
_PUSHED = "M1 a 1\nK1 a 0 100\nD1 a 0 0.5\nF1 a 0 1\n"


def test_the_portrait_starts_at_the_ic(cli, tmp_path):
    net = tmp_path / "c.net"
    net.write_text(_RELEASED)
    done = cli("phase", str(net), "--node", "a", "--t-end", "1", "--csv",
               str(tmp_path / "p.csv"))
    assert done.returncode == 0, done.stderr
    rows = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1, usecols=(1, 2))
    assert rows[0, 0] == 0.105 and rows[0, 1] == 0.0  # x(a) = the stretch, at rest


def test_the_figure_title_says_from_the_ic_or_from_rest(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    from ve_circuits.cli.app import main

    titles = []
    real = plt.Axes.set_title

    def record(self, text, *args, **kwargs):
        titles.append(text)
        return real(self, text, *args, **kwargs)

    monkeypatch.setattr(plt.Axes, "set_title", record)
    for name, text in (("c", _RELEASED), ("r", _PUSHED)):
        net = tmp_path / f"{name}.net"
        net.write_text(text)
        assert main(["phase", str(net), "--node", "a", "--t-end", "1", "--plot",
                     str(tmp_path / f"{name}.png")]) == 0
    assert any("phase portrait of a from its .ic start" in t for t in titles[:1])
    assert any("phase portrait of a from rest" in t for t in titles[1:])


def test_the_command_list_says_where_phase_starts(cli):
    top = " ".join(cli("--help").stdout.split())
    assert "mechanical node from the netlist's .ic start (rest without one)" in top
    assert "mechanical node from rest" not in top
