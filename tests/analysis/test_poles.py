"""Printed poles and zeros come from eigenvalues of the realisation, not polynomial roots.

References: eigenvalues of the assembled A (numpy.linalg.eigvals, computed
here), closed forms (a uniform lossless chain's frequencies
``2 sqrt(k/m) sin((2j-1) pi / (2(2N+1)))``), and physics (a network with a
dashpot on every mass is asymptotically stable; one without dashpots is lossless).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ve_circuits.analysis.laplace import numeric_factors
from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.cli.app import main
from ve_circuits.netlist.parser import parse_netlist

KELVIN = Path(__file__).resolve().parents[2] / "netlists" / "kelvin.net"


def chain(N: int, *, c: float | None, kv: float | None = None) -> str:
    lines = [".param m=1 k=100", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, N)] + [f"K{N} n{N} 0 k"]
    if c is not None:
        lines += [f"D{i} n{i} 0 {c}" for i in range(1, N + 1)]
    if kv is not None:
        lines += [f"DK{i} n{i} n{i + 1} {kv}" for i in range(1, N)] + [f"DK{N} n{N} 0 {kv}"]
    return "\n".join(lines)


def random_network(rng: np.random.Generator, n: int, *, lossless: bool) -> str:
    """Masses on a random tree of springs plus random extra springs (and dashpots)."""
    lines = ["F1 n1 0 1"]
    for i in range(1, n + 1):
        parent = int(rng.integers(0, i)) if i > 1 else 0
        lines.append(f"M{i} n{i} {rng.uniform(0.2, 5.0)!r}")
        lines.append(f"K{i} n{i} {'n' + str(parent) if parent else '0'} {rng.uniform(1, 100)!r}")
        if not lossless:
            lines.append(f"D{i} n{i} 0 {rng.uniform(0.05, 5.0)!r}")
    for j in range(int(rng.integers(0, n))):
        a, b = rng.choice(np.arange(0, n + 1), 2, replace=False)
        lines.append(f"KX{j} {'n' + str(a) if a else '0'} {'n' + str(b) if b else '0'} "
                     f"{rng.uniform(1, 100)!r}")
        if not lossless and rng.random() < 0.5:
            lines.append(f"DX{j} {'n' + str(a) if a else '0'} {'n' + str(b) if b else '0'} "
                         f"{rng.uniform(0.05, 5.0)!r}")
    return "\n".join(lines)


def printed_poles(tmp_path, text: str, out: str) -> tuple[np.ndarray, np.ndarray]:
    path = tmp_path / "net.net"
    path.write_text(text)
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["tf", str(path), "--from", "F1", "--to", out, "--numeric", "--json"]) == 0
    obj = json.loads(buf.getvalue())
    poles = np.array([complex(*p) for p in obj["poles"]])
    zeros = np.array([complex(*z) for z in obj["zeros"]]) if obj["zeros"] is not None else None
    return poles, zeros


def match_error(got: np.ndarray, want: np.ndarray) -> float:
    """Largest relative distance from each wanted value to the nearest printed one."""
    scale = np.max(np.abs(want))
    return float(max(np.min(np.abs(got - w)) for w in want) / scale)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 8))
def test_random_stable_networks_print_stable_poles(tmp_path_factory, seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    text = random_network(rng, n, lossless=False)
    poles, _ = printed_poles(tmp_path_factory.mktemp("p"), text, "x(n1)")
    assert poles.size > 0
    assert np.all(poles.real < 0), poles


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 8))
def test_lossless_networks_print_imaginary_poles(tmp_path_factory, seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    text = random_network(rng, n, lossless=True)
    poles, _ = printed_poles(tmp_path_factory.mktemp("p"), text, "x(n1)")
    assert poles.size > 0
    assert np.all(poles.real == 0.0), poles  # on the axis exactly (energy is conserved)


def test_undamped_50_mass_chain_poles_match_closed_form(tmp_path) -> None:
    """The np.roots of the expanded denominator gave real parts up to +-10 rad/s here."""
    N, k, m = 50, 100.0, 1.0
    poles, zeros = printed_poles(tmp_path, chain(N, c=None), f"x(n{N})")
    j = np.arange(1, N + 1)
    w = 2 * np.sqrt(k / m) * np.sin((2 * j - 1) * np.pi / (2 * (2 * N + 1)))
    want = np.concatenate((1j * w, -1j * w))
    assert poles.size == 2 * N
    assert match_error(poles, want) <= 1e-9
    assert np.all(np.abs(poles.real) <= 1e-9 * np.abs(poles))
    assert zeros is not None and zeros.size == 0


def test_kelvin_zero_at_origin_and_poles(tmp_path, capsys) -> None:
    """v(top)/F1 of the Kelvin model: s (s/5 + 8) / (s^3/5 + 8 s^2 + 4 s/5 + 16)."""
    assert main(["tf", str(KELVIN), "--from", "F1", "--to", "v(top)",
                 "--numeric"]) == 0
    out = capsys.readouterr().out
    assert "zeros: -40+0j, 0+0j" in out
    want = np.roots([1 / 5, 8, 4 / 5, 16])  # a 3rd-degree polynomial: roots are accurate
    with open(KELVIN, encoding="utf-8") as fh:
        f = numeric_factors(parse_netlist(fh.read()), "F1", "v(top)")
    assert match_error(f.poles, want) <= 1e-12


def test_damped_ladder_poles_match_eig_of_A() -> None:
    for text, N in ((chain(100, c=0.5), 100), (chain(100, c=None, kv=0.01), 100)):
        net = parse_netlist(text)
        f = numeric_factors(net, "F1", f"x(n{N})")
        assert f.solver == "classical"
        A = numeric_state_space(net, outputs=[f"x(n{N})"]).A
        want = np.linalg.eigvals(A)
        assert f.poles.size == want.size
        assert match_error(f.poles, want) <= 1e-9
        assert match_error(want, f.poles) <= 1e-9


def test_tf_numeric_1000_segment_ladder_is_fast_and_factored(tmp_path) -> None:
    """Issue 9: a LinAlgError (inf/NaN) from 150 segments and a RecursionError at 1000."""
    path = tmp_path / "rod.net"
    path.write_text(chain(1000, c=0.5))
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "ve_circuits", "tf", str(path), "--from", "F1",
                           "--to", "x(n1000)", "--numeric", "--json"], capture_output=True,
                          text=True, timeout=120)
    elapsed = time.perf_counter() - t0
    assert done.returncode == 0, done.stderr
    obj = json.loads(done.stdout)
    assert obj["factored"] is True and len(obj["poles"]) == 2000 and obj["zeros"] == []
    poles = np.array([complex(*p) for p in obj["poles"]])
    assert np.all(np.isfinite(poles)) and np.all(poles.real < 0)
    # the static compliance of the bottom spring: x(n1000) = F / k
    assert obj["dc_gain"] == pytest_approx(0.01)
    assert elapsed < 60  # generous for a loaded CI machine; the benchmark records ~4 s


def pytest_approx(value: float):
    import pytest

    return pytest.approx(value, rel=1e-12)


def test_ss_numeric_prints_sparse_equations(tmp_path, capsys) -> None:
    path = tmp_path / "rod.net"
    path.write_text(chain(40, c=0.5))
    assert main(["ss", str(path), "--to", "x(n40)", "--numeric"]) == 0
    out = capsys.readouterr().out
    assert "equations (80 states" in out
    assert "  d v(n1)/dt = -0.5*v(n1) - f(K1) + F1" in out
    assert "  d f(K40)/dt = 100*v(n40)" in out
    assert "  x(n40) = 0.01*f(K40)" in out


def test_a_lossless_network_has_its_poles_on_the_imaginary_axis_exactly():
    """No dashpot: energy is conserved, every pole is imaginary -- printed as such, not as
    6.7e-16+2j (which reads as unstable).  Two masses, two springs: 2 s^4 + 15 s^2 + 12, so
    s^2 = (-15 +- sqrt(129)) / 4 by hand.  A dashpot of 1e-9 N s/m keeps its real part."""
    import math

    import numpy as np

    from ve_circuits.analysis.laplace import numeric_factors
    from ve_circuits.netlist.parser import parse_netlist

    net = parse_netlist("M1 a 1\nK1 a b 4\nM2 b 2\nK2 b 0 3\nF1 a 0 1")
    f = numeric_factors(net, "F1", "x(b)")
    assert np.all(f.poles.real == 0.0)
    omegas = sorted(math.sqrt((15 + sign * math.sqrt(129)) / 4) for sign in (-1, 1))
    np.testing.assert_allclose(sorted(set(np.abs(f.poles.imag).round(12))), omegas,
                               rtol=1e-12)
    damped = numeric_factors(parse_netlist("M1 a 1\nK1 a 0 4\nD1 a 0 1e-9\nF1 a 0 1"),
                             "F1", "x(a)")
    # (the real part of a 2 rad/s pole is known to the eigensolver's eps |lambda|, 4e-16)
    np.testing.assert_allclose(damped.poles.real, [-5e-10, -5e-10], rtol=0, atol=2e-15)
