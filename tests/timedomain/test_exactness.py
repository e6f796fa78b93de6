"""Exactness of time responses against an independent reference (issue 9).

The reference is written here, not taken from the package: each input is
described from its SPICE definition as a piecewise-linear part (a list of
``(time, value)`` points with repeated times for jumps) plus the linear
generators of its smooth parts; the state ``[x; u; u'; w]`` is propagated
with one matrix exponential per piece (``scipy.linalg.expm``) from
breakpoint to breakpoint, and to each output time from the last one.  Only
the assembled ``A, B, C, D, D1`` come from the package (the assembly has its
own closed-form tests); everything about time, grids, jumps and generators
is checked here.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from ve_circuits.analysis.statespace import numeric_state_space
from ve_circuits.errors import AnalysisError, DroppedImpulseWarning, TopologyError
from ve_circuits.netlist.parser import parse_netlist
from ve_circuits.netlist.topology import dangling_nodes
from ve_circuits.timedomain.timeresponse import periodic_response, simulate

RTOL = 1e-9


def test_docs_state_this_tolerance():
    """docs/simulation.md's exactness paragraph says the tolerance the tests here assert."""
    import re
    from pathlib import Path

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "simulation.md")
                    .read_text(encoding="utf-8").split())
    found = re.search(r"one `scipy\.linalg\.expm` per piece\), to (1e-\d+) relative, right and "
                      r"left limits", text)
    assert found, "docs/simulation.md: the exactness sentence changed: update this test"
    assert float(found.group(1)) == RTOL


# ---------------------------------------------------------------------------
# the reference: inputs from their definitions, propagation by expm
# ---------------------------------------------------------------------------


@dataclass
class RefInput:
    """``u(t) = pl(t) + sum_modes c.w(t)`` for ``t > 0``; zero before ``t = 0``."""

    points: list[tuple[float, float]]  # piecewise linear, constant outside, repeats = jumps
    modes: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)

    def pl(self, t: float, side: str) -> float:
        """Left (``side='left'``) or right limit of the piecewise-linear part at ``t``."""
        ts = [p[0] for p in self.points]
        vs = [p[1] for p in self.points]
        if side == "right":
            if t >= ts[-1]:
                return vs[-1]
            k = max(i for i in range(len(ts)) if ts[i] <= t) if t >= ts[0] else -1
        else:
            if t <= ts[0]:
                return vs[0]
            k = max(i for i in range(len(ts)) if ts[i] < t)
            if k == len(ts) - 1:
                return vs[-1]
        if k < 0:
            return vs[0]
        t0, t1, v0, v1 = ts[k], ts[k + 1], vs[k], vs[k + 1]
        return v0 + (v1 - v0) * (t - t0) / (t1 - t0)

    def times(self) -> list[float]:
        return [p[0] for p in self.points] + [m[0] for m in self.modes]

    def total(self, t: float) -> float:
        """The whole input at ``t > 0`` (right limit), for the self-check."""
        out = self.pl(t, "right")
        for start, S, c, w0 in self.modes:
            if t >= start:
                out += float(c @ sla.expm(S * (t - start)) @ w0)
        return out


def _snap(inp: RefInput, t_out: np.ndarray) -> RefInput:
    """Times written as sums (``td + k per + tr``) are only known to rounding: an input
    time within ``1e-12 T`` of an output time is taken to be that output time."""
    tol = 1e-12 * float(t_out[-1])

    def snap(t: float) -> float:
        i = int(np.argmin(np.abs(t_out - t)))
        return float(t_out[i]) if abs(t_out[i] - t) <= tol else t

    return RefInput([(snap(t), v) for t, v in inp.points],
                    [(snap(s), S, c, w0) for s, S, c, w0 in inp.modes])


def reference(A, B, C, D, D1, inputs: list[RefInput], t_out: np.ndarray, x0=None):
    """Outputs at ``t_out`` (right limits) and at every jump time (left limits)."""
    n, m = B.shape
    p = C.shape[0]
    D1 = np.zeros((p, m)) if D1 is None else D1
    inputs = [_snap(inp, t_out) for inp in inputs]
    modes = [(j, mode) for j, inp in enumerate(inputs) for mode in inp.modes]
    k = sum(mode[1].shape[0] for _, mode in modes)
    N = n + 2 * m + k
    F = np.zeros((N, N))
    F[:n, :n] = A
    F[:n, n:n + m] = B
    F[n:n + m, n + m:n + 2 * m] = np.eye(m)
    Cz = np.zeros((p, N))
    Cz[:, :n] = C
    Cz[:, n:n + m] = D
    Cz[:, n + m:n + 2 * m] = D1
    rows = []
    r = n + 2 * m
    for j, (start, S, c, w0) in modes:
        sl = slice(r, r + S.shape[0])
        F[sl, sl] = S
        F[:n, sl] = np.outer(B[:, j], c)
        Cz[:, sl] = np.outer(D[:, j], c) + np.outer(D1[:, j], c @ S)
        rows.append((start, sl, w0))
        r += S.shape[0]
    T = float(t_out[-1])
    every = sorted({0.0, *[b for inp in inputs for b in inp.times() if b > 0]})
    bounds = [b for b in every if b <= T]
    z = np.zeros(N)
    if x0 is not None:
        z[:n] = x0

    def restart(z: np.ndarray, b: float, nxt: float) -> np.ndarray:
        z = z.copy()
        for j, inp in enumerate(inputs):
            z[n + j] = inp.pl(b, "right")
            z[n + m + j] = (inp.pl(nxt, "left") - inp.pl(b, "right")) / (nxt - b)
        for start, sl, w0 in rows:
            if start == b:
                z[sl] += w0
        return z

    y = np.zeros((t_out.size, p))
    left = {}
    later = [b for b in every if b > T]
    ends = [*bounds[1:], later[0] if later else T + 1.0]
    for b, nxt in zip(bounds, ends, strict=True):
        z_left = None if b == 0.0 else z.copy()
        z = restart(z, b, nxt)
        if z_left is not None:
            left[b] = Cz @ z_left
        inside = (t_out >= b) & (t_out < nxt)
        for i in np.flatnonzero(inside):
            y[i] = Cz @ (sla.expm(F * (t_out[i] - b)) @ z)
        if nxt <= T:
            z = sla.expm(F * (nxt - b)) @ z
    return y, left


