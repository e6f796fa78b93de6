"""The smooth nonlinear kinds against closed forms and an independent high-precision
integration (issue 21): a Duffing oscillator against mpmath's Taylor-series integrator,
a gas chamber compressed isothermally and adiabatically (p V^n constant), an orifice
draining into a compliance (closed form), and the linear limit of every kind against
today's linear elements on the exact LTI engine."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.timedomain.netsmooth import simulate_smooth
from ve_circuits.timedomain.timeresponse import simulate

ATM = 101325.0


def _duffing_taylor(t_end, h, *, m, c, k, k3, f0, w, x0, order=30):
    """An independent integrator: the Taylor series of x(t) about each step's start, to
    ``order``, from the recurrence of m x'' + c x' + k x + k3 x^3 = f0 sin(w t) (Cauchy
    products for x^3), in 30-digit mpmath arithmetic.  Returns x at every step."""
    mpmath.mp.dps = 30
    m, c, k, k3, f0, w, h = (mpmath.mpf(v) for v in (m, c, k, k3, f0, w, h))
    x, v, t = mpmath.mpf(x0), mpmath.mpf(0), mpmath.mpf(0)
    out = [x]
    for _ in range(round(t_end / float(h))):
        a = [x, v] + [mpmath.mpf(0)] * (order - 1)
        sq = [mpmath.mpf(0)] * (order + 1)
        cu = [mpmath.mpf(0)] * (order + 1)
        phase = w * t
        for i in range(order - 1):
            sq[i] = sum(a[j] * a[i - j] for j in range(i + 1))
            cu[i] = sum(sq[j] * a[i - j] for j in range(i + 1))
            s_i = w**i / mpmath.factorial(i) * mpmath.sin(phase + i * mpmath.pi / 2)
            a[i + 2] = (f0 * s_i - c * (i + 1) * a[i + 1] - k * a[i] - k3 * cu[i]) / (
                m * (i + 2) * (i + 1))
        x = sum(a[i] * h**i for i in range(order + 1))
        v = sum(i * a[i] * h ** (i - 1) for i in range(1, order + 1))
        t += h
        out.append(x)
    return [float(value) for value in out]


@pytest.mark.slow
def test_duffing_against_an_independent_taylor_integration():
    """m x'' + c x' + k x + k3 x^3 = F0 sin(2 pi f t), x(0) = 0.1, v(0) = 0 (the cubic
    term is 1x the linear one at the start): the engine against a 30th-order
    Taylor integrator in 30-digit mpmath arithmetic, to 1e-8 m (the engine at rtol 1e-10)."""
    m, c, k, k3, f0, freq, x0 = 1.0, 0.5, 100.0, 1e4, 5.0, 1.5, 0.1
    net = parse_netlist(f"M1 a {m}\nK1 a 0 poly={k},0,{k3}\nD1 a 0 {c}\n"
                        f"F1 a 0 SIN(0 {f0} {freq})\n.ic x(K1)={x0}\n")
    r = simulate_smooth(net, outputs=["x(K1)", "f(K1)"], t_end=2.0, dt=0.05, rtol=1e-10,
                        atol=1e-12)
    want = np.array(_duffing_taylor(2.0, 0.05, m=m, c=c, k=k, k3=k3, f0=f0,
                                    w=2 * math.pi * freq, x0=x0))
    np.testing.assert_allclose(r["x(K1)"], want, rtol=0, atol=1e-8)
    np.testing.assert_allclose(r["f(K1)"], k * want + k3 * want**3, rtol=0, atol=1e-5)
    assert np.ptp(want) > 0.15  # it moves: the cubic term is in play
    assert "Radau" in r.engine and "rtol 1e-10" in r.engine


def test_taylor_integrator_of_the_test_against_mpmath_odefun():
    """The test's Taylor integrator against mpmath.odefun over a short span (odefun is
    slow: 0.3 s of motion)."""
    pars = dict(m=1.0, c=0.5, k=100.0, k3=1e4, f0=5.0, w=2 * math.pi * 1.5, x0=0.1)
    mine = _duffing_taylor(0.3, 0.05, **pars)
    mpmath.mp.dps = 20

    def rhs(t, y):
        return [y[1], (pars["f0"] * mpmath.sin(pars["w"] * t) - pars["c"] * y[1]
                       - pars["k"] * y[0] - pars["k3"] * y[0] ** 3) / pars["m"]]

    exact = mpmath.odefun(rhs, 0, [mpmath.mpf(pars["x0"]), mpmath.mpf(0)])
    assert mine[-1] == pytest.approx(float(exact(0.3)[0]), abs=1e-13)


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_gas_chamber_compression_keeps_p_v_to_the_n(n):
    """A constant flow Q into a chamber of gas V0 at p0: its gas volume is V0 - Q t (by
    the flow alone), and (p + atm)(V0 - Q t)^n = (p0 + atm) V0^n to 1e-9 -- isothermal
    and adiabatic -- while the pressure more than doubles."""
    q, v0, p0 = 1e-4, 1e-3, 2e5
    net = parse_netlist(f".domain hydraulic\nQ1 a 0 {q}\nC1 a V={v0} p0={p0} n={n}\n")
    r = simulate_smooth(net, outputs=["p(a)", "p(C1)", "q(C1)"], t_end=5.0, dt=0.1)
    t = r.t
    invariant = (r["p(a)"] + ATM) * (v0 - q * t) ** n / ((p0 + ATM) * v0**n)
    np.testing.assert_allclose(invariant, 1.0, rtol=1e-9, atol=0)
    assert r["p(a)"][-1] + ATM > 1.99 * (p0 + ATM)  # the gas volume is halved
    np.testing.assert_allclose(r["q(C1)"][1:], q, rtol=1e-12)
    np.testing.assert_allclose(r["p(C1)"], r["p(a)"], rtol=1e-12)


def test_orifice_draining_into_a_compliance_closed_form():
    """A pressure step P through dp = k Q|Q| into a compliance C: with d = P - p,
    C d' = -sqrt(d / k), so sqrt(d) = sqrt(P) - t / (2 C sqrt(k)) until d = 0."""
    P, k, C = 1e5, 1e12, 1e-9
    net = parse_netlist(f".domain hydraulic\nP1 a 0 {P}\nR1 a b quad={k}\nC1 b 0 {C}\n")
    t_zero = 2 * C * math.sqrt(k) * math.sqrt(P)
    r = simulate_smooth(net, outputs=["p(b)", "q(R1)", "p(R1)"], t_end=0.8 * t_zero,
                        dt=0.08 * t_zero, rtol=1e-11, atol=1e-9)
    d = (math.sqrt(P) - r.t / (2 * C * math.sqrt(k))) ** 2
    np.testing.assert_allclose(P - r["p(b)"], d, rtol=1e-7)
    np.testing.assert_allclose(r["q(R1)"][1:], np.sqrt(d[1:] / k), rtol=1e-7)
    np.testing.assert_allclose(r["p(R1)"], d, rtol=1e-7)


