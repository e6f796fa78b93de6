"""Printed poles and zeros of a free chain (a rigid-body double pole at 0: a Jordan block).

The eigenvectors of a defective eigenvalue are nearly parallel, so modal
couplings blow up there; the poles used to be chosen by those couplings and a
free 40-mass chain printed 2 of its 80 poles.  Expected values here are closed
forms: a free-free chain of N unit masses and unit springs has the frequencies
``2 sin(k pi / (2N))``, k = 0..N-1 (k = 0 the rigid body), and the zeros of the
driving-point receptance are the frequencies of the chain with its first mass
held, from ``eigvalsh`` of that chain's stiffness matrix written in the test.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from ve_circuits.analysis.laplace import numeric_factors_all
from ve_circuits.netlist.parser import parse_netlist

N = 40


def _free_chain(n: int) -> str:
    lines = ["F1 n1 0 1"] + [f"M{i} n{i} 1" for i in range(1, n + 1)]
    lines += [f"K{i} n{i} n{i + 1} 1" for i in range(1, n)]
    return "\n".join(lines) + "\n"


def _free_free_frequencies(n: int) -> np.ndarray:
    return np.sort(2.0 * np.sin(np.arange(1, n) * np.pi / (2 * n)))


@pytest.fixture(scope="module")
def factors():
    return {f.output: f for f in numeric_factors_all(parse_netlist(_free_chain(N)), "F1",
                                                     [f"x(n{N})", f"v(n{N})", "x(n1)"])}


def test_every_pole_of_the_far_displacement(factors):
    f = factors[f"x(n{N})"]
    assert f.poles.size == 2 * N
    assert np.count_nonzero(f.poles == 0) == 2  # the rigid body, a double pole
    assert np.max(np.abs(f.poles.real)) <= 1e-9 * np.max(np.abs(f.poles))
    upper = np.sort(f.poles.imag[f.poles.imag > 0])
    assert np.max(np.abs(upper - _free_free_frequencies(N))) <= 1e-9
    assert f.zeros is not None and f.zeros.size == 0  # x(nN)/F1 = 1/(s^2 ...): no zeros
    assert f.dc_gain == float("inf")


def test_velocity_output_keeps_one_pole_at_the_origin(factors):
    f = factors[f"v(n{N})"]
    assert f.poles.size == 2 * N - 1
    assert np.count_nonzero(f.poles == 0) == 1
    assert f.dc_gain == float("inf")


def test_driving_point_zeros_are_the_held_chain_frequencies(factors):
    f = factors["x(n1)"]
    assert f.poles.size == 2 * N
    held = np.diag(np.full(N - 1, 2.0)) - np.diag(np.ones(N - 2), 1) - np.diag(np.ones(N - 2), -1)
    held[-1, -1] = 1.0  # the last mass has one spring
    expected = np.sort(np.sqrt(np.linalg.eigvalsh(held)))
    assert f.zeros is not None and f.zeros.size == 2 * (N - 1)
    assert np.max(np.abs(f.zeros.real)) <= 1e-9
    assert np.max(np.abs(np.sort(f.zeros.imag[f.zeros.imag > 0]) - expected)) <= 1e-9


def test_cli_prints_them_all(tmp_path):
    path = tmp_path / "free.net"
    path.write_text(_free_chain(N), encoding="utf-8")
    run = subprocess.run([sys.executable, "-m", "ve_circuits", "tf", str(path), "--from", "F1",
                          "--to", f"x(n{N})", "--numeric"], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert f"{2 * N} poles" in run.stdout
    assert "DC gain: infinite (pole at s = 0, order 2)" in run.stdout