# ---------------------------------------------------------------------------
# random waveforms (netlist text + reference description)
# ---------------------------------------------------------------------------

vals = st.floats(-3, 3, allow_nan=False).map(lambda v: round(v, 3))
pos = st.floats(0.2, 3.0).map(lambda v: round(v, 3))


@st.composite
def step_wave(draw):
    v = draw(vals)
    return f"{v}", RefInput([(0.0, v)])


@st.composite
def pwl_wave(draw):
    k = draw(st.integers(2, 6))
    gaps = [draw(st.sampled_from([0.0, 0.0, 0.13, 0.5, 0.77, 1.1])) for _ in range(k - 1)]
    t0 = draw(st.sampled_from([0.0, 0.3, 0.61]))
    times = [t0]
    for g in gaps:
        times.append(round(times[-1] + g, 6))
    values = [draw(vals) for _ in range(k)]
    text = "PWL(" + " ".join(f"{t} {v}" for t, v in zip(times, values, strict=True)) + ")"
    return text, RefInput(list(zip(times, values, strict=True)))


@st.composite
def pulse_wave(draw):
    v1, v2 = draw(vals), draw(vals)
    td = draw(st.sampled_from([0.0, 0.25, 0.4]))
    tr = draw(st.sampled_from([0.0, 0.0, 0.1, 0.35]))
    tf = draw(st.sampled_from([0.0, 0.0, 0.2]))
    pw = draw(st.sampled_from([0.0, 0.3, 0.6]))
    per = round(tr + pw + tf + draw(st.sampled_from([0.2, 0.5, 0.9])), 6)
    pts = [(0.0, v1)]
    for k in range(math.ceil(5.0 / per) + 1):  # past every T used here
        s = td + k * per
        pts += [(s, v1), (s + tr, v2), (s + tr + pw, v2), (s + tr + pw + tf, v1)]
    text = f"PULSE({v1} {v2} {td} {tr} {tf} {pw} {per})"
    return text, RefInput(pts)


@st.composite
def sin_wave(draw):
    vo, va = draw(vals), draw(vals)
    f = draw(st.sampled_from([0.3, 0.5, 1.3]))
    td = draw(st.sampled_from([0.0, 0.45]))
    theta = draw(st.sampled_from([0.0, 0.4]))
    ph = draw(st.sampled_from([0.0, 30.0, 90.0]))
    phi = math.radians(ph)
    om = 2 * math.pi * f
    S = np.array([[-theta, om], [-om, -theta]])
    w0 = va * np.array([math.sin(phi), math.cos(phi)])
    ref = RefInput([(td, vo + va * math.sin(phi)), (td, vo)],
                   [(td, S, np.array([1.0, 0.0]), w0)])
    return f"SIN({vo} {va} {f} {td} {theta} {ph})", ref


@st.composite
def exp_wave(draw):
    v1, v2 = draw(vals), draw(vals)
    td1 = draw(st.sampled_from([0.0, 0.2]))
    tau1, tau2 = draw(pos), draw(pos)
    td2 = round(td1 + draw(st.sampled_from([0.3, 0.8])), 6)
    one = np.array([1.0])
    ref = RefInput([(td1, v1), (td1, v2), (td2, v2), (td2, v1)],
                   [(td1, np.array([[-1 / tau1]]), one, np.array([v1 - v2])),
                    (td2, np.array([[-1 / tau2]]), one, np.array([v2 - v1]))])
    return f"EXP({v1} {v2} {td1} {tau1} {td2} {tau2})", ref


waves = st.one_of(step_wave(), pwl_wave(), pulse_wave(), sin_wave(), exp_wave())


def test_reference_inputs_match_their_spice_definitions():
    """The reference's own description of each waveform, checked against the formulas."""
    for t in (0.1, 0.7, 1.9):
        # SIN(1 2 1 0.45 0.4 30) from ngspice's definition
        phi = math.radians(30)
        want = 1 + 2 * (math.sin(phi) if t < 0.45 else
                        math.exp(-0.4 * (t - 0.45)) * math.sin(2 * math.pi * (t - 0.45) + phi))
        om = 2 * math.pi
        ref = RefInput([(0.45, 1 + 2 * math.sin(phi)), (0.45, 1.0)],
                       [(0.45, np.array([[-0.4, om], [-om, -0.4]]), np.array([1.0, 0.0]),
                         2 * np.array([math.sin(phi), math.cos(phi)]))])
        assert math.isclose(ref.total(t), want, rel_tol=1e-12)
        # EXP(1 -2 0.2 0.5 1.0 0.3)
        e1 = 1 - math.exp(-(t - 0.2) / 0.5) if t >= 0.2 else 0.0
        e2 = 1 - math.exp(-(t - 1.0) / 0.3) if t >= 1.0 else 0.0
        want = 1 + (-3) * e1 + 3 * e2
        one = np.array([1.0])
        ref = RefInput([(0.2, 1.0), (0.2, -2.0), (1.0, -2.0), (1.0, 1.0)],
                       [(0.2, np.array([[-2.0]]), one, np.array([3.0])),
                        (1.0, np.array([[-1 / 0.3]]), one, np.array([-3.0]))])
        assert math.isclose(ref.total(t), want, rel_tol=1e-12, abs_tol=1e-12)


# ---------------------------------------------------------------------------
# random networks of every element kind
# ---------------------------------------------------------------------------

MECH = {"store_a": "M", "store_t": "K", "diss": "D", "src_t": "F", "src_a": "V", "src_x": "S",
        "src_acc": "A"}
ELEC = {"store_a": "C", "store_t": "L", "diss": "R", "src_t": "I", "src_a": "V"}


