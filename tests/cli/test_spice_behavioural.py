"""``ve-circuits spice`` of friction and the smooth kinds: the smoothing is stated in the deck
and on stderr; hostile input exits 2 with FILE:LINE or the option, never a traceback."""

from __future__ import annotations

import os
import subprocess

import pytest

from ve_circuits.analog.spice import find_ngspice

COULOMB = "M1 a 1\nK1 a 0 100\nY1 a 0 Fs=1\n.ic x(K1)=0.105\n"


def _spice(cli, net, *extra: str) -> subprocess.CompletedProcess:
    return cli("spice", str(net), "--analogy", "force-current", "--t-end", "1", "--dt",
                "0.001", *extra)


@pytest.mark.slow
def test_the_friction_deck_states_its_smoothing_and_v_eps(tmp_path, cli):
    net = tmp_path / "coulomb.net"
    net.write_text(COULOMB)
    r = _spice(cli, net, "--v-eps", "5e-4")
    assert r.returncode == 0, r.stderr
    comment = [line for line in r.stdout.splitlines() if "smoothed" in line]
    assert comment and comment[0].startswith("*")
    assert "v_eps = 0.0005 m/s" in comment[0] and "tanh" in comment[0]
    assert "BY1 n_a 0 I={(1.0*tanh((V(n_a,0))/0.0005))}" in r.stdout
    assert "approximation: friction Y1 smoothed" in r.stderr and "v_eps = 0.0005" in r.stderr
    deck = tmp_path / "coulomb.cir"
    r = _spice(cli, net, "-o", str(deck))
    assert r.returncode == 0 and "v_eps = 1e-06 m/s" in deck.read_text()
    assert "v_eps = 1e-06" in r.stderr  # the default, said
    r = _spice(cli, net, "-o", str(deck))  # no --force: not overwritten
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_an_orifice_deck_says_the_laminar_part_it_added(tmp_path, cli):
    net = tmp_path / "orifice.net"
    net.write_text(".domain hydraulic\nP1 a 0 1e5\nR1 a b quad=1e12\nC1 b 1e-10\n")
    r = _spice(cli, net, "--dp-eps", "1e-4")
    assert r.returncode == 0, r.stderr
    # 2 sqrt(k dp_eps) = 2 sqrt(1e12 * 1e-4) = 2e4 Pa*s/m^3
    assert "lam = 2e+04 Pa*s/m^3" in r.stderr and "lam = 2e+04 Pa*s/m^3" in r.stdout
    # no mechanical part: the analogy does not matter (the hydraulic part maps the same)
    r = cli("spice", str(net), "--analogy", "force-voltage", "--t-end", "1", "--dt", "0.001")
    assert r.returncode == 0 and "BR1 n_a n_b" in r.stdout, r.stderr


@pytest.mark.skipif(find_ngspice() is None and os.environ.get("REQUIRE_NGSPICE") != "1",
                    reason="ngspice is not installed (set REQUIRE_NGSPICE=1 to make this a "
                    "failure)")
def test_run_compares_the_smoothed_friction_with_the_exact_events(tmp_path, cli):
    net = tmp_path / "coulomb.net"
    net.write_text(COULOMB)
    r = _spice(cli, net, "--run", "--to", "f(K1)", "--to", "v(a)")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "exact events" in r.stdout and r.stdout.count("within") == 2
    assert "approximation: friction Y1 smoothed" in r.stdout


@pytest.mark.parametrize("option", ["--v-eps", "--dp-eps"])
@pytest.mark.parametrize("value", ["0", "-1e-4", "nan", "inf", "fast"])
def test_a_bad_smoothing_is_refused(option, value, tmp_path, cli):
    net = tmp_path / "coulomb.net"
    net.write_text(COULOMB)
    r = _spice(cli, net, option, value)
    assert r.returncode == 2 and option in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize(("line", "says"), [
    ("Y1 a 0 Fs=2 Fk=1", "holds no force above Fk"),
    ("B1 a 0 0.1\nY2 a 0 Fs=1", "inerter B1: not written"),
])
def test_friction_the_deck_cannot_write_is_refused_at_its_line(line, says, tmp_path, cli):
    net = tmp_path / "bad.net"
    net.write_text(f"M1 a 1\nK1 a 0 100\n{line}\n")
    r = _spice(cli, net)
    assert r.returncode == 2, r.stderr
    assert f"{net}:3: error:" in r.stderr and says in r.stderr and "Traceback" not in r.stderr


def test_an_output_the_deck_cannot_write_is_refused(tmp_path, cli):
    net = tmp_path / "coulomb.net"
    net.write_text(COULOMB)
    r = _spice(cli, net, "--to", "a(a)")
    assert r.returncode == 2 and "writes v(node)" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.skipif(find_ngspice() is None and os.environ.get("REQUIRE_NGSPICE") != "1",
                    reason="ngspice is not installed")
def test_run_of_a_smooth_spring_beside_a_friction_says_the_engines_are_not_joined(tmp_path,
                                                                                  cli):
    """The deck is written (ngspice runs both laws), but no engine of ve_circuits takes the
    two together: --run says so at the friction's line, before ngspice runs, exit 2.
    Before, it ran ngspice and then said the spring needs a linear network for a state
    space, and to use simulate (which refuses it too)."""
    net = tmp_path / "mixed.net"
    net.write_text("V1 p 0 SIN(0 0.3 1)\nK0 p a 2000\nM1 a 1\nK3 a 0 poly=2000,0,1e5\n"
                   "K1 a b 2000\nM2 b 0.5\nD2 b 0 0.1\nY2 b 0 Fs=1.0\n", encoding="utf-8")
    r = _spice(cli, net, "--run", "-o", str(tmp_path / "mixed.cir"))
    assert r.returncode == 2, r.stderr
    assert "mixed.net:8: error: Coulomb friction Y2 with smooth nonlinear elements" in r.stderr
    assert "not joined yet" in r.stderr and "state space" not in r.stderr
    assert "Traceback" not in r.stderr and (tmp_path / "mixed.cir").exists()