def _both(linear: str, smooth: str, outputs, t_end, dt):
    exact = simulate(parse_netlist(linear), outputs=outputs, t_end=t_end, dt=dt)
    mine = simulate_smooth(parse_netlist(smooth), outputs=outputs, t_end=t_end, dt=dt,
                           rtol=1e-10, atol=1e-13)
    return np.asarray(exact.y), mine.y


def _poles_at_rest(smooth: str) -> np.ndarray:
    """The eigenvalues of the smooth engine's Jacobian at the zero state and input."""
    from ve_circuits.timedomain.netsmooth import smooth_system

    sys_ = smooth_system(parse_netlist(smooth), outputs=[]).system
    z = np.zeros(sys_.A.shape[0] + len(sys_.stateful))
    u = np.zeros(sys_.Bu.shape[1])
    v, slopes = sys_.sources(z, u)
    return np.sort_complex(np.linalg.eigvals(sys_.jacobian(z, u, v, slopes)))


def _linear_poles(linear: str) -> np.ndarray:
    from ve_circuits.analysis.statespace import numeric_state_space

    return np.sort_complex(np.linalg.eigvals(numeric_state_space(parse_netlist(linear)).A))


SPRING_REST = "M1 a 1\nM2 b 2\nK2 a b 300\nF1 b 0 SIN(0 1 1.3)\n"
ORIFICE_REST = ".domain hydraulic\nP1 a 0 SIN(0 1e5 2)\nC1 b 0 1e-9\nL1 b c 1e6\nR2 c 0 5e8\n"


@pytest.mark.parametrize(("linear", "smooth"), [
    (SPRING_REST + "K1 a 0 100\nD1 a b 0.5\n", SPRING_REST + "K1 a 0 poly=100\nD1 a b poly=0.5\n"),
    (SPRING_REST + "K1 a 0 100\nD1 a b 0.5\n",  # collinear tables: PCHIP is the line
     SPRING_REST + "K1 a 0 table=-1:-100,0:0,2:200\nD1 a b table=-3:-1.5,0:0,3:1.5\n"),
    (ORIFICE_REST + "R1 a b 1e9\n", ORIFICE_REST + "R1 a b quad=1e-3 lam=1e9\n"),
    (f".domain hydraulic\nQ1 a 0 1\nR1 a 0 1e9\nC1 a {1e-3 / (1.4 * (2e5 + ATM))!r}\n",
     ".domain hydraulic\nQ1 a 0 1\nR1 a 0 1e9\nC1 a V=1e-3 p0=2e5 n=1.4\n"),
])
def test_linear_limit_has_the_linear_elements_poles(linear, smooth):
    """Each kind's linear limit is today's element: the smooth engine's Jacobian at rest
    has the poles of the linear netlist, to rounding (1e-12 relative).  The gas chamber's
    limit is the compliance V / (n (p0 + atm)) = 1e-3 / (1.4 * 301325 Pa)."""
    mine, want = _poles_at_rest(smooth), _linear_poles(linear)
    scale = np.abs(want).max()
    np.testing.assert_allclose(mine, want, rtol=0, atol=1e-12 * scale)