@st.composite
def networks(draw):
    electrical = draw(st.booleans())
    letters = ELEC if electrical else MECH
    n_nodes = draw(st.integers(1, 4))
    nodes = [f"n{i}" for i in range(1, n_nodes + 1)]
    lines = [".domain electrical"] if electrical else []
    count = {}

    def add(role, a, b, value):
        letter = letters[role]
        count[letter] = count.get(letter, 0) + 1
        lines.append(f"{letter}{count[letter]} {a} {b} {value}")
        return f"{letter}{count[letter]}"

    passive = []
    for i, node in enumerate(nodes):
        other = draw(st.sampled_from(["0", *nodes[:i]]))
        role = draw(st.sampled_from(["store_t", "diss", "store_t+diss"]))
        for r in role.split("+"):
            passive.append(add(r, node, other, draw(pos)))
        if draw(st.booleans()):
            add("store_a", node, "0", draw(pos))
    for _ in range(draw(st.integers(0, 2))):
        a, b = draw(st.sampled_from(nodes)), draw(st.sampled_from(["0", *nodes]))
        if a != b:
            passive.append(add(draw(st.sampled_from(["store_t", "diss"])), a, b, draw(pos)))
    refs = []
    roles = ["src_t", "src_a"] + ([] if electrical else ["src_x", "src_acc"])
    for _ in range(draw(st.integers(1, 2))):
        text, ref = draw(waves)
        role = draw(st.sampled_from(roles))
        add(role, draw(st.sampled_from(nodes)), "0", text)
        refs.append(ref)
    outs = [f"v({nd})" for nd in nodes] + [f"x({nd})" for nd in nodes if not electrical]
    outs += [f"{'i' if electrical else 'f'}({e})" for e in passive]
    chosen = draw(st.lists(st.sampled_from(outs), min_size=1, max_size=3, unique=True))
    return "\n".join(lines), refs, chosen


@st.composite
def output_grids(draw, jump_times):
    T = draw(st.sampled_from([1.713, 2.917, 4.331]))  # off the breakpoints
    k = draw(st.integers(3, 25))
    raw = sorted({round(draw(st.floats(0.0, T)), 9) for _ in range(k)} | {T})
    hits = [t for t in jump_times if 0 < t <= T]
    if hits and draw(st.booleans()):
        raw = sorted(set(raw) | set(hits[:3]))
    return np.array(raw)


def _system(text, outputs):
    net = parse_netlist(text)
    try:
        ss = numeric_state_space(net, outputs=outputs)
    except (TopologyError, AnalysisError):
        assume(False)
    assume(len(ss.D_derivatives) <= 1)
    return net, ss


def _scale(y):
    return max(1.0, float(np.max(np.abs(y), initial=0.0)))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                    HealthCheck.filter_too_much])
@given(data=st.data())
@pytest.mark.slow
def test_simulation_matches_expm_reference(data):
    text, refs, outputs = data.draw(networks())
    net, ss = _system(text, outputs)
    jumps = sorted({t for r in refs for t in r.times()})
    grid = data.draw(output_grids(jumps))
    D1 = ss.D_derivatives[0] if ss.D_derivatives else None
    # inputs in the order of ss.inputs (the sources in netlist order)
    want, left = reference(ss.A, ss.B, ss.C, ss.D, D1, refs, grid)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedImpulseWarning)
        r = simulate(net, outputs=outputs, t=grid)
    scale = _scale(want)
    assert np.allclose(r.y, want, rtol=0, atol=RTOL * scale), (text, outputs, grid)
    # left limits at every jump the run reports
    for time, yl in zip(r.jumps, r.y_left, strict=True):
        if time in left:
            assert np.allclose(yl, left[time], rtol=0, atol=RTOL * scale), (text, time)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                    HealthCheck.filter_too_much])
