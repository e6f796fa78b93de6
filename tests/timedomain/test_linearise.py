"""``ss``/``tf --at``: smooth nonlinear elements linearised about an operating point,
against hand-derived tangents (issue 21)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.errors import AnalysisError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.linearise import linearised

ATM = 101325.0
DUFFING = "M1 a {m}\nK1 a 0 poly={k},0,{k3}\nD1 a 0 {c}\nF1 a 0 {f0}\n"


def test_duffing_at_its_equilibrium_is_k_plus_3_k3_x0_squared():
    """The static force F0 stretches the spring to the real root of k x + k3 x^3 = F0
    (numpy's polynomial roots, not the engine); the small-signal stiffness is
    k + 3 k3 x0^2, so the poles are the roots of m s^2 + c s + k_t."""
    m, k, k3, c, f0 = 2.0, 100.0, 1e4, 0.8, 50.0
    net = parse_netlist(DUFFING.format(m=m, k=k, k3=k3, c=c, f0=f0))
    lin, notes = linearised(net)
    roots = np.roots([k3, 0.0, k, -f0])
    x0 = float(roots[np.abs(roots.imag) < 1e-12].real[0])
    kt = k + 3 * k3 * x0**2
    assert float(lin.element("K1").value) == pytest.approx(kt, rel=1e-12)
    poles = np.sort_complex(np.linalg.eigvals(numeric_state_space(lin).A))
    np.testing.assert_allclose(poles, np.sort_complex(np.roots([m, c, kt])), rtol=1e-12)
    assert "equilibrium" in notes[0] and "F1 = 50" in notes[0] and f"{x0:.6g}" in notes[0]


def test_duffing_at_a_given_stretch():
    net = parse_netlist(DUFFING.format(m=1, k=100, k3=1e4, c=0.5, f0=0))
    lin, notes = linearised(net, at={"x(K1)": -0.05})
    assert float(lin.element("K1").value) == pytest.approx(100 + 3e4 * 0.0025, rel=1e-12)
    assert "given operating point" in notes[0]


def test_nonlinear_dashpot_at_a_velocity_and_a_gas_chamber_at_its_equilibrium():
    """A dashpot f = c1 w + c2 w|w| at w0: c1 + 2 c2 |w0|.  A gas chamber on a node fed by
    a flow Q through a resistance R to the reservoir settles at p = Q R; its gas then has
    V (P0/P)^(1/n) of volume and the compliance V_g / (n P), so the pole is -1/(R C)."""
    net = parse_netlist("M1 a 1\nK1 a 0 50\nD1 a 0 poly=3,2\n")
    lin, _ = linearised(net, at={"v(D1)": -0.5})
    assert float(lin.element("D1").value) == pytest.approx(3 + 2 * 2 * 0.5, rel=1e-12)
    q, r, v0, p0, n = 1e-5, 2e10, 1e-3, 1e5, 1.4
    gas = parse_netlist(f".domain hydraulic\nQ1 a 0 {q}\nR1 a 0 {r}\n"
                        f"C1 a V={v0} p0={p0} n={n}\n")
    lin, _ = linearised(gas)
    p_abs = q * r + ATM
    vg = v0 * ((p0 + ATM) / p_abs) ** (1 / n)
    cap = vg / (n * p_abs)
    assert float(lin.element("C1").value) == pytest.approx(cap, rel=1e-9)
    pole = np.linalg.eigvals(numeric_state_space(lin).A)
    np.testing.assert_allclose(pole, [-1 / (r * cap)], rtol=1e-9)


def test_orifice_small_signal_resistance_and_its_refusal_at_zero_flow():
    """dp = k Q|Q| at Q0: R = 2 k |Q0|; at zero flow with no laminar part it is 0 (a
    short), refused with the reason; with lam it is lam."""
    base = ".domain hydraulic\nP1 a 0 0\nR1 a b quad=1e12{lam}\nC1 b 0 1e-9\n"
    lin, _ = linearised(parse_netlist(base.format(lam="")), at={"q(R1)": 2e-4})
    assert float(lin.element("R1").value) == pytest.approx(2 * 1e12 * 2e-4, rel=1e-9)
    with pytest.raises(AnalysisError, match="small-signal resistance is 0"):
        linearised(parse_netlist(base.format(lam="")))
    lin, _ = linearised(parse_netlist(base.format(lam=" lam=3e8")))
    assert float(lin.element("R1").value) == pytest.approx(3e8, rel=1e-12)


@pytest.mark.parametrize(("at", "match"), [
    ({"x(K9)": 0.1}, "not a smooth element"),
    ({"v(K1)": 0.1}, "takes x\\(K1\\)"),
    ({"x(K1)": float("nan")}, "finite"),
])
def test_bad_operating_points(at, match):
    net = parse_netlist(DUFFING.format(m=1, k=100, k3=1e4, c=0.5, f0=0))
    with pytest.raises(AnalysisError, match=match):
        linearised(net, at=at)


def test_cli_ss_and_tf_say_the_linearisation(tmp_path, capsys):
    from ve_circuits.cli.app import main

    net = tmp_path / "duffing.net"
    net.write_text(DUFFING.format(m=1, k=100, k3=1e4, c=0.5, f0=0))
    assert main(["tf", str(net), "--from", "F1", "--to", "x(a)", "--numeric",
                 "--at", "x(K1)=0.1"]) == 0
    out = capsys.readouterr().out
    assert "linearised about the given operating point" in out and "400" in out
    assert main(["ss", str(net), "--at", "equilibrium"]) == 0
    out = capsys.readouterr().out
    assert "linearised about the equilibrium" in out and "100" in out
    assert main(["ss", str(net)]) == 2  # refused with the reason, --at named
    assert "--at" in capsys.readouterr().err
    assert main(["ss", "--steps", str(net)]) == 2
    assert "nonlinear spring K1 is nonlinear" in capsys.readouterr().err
    assert main(["ss", "--steps", str(net), "--at", "x(K1)=0.1"]) == 0
    out = capsys.readouterr().out
    assert "linearised about" in out and "400" in out


def test_an_equilibrium_the_root_finder_misses_says_why_in_its_own_words(cli):
    """The shipped gas shock absorber: its orifice has no laminar part, so at the
    equilibrium's zero flow its law is flat. The refusal names the orifice and the
    remedies, exit 2, and none of scipy's own wording reaches the user."""
    net = Path(__file__).resolve().parents[2] / "netlists" / "nonlinear" / \
        "gas_shock_absorber.net"
    r = cli("ss", str(net), "--at", "equilibrium")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "orifice HR1 has no laminar part" in r.stderr and "lam=" in r.stderr
    assert "Jacobian" not in r.stderr and "iteration is not making" not in r.stderr


def test_friction_with_at_is_refused_as_event_laws_not_as_missing(cli):
    net = Path(__file__).resolve().parents[2] / "netlists" / "nonlinear" / \
        "coulomb_oscillator.net"
    r = cli("ss", str(net), "--at", "equilibrium")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "Y1 switch between linear laws at events" in r.stderr


def test_json_and_latex_carry_the_linearisation_note(tmp_path, cli):
    """The small-signal network's documents say they are one: the JSON object's
    ``linearised`` and the LaTeX's leading comment give the tangent (Duffing at F = 5 N:
    k + 3 k3 x0^2 with 100 x0 + 1e4 x0^3 = 5, by bisection here)."""
    import json

    lo, hi = 0.0, 0.1
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if 100 * mid + 1e4 * mid ** 3 < 5 else (lo, mid)
    k_t = 100 + 3e4 * lo * lo
    net = tmp_path / "duffing.net"
    net.write_text("M1 a 1\nK1 a 0 poly=100,0,1e4\nF1 a 0 5\n")
    r = cli("tf", str(net), "--from", "F1", "--to", "x(a)", "--at", "equilibrium", "--json")
    assert r.returncode == 0, r.stderr
    note = json.loads(r.stdout)["linearised"][0]
    assert note.startswith("linearised about the equilibrium") and f"{k_t:.6g} N/m" in note
    r = cli("ss", str(net), "--at", "equilibrium", "--latex")
    assert r.returncode == 0 and r.stdout.startswith("% linearised about the equilibrium")


def test_an_operating_point_past_floating_points_range_is_refused(tmp_path, cli):
    """``--at x(K1)=1e300`` on a cubic spring: its tangent ``k + 3 k3 x^2`` overflows.
    Refused with the element, its point and what to give, exit 2 (it was an internal
    error, exit 1); a large but finite tangent is still given."""
    net = tmp_path / "duffing.net"
    net.write_text(DUFFING.format(m=1, k=100, k3=1e4, c=0.5, f0=0))
    r = cli("ss", str(net), "--at", "x(K1)=1e300")
    assert r.returncode == 2 and "internal error" not in r.stderr
    assert "K1 at x(K1) = 1e+300 m: its tangent is not a finite number" in r.stderr
    r = cli("ss", str(net), "--steps", "--at", "x(K1)=1e300")
    assert r.returncode == 2 and "its tangent is not a finite number" in r.stderr
    r = cli("ss", str(net), "--at", "x(K1)=1e100")
    assert r.returncode == 0 and "tangent stiffness 3e+204 N/m" in r.stdout
