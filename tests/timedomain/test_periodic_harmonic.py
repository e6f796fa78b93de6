"""Periodic steady state of a large rod ladder under a constant plus a sine, by sparse solves.

The expected values are an independent phasor solution written here:
``(-w^2 M + i w C + K) X = F`` and ``K x_dc = F_dc`` for the chain's mass,
damping and stiffness matrices, built by hand.  1000 segments (2,000 masses and
springs) is where ``periodic_response`` keeps the model sparse; before, its
periodic start formed ``expm(A T)`` densely (6,000 states: 369 s and 2.8 GB).
"""

from __future__ import annotations

import numpy as np

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.timeresponse import periodic_response

N, MASS, STIFF, DAMP, FREQ, DC = 1000, 1.0, 100.0, 0.5, 0.5, 0.3


def _ladder() -> str:
    lines = [f"F1 n1 0 SIN({DC} 1 {FREQ})"]
    lines += [f"M{i} n{i} {MASS}" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} {STIFF}" for i in range(1, N)] + [f"K{N} n{N} 0 {STIFF}"]
    lines += [f"D{i} n{i} 0 {DAMP}" for i in range(1, N + 1)]
    return "\n".join(lines)


def test_sine_periodic_state_of_a_1000_segment_ladder_matches_the_phasor_solution():
    r = periodic_response(parse_netlist(_ladder()), outputs=["x(n1)", f"x(n{N})"],
                          period=1 / FREQ, dt=2e-3)
    k = np.zeros((N, N))
    for i in range(N - 1):
        k[i, i] += STIFF
        k[i + 1, i + 1] += STIFF
        k[i, i + 1] -= STIFF
        k[i + 1, i] -= STIFF
    k[N - 1, N - 1] += STIFF
    w = 2 * np.pi * FREQ
    force = np.zeros(N)
    force[0] = 1.0
    phasor = np.linalg.solve(k - w**2 * MASS * np.eye(N) + 1j * w * DAMP * np.eye(N), force)
    static = np.linalg.solve(k, DC * force)
    for name, i in (("x(n1)", 0), (f"x(n{N})", N - 1)):
        want = static[i] + np.imag(phasor[i] * np.exp(1j * w * r.t))
        np.testing.assert_allclose(r[name], want, rtol=0, atol=1e-10 * np.max(np.abs(want)))
    assert r.periodic and r.engine == "classical"