@given(data=st.data())
def test_uniform_grid_run_matches_reference(data):
    """The t_end/dt path (grid k dt plus breakpoints) is exact too."""
    text, refs, outputs = data.draw(networks())
    net, ss = _system(text, outputs)
    dt = data.draw(st.sampled_from([0.1, 0.37, 0.5]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedImpulseWarning)
        r = simulate(net, outputs=outputs, t_end=3.071, dt=dt)
    D1 = ss.D_derivatives[0] if ss.D_derivatives else None
    want, _ = reference(ss.A, ss.B, ss.C, ss.D, D1, refs, r.t)
    assert np.allclose(r.y, want, rtol=0, atol=RTOL * _scale(want)), (text, outputs)


# ---------------------------------------------------------------------------
# the examples, by hand
# ---------------------------------------------------------------------------

RC = ".domain electrical\nV1 1 0 PWL(0 0 1 0 1 1 5 1)\nR1 1 2 1\nC1 2 0 1"


def test_rc_jump_is_exact_at_coarse_dt():
    """Issue 9: PWL(0 0 1 0 1 1 5 1) at dt 0.1 printed 0.0484 at t = 1 (answer 0)."""
    r = simulate(parse_netlist(RC), outputs=["v(2)"], t_end=5.0, dt=0.1)
    t = r.t
    want = np.where(t < 1, 0.0, 1 - np.exp(-(t - 1)))
    assert np.allclose(r["v(2)"], want, rtol=0, atol=1e-13)
    assert r["v(2)"][np.argmin(abs(t - 1))] == 0.0
    assert r.jumps.tolist() == [1.0]


def test_rc_jump_left_and_right_limits_of_the_current():
    r = simulate(parse_netlist(RC), outputs=["i(R1)"], t=[0.5, 1.0, 2.0])
    # i = (V - v_C)/R: 0 before the jump, 1 just after, e^{-1} one second later
    assert np.allclose(r["i(R1)"], [0.0, 1.0, math.exp(-1)], rtol=1e-12, atol=1e-15)
    assert r.jumps.tolist() == [1.0]
    assert abs(r.y_left[0, 0]) < 1e-15


def test_zero_rise_pulse_edges_are_exact():
    net = parse_netlist(".domain electrical\nV1 1 0 PULSE(0 1 0.5 0 0 1 3)\nR1 1 2 1\nC1 2 0 1")
    t = np.array([0.5, 0.75, 1.5, 1.6, 2.9])
    r = simulate(net, outputs=["v(2)"], t=t)
    v15 = 1 - math.exp(-1.0)
    want = [0.0, 1 - math.exp(-0.25), v15, v15 * math.exp(-0.1), v15 * math.exp(-1.4)]
    assert np.allclose(r["v(2)"], want, rtol=1e-12, atol=1e-15)


def test_sine_is_exact_at_modelica_interval():
    """SIN is generated, not interpolated: no (w dt)^2/12 error at dt = 2 ms."""
    net = parse_netlist("M1 a 1\nK1 a 0 4\nF1 a 0 SIN(0 1 1)")
    r = simulate(net, outputs=["x(a)"], t_end=1.0, dt=0.002)
    w, wn = 2 * math.pi, 2.0
    want = (np.sin(w * r.t) - (w / wn) * np.sin(wn * r.t)) / (wn**2 - w**2)
    assert np.allclose(r["x(a)"], want, rtol=0, atol=1e-12 * np.max(np.abs(want)))


def test_sffm_matches_its_definition_through_a_pure_gain():
    """A force into a dashpot: v = F / c, so v(t) is the SFFM waveform itself."""
    net = parse_netlist("D1 a 0 2\nF1 a 0 SFFM(0.5 2 3 4 0.7)")
    t = np.linspace(0, 2, 41)
    r = simulate(net, outputs=["v(a)"], t=t)
    want = (0.5 + 2 * np.sin(2 * math.pi * 3 * t + 4 * np.sin(2 * math.pi * 0.7 * t))) / 2
    assert np.allclose(r["v(a)"], want, rtol=0, atol=1e-13)


def test_sffm_through_dynamics_matches_reference_expansion():
    """SFFM into a mass-spring-damper against an independent integrator (dense RK45)."""
    from scipy.integrate import solve_ivp

    net = parse_netlist("M1 a 1\nK1 a 0 9\nD1 a 0 0.6\nF1 a 0 SFFM(0 1 1.2 2.5 0.4)")
    t = np.linspace(0, 4, 21)
    r = simulate(net, outputs=["x(a)"], t=t)

    def rhs(tt, z):
        f = math.sin(2 * math.pi * 1.2 * tt + 2.5 * math.sin(2 * math.pi * 0.4 * tt))
        return [z[1], f - 9 * z[0] - 0.6 * z[1]]

    sol = solve_ivp(rhs, (0, 4), [0, 0], t_eval=t, rtol=1e-12, atol=1e-14, method="DOP853")
    assert np.allclose(r["x(a)"], sol.y[0], rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------
# zero-state networks and minimality
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("text, out, value", [
    ("F1 a 0 1\nD1 a 0 2", "v(a)", 0.5),
    (".domain electrical\nV1 1 0 1\nR1 1 0 2", "i(R1)", 0.5),
])
def test_zero_state_networks_simulate(text, out, value):
    net = parse_netlist(text)
    assert numeric_state_space(net).A.shape == (0, 0)
    r = simulate(net, outputs=[out], t_end=1.0, dt=0.25)
    assert np.allclose(r[out], value, rtol=1e-15)
    p = periodic_response(net, outputs=[out], period=1.0, dt=0.25)
    assert np.allclose(p[out], value, rtol=1e-15)


def test_zero_state_network_with_a_pulse_jumps_exactly():
    net = parse_netlist("F1 a 0 PULSE(0 4 0.3 0 0 0.2 1)\nD1 a 0 2")
    r = simulate(net, outputs=["v(a)", "x(a)"], t=[0.25, 0.3, 0.4, 0.5, 0.9])
    assert np.allclose(r["v(a)"], [0, 2, 2, 0, 0], atol=1e-15)
    assert np.allclose(r["x(a)"], [0, 0, 0.2, 0.4, 0.4], atol=1e-14)
    assert r.jumps.tolist() == [0.3, 0.5]


def test_zero_state_network_in_the_fit_model():
    from ve_circuits.wells.fit import PeriodicModel

    net = parse_netlist(".param c=2\nF1 top 0 1\nD1 top 0 c")
    model = PeriodicModel(net, ["c"], output="v(top)")
    t = np.linspace(0, 1, 11)
    load = np.sin(2 * math.pi * t)
    assert np.allclose(model.response({"c": 4.0}, t, load), load / 4, atol=1e-15)


SLS = ".param k1=1 k2=2 c=0.5\nS1 a 0 SIN(0 1 0.5)\nK1 a 0 k1\nK2 a b k2\nD1 b 0 c"


def test_displacement_driven_standard_linear_solid_is_minimal():
    """K1 across the displacement source is fixed by it: no state, no pole at 0."""
    net = parse_netlist(SLS)
    ss = numeric_state_space(net, outputs=["f(S1)"])
    assert ss.states == ("f(K2)~",)
    assert not np.any(np.all(ss.A == 0, axis=1))
    # periodic steady state: f = k1 X + k2 X * (i w tau)/(1 + i w tau), tau = c/k2
    p = periodic_response(net, outputs=["f(S1)"], dt=0.01)
    w, tau = math.pi, 0.5 / 2
    G = 1 + 2 * (1j * w * tau) / (1 + 1j * w * tau)
    want = np.imag(G * np.exp(1j * w * p.t))
    assert np.allclose(p["f(S1)"], want, rtol=0, atol=1e-12)  # force the source applies


def _driven_everywhere(net) -> bool:
    """Every node reaches a source's node without passing through the frame."""
    import networkx as nx

    g = nx.Graph()
    g.add_nodes_from(n for n in net.nodes if n != "0")
    for e in net.elements:
        a, b = e.nodes[0], e.nodes[1]
        if a != "0" and b != "0":
            g.add_edge(a, b)
    driven = {n for e in net.sources for n in e.nodes[:2] if n != "0"}
    return all(any(d in comp for d in driven) for comp in nx.connected_components(g))


def _free_ends(net) -> bool:
    """A part with no mass and no source that hangs from one node: a free end (a node
    whose elements all lead to one other node) or a massless loop attached at a single
    node (K2-D1-K5 from n1 back to n1).  It carries no force from the rest of the
    network, so a force circulating in it (a loop's relaxation) is a state no source
    drives, kept for initial conditions."""
    import networkx as nx

    g = nx.MultiGraph()
    for e in net.elements:
        g.add_edge(e.nodes[0], e.nodes[1], element=e)
    for node in list(g.nodes):
        rest = g.copy()
        rest.remove_node(node)
        for part in nx.connected_components(rest):
            if "0" in part and node != "0":
                continue
            touching = [d["element"] for a, b, d in g.edges(data=True)
                        if a in part or b in part]
            if not any(e.kind.is_source or e.role.name == "A_STORE" for e in touching):
                return True
    return False


def _generic_values(text: str) -> str:
    """The netlist with every mass, spring and dashpot (C, L, R) value replaced by a
    pseudo-random one in [0.5, 2] (seeded by the text, so a failure replays)."""
    import zlib

    rng = np.random.default_rng(zlib.crc32(text.encode()))
    lines = []
    for line in text.splitlines():
        words = line.split()
        if words and words[0][0] in "MKDCLR":
            words[-1] = f"{rng.uniform(0.5, 2.0):.9f}"
        lines.append(" ".join(words))
    return "\n".join(lines)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                    HealthCheck.filter_too_much])