@pytest.mark.slow
def test_linear_limit_of_spring_and_dashpot_in_time():
    """And in time: the polynomial spring and dashpot against K and D on the exact LTI
    engine, to 1e-7 of the range (the integrator at rtol 1e-10)."""
    lin, mine = _both(SPRING_REST + "K1 a 0 100\nD1 a b 0.5\n",
                      SPRING_REST + "K1 a 0 poly=100\nD1 a b poly=0.5\n",
                      ["x(a)", "x(b)", "f(K2)"], 1.5, 0.01)
    span = np.ptp(lin, axis=0)
    assert np.all(np.abs(mine - lin).max(axis=0) < 1e-7 * span)


def test_linear_limit_of_the_orifice_in_time():
    """An orifice with a laminar part R and a negligible quadratic part is today's R."""
    lin, mine = _both(ORIFICE_REST + "R1 a b 1e9\n", ORIFICE_REST + "R1 a b quad=1e-3 lam=1e9\n",
                      ["p(b)", "q(R2)"], 0.5, 0.005)
    span = np.ptp(lin, axis=0)
    assert np.all(np.abs(mine - lin).max(axis=0) < 1e-7 * span)


def test_small_signal_gas_chamber_is_a_compliance_v_over_n_p():
    """A gas chamber swept by a tiny flow is the compliance C = V0 / (n (p0 + atm)); its
    first nonlinear term is (n + 1)/2 * w / V0 relative, 2e-7 here, and the agreement is
    at that level (not better: the law is not linear)."""
    v0, p0, n = 1e-3, 3e5, 1.4
    cap = v0 / (n * (p0 + ATM))
    rest = ".domain hydraulic\nQ1 a 0 SIN(0 1e-9 0.5)\n"
    exact = simulate(parse_netlist(rest + f"C1 a {cap!r}\n"), outputs=["p(a)"], t_end=4.0,
                     dt=0.01)
    mine = simulate_smooth(parse_netlist(rest + f"C1 a V={v0} p0={p0} n={n}\n"),
                           outputs=["p(a)"], t_end=4.0, dt=0.01, rtol=1e-12, atol=1e-18)
    gauge = mine["p(a)"] - p0
    w_max = 2e-9 / (2 * math.pi * 0.5)
    bound = (n + 1) / 2 * w_max / v0
    span = np.ptp(exact.y[:, 0])
    diff = np.abs(gauge - exact.y[:, 0]).max() / span
    assert diff < 2 * bound
    assert bound < 1e-6


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_a_mass_on_a_gas_chamber_moves_as_an_independent_integration_says(n):
    """A 10 kg plunger (area 1e-3 m^2) on a chamber of 1e-4 m^3 at 1e5 Pa, pushed by 300 N:
    ``m x'' = F - A p``, ``p = (p0 + atm) (V0 / (V0 - A x))^n - atm`` (the gas taken in by
    the plunger's travel, resisting it), integrated here by scipy's DOP853 at rtol 1e-12.
    The law with dynamics in it, not the flow alone; it oscillates about A p = F."""
    from scipy.integrate import solve_ivp

    m, A, V0, p0, F = 10.0, 1e-3, 1e-4, 1e5, 300.0
    net = parse_netlist(f".domain mechanical\nM1 top {m}\nF1 top 0 {F}\nHA1 top 0 g 0 {A}\n"
                        f"HC1 g V={V0} p0={p0} n={n}\n")
    r = simulate_smooth(net, outputs=["x(top)", "p(g)"], t_end=0.5, dt=1e-3)

    def pressure(x):
        return (p0 + ATM) * (V0 / (V0 - A * x)) ** n - ATM

    def rhs(_, z):
        return [z[1], (F - A * pressure(z[0])) / m]

    ref = solve_ivp(rhs, (0.0, 0.5), [0.0, 0.0], t_eval=r.t, method="DOP853", rtol=1e-12,
                    atol=1e-15)
    x = ref.y[0]
    assert np.ptp(x) > 0.01 and np.ptp(pressure(x)) > 1e5  # the gas law is exercised
    np.testing.assert_allclose(r["x(top)"], x, rtol=0, atol=1e-9 * np.ptp(x))  # its rtol
    np.testing.assert_allclose(r["p(g)"], pressure(x), rtol=0, atol=1e-9 * np.ptp(pressure(x)))