@given(data=st.data())
def test_random_networks_are_minimal_by_rank(data):
    """By rank at random numeric values: controllable from the sources (when every part
    of the network is driven: an undriven part, or a Kelvin element hanging from a free
    end, keeps its states for initial conditions) and observable from the physical
    variables (node velocities, element forces).  The drawn values of the passive
    elements are replaced by generic ones (a coincidence such as two equal time
    constants is a loss of rank that no assembly should remove)."""
    text, _, _ = data.draw(networks())
    text = _generic_values(text)
    net = parse_netlist(text)
    through = "i" if "electrical" in text else "f"
    outs = [f"v({n})" for n in net.nodes if n != "0"]
    outs += [f"{through}({e.name})" for e in net.elements if not e.kind.is_source]
    try:
        ss = numeric_state_space(net, outputs=outs)
    except (TopologyError, AnalysisError):
        assume(False)
    n = ss.A.shape[0]
    assume(n > 0)
    obsv = np.vstack([ss.C @ np.linalg.matrix_power(ss.A, i) for i in range(n)])
    sv_o = np.linalg.svd(obsv, compute_uv=False)
    assert sv_o[-1] > 1e-9 * sv_o[0], ("unobservable", text, ss.states)
    if _driven_everywhere(net) and not dangling_nodes(net) and not _free_ends(net):
        ctrb = np.hstack([np.linalg.matrix_power(ss.A, i) @ ss.B for i in range(n)])
        sv_c = np.linalg.svd(ctrb, compute_uv=False)
        assert sv_c[-1] > 1e-9 * sv_c[0], ("uncontrollable", text, ss.states)


def test_parallel_and_triangle_springs_keep_one_state_per_independent_stretch():
    """Springs closing a cycle (two in parallel, a triangle between masses) are not states."""
    net = parse_netlist("M1 a 1\nK1 a 0 1\nK2 a 0 3\nF1 a 0 1")
    ss = numeric_state_space(net, outputs=["f(K2)"])
    assert ss.states == ("v(a)", "f(K1)")
    r = simulate(net, outputs=["f(K2)"], t=[0.5, 1.0])
    assert np.allclose(r["f(K2)"], 3 * (1 - np.cos(2 * np.array([0.5, 1.0]))) / 4, rtol=1e-12)
    tri = parse_netlist("M1 a 1\nM2 b 1\nM3 c 1\nK1 a b 1\nK2 b c 1\nK3 a c 1\n"
                        "K4 c 0 1\nF1 a 0 1")
    assert len(numeric_state_space(tri).states) == 6  # 3 velocities + 3 stretches


def test_series_capacitors_are_minimal():
    net = parse_netlist(".domain electrical\nV1 1 0 1\nR1 1 a 1\nC1 a b 1\nC2 b 0 2")
    assert len(numeric_state_space(net, outputs=["v(b)"]).states) == 1


# ---------------------------------------------------------------------------
# Modelica Standard Library examples against their closed forms
# ---------------------------------------------------------------------------

MSL = __import__("pathlib").Path(__file__).resolve().parents[2] / "netlists" / "msl"


def _oscillator_closed_form(t: np.ndarray, *, d: float) -> np.ndarray:
    """x'' + d x' + c x = sin(w t) from rest (m = 1, c = 1e4, w = 2 pi 15.9155), in mpmath
    (the undamped case is 1.3e-4 rad/s off resonance: floats would cancel)."""
    import mpmath as mp

    mp.mp.dps = 40
    c, w = mp.mpf(10000), 2 * mp.pi * mp.mpf("15.9155")
    G = 1 / (c - w**2 + 1j * d * w)  # particular solution Im(G e^{i w t})
    r1 = (-d + mp.sqrt(mp.mpf(d) ** 2 - 4 * c + 0j)) / 2
    r2 = (-d - mp.sqrt(mp.mpf(d) ** 2 - 4 * c + 0j)) / 2
    # homogeneous a e^{r1 t} + b e^{r2 t} with x(0) = -Im(G), x'(0) = -Im(i w G)
    x0, v0 = -mp.im(G), -mp.im(1j * w * G)
    b = (v0 - r1 * x0) / (r2 - r1)
    a = x0 - b
    return np.array([float(mp.im(G * mp.exp(1j * w * tt)) + mp.re(a * mp.exp(r1 * tt)
                                                                  + b * mp.exp(r2 * tt)))
                     for tt in map(mp.mpf, t.tolist())])


def _msl_row(example: str) -> tuple[float, float]:
    """docs/simulation.md's MSL table: the row's peak and its max deviation / max value."""
    import re
    from pathlib import Path

    root = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
    doc = (root / "docs" / "simulation.md").read_text(encoding="utf-8")
    row = re.search(rf"^\| {re.escape(example)} \| `[^`]+` \(peak ([\d.e-]+) \w+\) \| "
                    r"([\d.e-]+) \|$", doc, flags=re.M)
    assert row, f"docs/simulation.md: the MSL table's row {example!r} changed"
    return float(row.group(1)), float(row.group(2))


def _as_said(value: float, text_value: float) -> bool:
    """``value`` written to the significant digits of ``text_value`` (as the table does)."""
    digits = len(f"{text_value:.12g}".replace(".", "").replace("-", "").split("e")[0].strip("0"))
    return float(f"{value:.{max(digits, 1)}g}") == text_value


def test_msl_oscillator_matches_closed_form_at_modelica_interval():
    from ve_circuits.netlist.parser import read_netlist

    net = read_netlist(MSL / "oscillator.net")
    r = simulate(net, outputs=["x(mass1)", "x(mass2)"], t_end=1.0, dt=0.001)  # Interval
    assert r.t.size == 1001
    for out, d, row in (("x(mass1)", 0.0, "Oscillator, undamped"),
                        ("x(mass2)", 10.0, "Oscillator, damped")):
        want = _oscillator_closed_form(r.t, d=d)
        err = np.max(np.abs(r[out] - want)) / np.max(np.abs(want))
        assert err < 1e-9, (out, err)
        peak, deviation = _msl_row(row)  # the doc's table: the peak, and a rounding-level error
        assert _as_said(np.max(np.abs(want)), peak), (row, np.max(np.abs(want)))
        assert err < 100 * deviation < 1e-9, (row, err)


def _cauer_closed_form(t: np.ndarray) -> np.ndarray:
    """Nodal analysis by hand (sympy), step at t = 1 through H(s), residues in mpmath."""
    import mpmath as mp
    import sympy as sp

    s = sp.Symbol("s")
    l1, l2 = sp.Rational("1.304"), sp.Rational("0.8586")
    c1, c3, c5 = sp.Rational("1.072"), sp.Rational("1.682"), sp.Rational("0.7262")
    c2 = 1 / (sp.Rational("1.704992") ** 2 * l1)
    c4 = 1 / (sp.Rational("1.179945") ** 2 * l2)
    v2, v3, v4 = sp.symbols("v2 v3 v4")
    y1, y2 = s * c2 + 1 / (s * l1), s * c4 + 1 / (s * l2)
    eqs = [(v2 - 1) / 1 + s * c1 * v2 + (v2 - v3) * y1,
           (v3 - v2) * y1 + s * c3 * v3 + (v3 - v4) * y2,
           (v4 - v3) * y2 + s * c5 * v4 + v4 / 1]
    H = sp.cancel(sp.solve(eqs, [v2, v3, v4])[v4])
    num, den = sp.fraction(H)
    num_c = [mp.mpf(sp.Rational(x).p) / sp.Rational(x).q for x in sp.Poly(num, s).all_coeffs()]
    den_c = [mp.mpf(sp.Rational(x).p) / sp.Rational(x).q for x in sp.Poly(den, s).all_coeffs()]
    mp.mp.dps = 40
    poles = mp.polyroots(den_c, maxsteps=200, extraprec=200)
    dden = [c * (len(den_c) - 1 - i) for i, c in enumerate(den_c[:-1])]
    H0 = mp.polyval(num_c, 0) / mp.polyval(den_c, 0)
    out = []
    for tt in t.tolist():
        tau = mp.mpf(tt) - 1
        if tau < 0:
            out.append(0.0)
            continue
        y = H0 + sum(mp.polyval(num_c, p) / (p * mp.polyval(dden, p)) * mp.exp(p * tau)
                     for p in poles)
        out.append(float(mp.re(y)))
    return np.array(out)


def test_msl_cauer_low_pass_matches_closed_form_at_modelica_interval():
    from ve_circuits.netlist.parser import read_netlist

    net = read_netlist(MSL / "cauer_low_pass.net")
    r = simulate(net, outputs=["v(4)"], t_end=60.0, dt=60.0 / 500)  # default Interval
    want = _cauer_closed_form(r.t)
    err = np.max(np.abs(r["v(4)"] - want)) / np.max(np.abs(want))
    assert err < 1e-9, err
    peak, deviation = _msl_row("CauerLowPassAnalog")
    assert _as_said(np.max(np.abs(want)), peak) and err < 100 * deviation < 1e-9, (peak, err)
    assert r.jumps.tolist() == [1.0]


# ---------------------------------------------------------------------------
# initial conditions, zero damping, the impulse warning, new sources (item 8)
# ---------------------------------------------------------------------------


def test_ic_displacement_and_velocity_forms():
    """m x'' + k x = 0 from x(0) = X, v(0) = V: x = X cos(w t) + (V/w) sin(w t)."""
    net = parse_netlist(".param m=1 k=4 X=0.5\nM1 top m\nK1 top 0 k\nF1 top 0 0\n"
                        ".ic x(top)={X} v(top)=2")
    t = np.array([0.0, 0.3, 1.1])
    r = simulate(net, outputs=["x(top)", "f(K1)"], t=t)
    want = 0.5 * np.cos(2 * t) + np.sin(2 * t)
    assert np.allclose(r["x(top)"], want, rtol=1e-12)
    assert np.allclose(r["f(K1)"], 4 * want, rtol=1e-12)
    # the API's initial= wins over .ic, in every form
    for start in ({"x(top)": 1.0, "v(top)": 0.0}, {"f(K1)": 4.0}, {"x(K1)": 1.0}):
        r = simulate(net, outputs=["x(top)"], t=t, initial=start)
        moving = "v(top)" not in start  # the .ic v(top) = 2 stays unless replaced
        assert np.allclose(r["x(top)"], np.cos(2 * t) + (np.sin(2 * t) if moving else 0.0),
                           rtol=1e-12), start


def test_ic_displacement_of_a_node_between_springs_stretches_both():
    """Two springs in series with a mass at the joint: x(b) = 0.2 stretches K1 by 0.2 and
    K2 by -0.2 (node c at 0); the motion is then 0.2 cos(w t), w^2 = (k1 + k2)/m."""
    net = parse_netlist("K1 b 0 3\nK2 b c 5\nM1 b 2\nM2 c 1\nK3 c 0 1\nF1 b 0 0\n"
                        ".ic x(b)=0.2")
    ss = numeric_state_space(net, outputs=["x(b)"])
    x0 = np.zeros(len(ss.states))
    x0[ss.states.index("f(K1)")] = 3 * 0.2
    x0[ss.states.index("f(K2)")] = 5 * 0.2
    t = np.linspace(0, 2, 9)
    want = np.array([(ss.C @ sla.expm(ss.A * tt) @ x0)[0] for tt in t])
    r = simulate(net, outputs=["x(b)"], t=t)
    assert np.allclose(r["x(b)"], want, rtol=0, atol=1e-12)
    assert r["x(b)"][0] == pytest.approx(0.2)


def test_ic_displacement_of_a_mass_on_springs_in_series_positions_the_joint():
    """A mass hung from the frame by two springs in series, the joint b massless: from
    x(a) = X at rest the joint sits where its springs balance, x(b) = k1 X / (k1 + k2),
    and the mass swings as X cos(w t), w^2 = k1 k2 / ((k1 + k2) m).  (The joint used to
    be taken at 0, which stretched neither spring: no motion at all.)"""
    k1, k2, m, X = 3.0, 5.0, 2.0, 0.1
    net = parse_netlist(f"M1 a {m}\nK1 a b {k1}\nK2 b 0 {k2}\nF1 a 0 0\n.ic x(a)={X}")
    t = np.linspace(0.0, 3.0, 7)
    w = math.sqrt(k1 * k2 / ((k1 + k2) * m))
    r = simulate(net, outputs=["x(a)", "x(b)", "f(K2)"], t=t)
    assert np.allclose(r["x(a)"], X * np.cos(w * t), rtol=0, atol=1e-13)
    assert np.allclose(r["x(b)"], k1 / (k1 + k2) * X * np.cos(w * t), rtol=0, atol=1e-13)
    assert r["f(K2)"][0] == pytest.approx(k1 * k2 / (k1 + k2) * X, rel=1e-12)


def test_ic_errors_name_the_problem():
    net = parse_netlist("D1 a 0 1\nK1 a b 1\nM1 b 1\nF1 b 0 1")
    with pytest.raises(AnalysisError, match="node a has no mass"):
        simulate(net, outputs=["x(b)"], t=[0.0, 1.0], initial={"v(a)": 1.0})
    with pytest.raises(AnalysisError, match="no such state"):
        simulate(net, outputs=["x(b)"], t=[0.0, 1.0], initial={"f(K9)": 1.0})
    from ve_circuits.errors import NetlistError

    with pytest.raises(NetlistError, match=r":2:.*malformed \.ic"):
        parse_netlist("K1 a 0 1\n.ic x(a) 3\nF1 a 0 1")


def test_zero_damping_is_a_parameter_value_where_well_posed():
    kelvin = ".param m=1 k=4 c0=0.2 k0=4\nM1 top m\nK1 top mid k\nK0 mid 0 k0\nD0 mid 0 c0\n" \
             "F1 top 0 10"
    net = parse_netlist(kelvin)
    r = simulate(net, outputs=["x(top)", "f(D0)"], t=[0.0, 0.5, 1.0], values={"c0": 0})
    # k and k0 in series: 2 N/m; x = 5 (1 - cos(sqrt(2) t)); no force in the dashpot
    t = np.array([0.0, 0.5, 1.0])
    assert np.allclose(r["x(top)"], 5 * (1 - np.cos(math.sqrt(2) * t)), rtol=1e-12)
    assert np.all(r["f(D0)"] == 0)
    # a force into a dashpot of zero damping has nothing to push: a clear error
    bad = parse_netlist(".param c=1\nK1 b 0 1\nD1 a b c\nF1 a 0 1")
    with pytest.raises(TopologyError, match="zero damping in D1"):
        simulate(bad, outputs=["v(b)"], t=[0.0, 1.0], values={"c": 0})


def test_displacement_step_into_a_dashpot_warns_about_the_dropped_impulse():
    net = parse_netlist("S1 a 0 PWL(0 0 1 0 1 0.5)\nD1 a 0 2\nK1 a 0 1")
    with pytest.warns(DroppedImpulseWarning, match=r"S1 jumps by 0.5 at t = 1 .*impulse 1 "):
        r = simulate(net, outputs=["f(S1)"], t=[0.5, 1.0, 2.0])
    assert np.allclose(r["f(S1)"], [0.0, 0.5, 0.5])  # k X after the step; the impulse is off
    with warnings.catch_warnings():
        warnings.simplefilter("error", DroppedImpulseWarning)
        simulate(net, outputs=["x(a)"], t=[0.5, 1.0, 2.0])  # no derivative: no warning


def test_exp_source_through_a_pure_gain_matches_spice_definition():
    net = parse_netlist("D1 a 0 0.5\nF1 a 0 EXP(1 -2 0.2 0.5 1.0 0.3)")
    t = np.array([0.0, 0.2, 0.7, 1.0, 1.4, 3.0])
    r = simulate(net, outputs=["v(a)"], t=t)
    e1 = np.where(t >= 0.2, 1 - np.exp(-(t - 0.2) / 0.5), 0.0)
    e2 = np.where(t >= 1.0, 1 - np.exp(-(t - 1.0) / 0.3), 0.0)
    assert np.allclose(r["v(a)"], (1 - 3 * e1 + 3 * e2) / 0.5, rtol=1e-13, atol=1e-15)


def test_cli_ic_param_zero_damping_and_zero_state(tmp_path, capsys, monkeypatch, cli):
    from ve_circuits.cli.app import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "osc.net").write_text(".param m=1 k=4 c=0.5\nM1 top m\nK1 top 0 k\n"
                                      "D1 top 0 c\nF1 top 0 0\n.ic x(top)=0.5\n")
    # as a user runs it, once: a subprocess
    p = cli("simulate", "osc.net", "--to", "x(top)", "--t-end", "1", "--dt", "0.5",
             "--param", "c=0", "--ic", "v(top)=2", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    rows = [list(map(float, line.split(","))) for line in p.stdout.splitlines()[1:]]
    t = np.array([r[0] for r in rows])
    assert np.allclose([r[1] for r in rows], 0.5 * np.cos(2 * t) + np.sin(2 * t), rtol=1e-9)
    capsys.readouterr()
    assert main(["simulate", "osc.net", "--to", "x(top)", "--t-end", "1",
                 "--ic", "v(nope)=1"]) == 2
    err = capsys.readouterr().err
    assert "v(nope)" in err and "Traceback" not in err
    (tmp_path / "fd.net").write_text("F1 a 0 1\nD1 a 0 2\n")
    (tmp_path / "vr.net").write_text(".domain electrical\nV1 1 0 1\nR1 1 0 2\n")
    for name, out in (("fd.net", "v(a)"), ("vr.net", "i(R1)")):
        for extra in ((), ("--periodic",)):
            code = main(["simulate", name, "--to", out, "--t-end", "1", "--dt", "0.5", *extra])
            got = capsys.readouterr()
            assert code == 0, got.err
            assert [float(r.split(",")[1]) for r in got.out.splitlines()[1:]] == [0.5] * 3
    (tmp_path / "imp.net").write_text("S1 a 0 PWL(0 0 1 0 1 1)\nD1 a 0 2\nK1 a 0 1\n")
    assert main(["simulate", "imp.net", "--to", "f(S1)", "--t-end", "2", "--dt", "0.5"]) == 0
    assert "warning: S1 jumps by 1 at t = 1" in capsys.readouterr().err


def test_acceleration_source_imposes_the_integral_from_rest():
    """A1 with a = 2t drives node a: v = t^2, x = t^3/3; the mass on the spring behind it
    obeys x_b'' = 4 (x_a - x_b), checked against the expm of the hand-written system."""
    net = parse_netlist("A1 a 0 PWL(0 0 1 2)\nM1 b 1\nK1 a b 4")
    t = np.array([0.25, 0.5, 1.0])
    r = simulate(net, outputs=["x(a)", "v(a)", "a(a)", "x(b)"], t=t)
    assert np.allclose(r["a(a)"], 2 * t, rtol=1e-13)
    assert np.allclose(r["v(a)"], t**2, rtol=1e-13)
    assert np.allclose(r["x(a)"], t**3 / 3, rtol=1e-13)
    # z = [x_b, v_b, x_a, v_a, a_a, jerk]: jerk = 2 constant on [0, 1]
    F = np.zeros((6, 6))
    F[0, 1] = 1
    F[1, 0], F[1, 2] = -4, 4
    F[2, 3], F[3, 4], F[4, 5] = 1, 1, 1
    z0 = np.array([0, 0, 0, 0, 0, 2.0])
    want = [(sla.expm(F * tt) @ z0)[0] for tt in t]
    assert np.allclose(r["x(b)"], want, rtol=1e-12)
    from ve_circuits.analysis.laplace import transfer_function

    tf = transfer_function(net, "A1", "x(b)")  # (4 / (s^2 + 4)) * (1 / s^2)
    assert tf.num_coeffs == (4,) and tf.den_coeffs == (1, 0, 4, 0, 0)


def test_spring_only_network_behind_a_velocity_source_is_minimal():
    net = parse_netlist("V1 d 0 1\nK4 d a 1\nK1 a 0 1\nK5 c a 1\nK3 c 0 1")
    assert len(numeric_state_space(net, outputs=["f(V1)"]).states) == 1


@pytest.mark.parametrize("analogy", ["force-voltage", "force-current"])
def test_zero_state_network_in_the_analogues_and_ngspice(analogy):
    """F1 into a dashpot: the analogue is a source on a resistor, ngspice agrees."""
    import shutil

    from ve_circuits.analog.analogy import to_electrical
    from ve_circuits.analog.spice import cross_check

    net = parse_netlist("F1 a 0 PWL(0 0 0.5 2 1 2)\nD1 a 0 2")
    elec = to_electrical(net, analogy=analogy)
    assert numeric_state_space(elec).A.shape == (0, 0)
    if shutil.which("ngspice") is None:
        pytest.skip("ngspice not installed")
    check = cross_check(net, analogy=analogy, t_end=1.0, dt=0.05, outputs=["v(a)"])
    assert check.agrees, check.deviation
    t = check.result.t
    assert np.allclose(check.reference[:, 0], np.minimum(4 * t, 2.0) / 2, atol=1e-14)  # F/c


def test_electrical_ic_node_voltage_as_in_spice():
    """.ic v(2)=1 on an RC discharge: v = e^{-t/RC}; a node without a grounded capacitor
    state is refused with its name."""
    net = parse_netlist(".domain electrical\nV1 1 0 0\nR1 1 2 2\nC1 2 0 0.5\n.ic v(2)=1")
    t = np.array([0.0, 0.5, 1.0])
    assert np.allclose(simulate(net, outputs=["v(2)"], t=t)["v(2)"], np.exp(-t), rtol=1e-12)
    with pytest.raises(AnalysisError, match="no capacitor state from node 1"):
        simulate(net, outputs=["v(2)"], t=t, initial={"v(1)": 1.0})
    # a deck ve_circuits writes (.ic v(node)=0 for every node) reads back and runs
    from ve_circuits.analog.spice import spice_deck

    mech = parse_netlist("M1 a 1\nK1 a 0 4\nD1 a 0 1\nF1 a 0 1")
    deck = spice_deck(mech, analogy="force-current", t_end=1.0, dt=0.1, outputs=["v(a)"])
    back = parse_netlist(deck.text, domain="electrical")
    assert any(v.name.startswith("v(") for v in back.initial)
    simulate(back, t=[0.0, 0.5])


@pytest.mark.parametrize("segments", [1, 150])  # the modal engine, the classical engine
@pytest.mark.parametrize("drive", ["EXP(0 1 0 0.1 1 0.2)", "SFFM(0 1 5 2 1)",
                                   "SIN(0 3 2 0 0.5)", "PWL(0 0 0.3 2)"])
def test_a_network_at_rest_starts_at_exactly_zero(segments, drive):
    """From rest every output is 0 at t = 0, exactly -- not the 1e-18 a change of basis
    to modes and back leaves (the state at t0 is x0 by definition)."""
    lines = [f"M{i} n{i} 1\nK{i} {f'n{i - 1}' if i > 1 else '0'} n{i} 50\nD{i} n{i} 0 0.3"
             for i in range(1, segments + 1)]
    lines.append(f"F1 n{segments} 0 {drive}")
    net = parse_netlist("\n".join(lines))
    outs = [f"x(n{segments})", f"v(n{segments})", "f(K1)", "f(D1)"]
    r = simulate(net, outputs=outs, t_end=2.0, dt=0.05)
    if drive[:3] in ("SIN", "PWL"):  # the engines that change basis (others may run dense)
        assert r.engine == ("modal" if segments == 1 else "classical")
    assert np.all(r.y[0] == 0.0), r.y[0]
    assert np.all(r.x[0] == 0.0)
    assert np.any(r.y[1] != 0.0)  # and then it moves


def test_an_input_derivative_just_after_the_start_keeps_its_digits():
    """A force on a massless spring node (``v(n2) = F'/k``) sampled 1e-9 s after the
    start of its ramp: the first interval's difference quotient alone carries the
    samples' rounding over 1e-9 s (1.6e-9 relative, found by the property test above);
    the ramp's slope is -1/0.13 to rounding at both samples."""
    net = parse_netlist("K1 n1 0 1.0\nM1 n1 0 1.0\nK2 n2 0 1.0\n"
                        "F1 n2 0 PWL(0.0 1.0 0.13 0.0 0.13 0.0)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DroppedImpulseWarning)
        r = simulate(net, outputs=["v(n2)"], t=np.array([0.0, 1e-9, 1.713]))
    assert r.y[:2, 0] == pytest.approx([-1 / 0.13] * 2, rel=1e-14)
    assert r.y[2, 0] == 0.0
