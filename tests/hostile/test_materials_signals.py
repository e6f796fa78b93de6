"""The generic hostile families for the materials commands (material, equivalent,
fit-material: their numerics are issue 24's), and signals during a long computation."""

from __future__ import annotations

import resource
import signal
import subprocess
import sys
import time

import pytest

HEAD = "t [min], J [1/GPa]\n"
ROWS = "".join(f"{10 ** (i / 4 - 1):.6g}, {0.5 + 0.01 * i:.6g}\n" for i in range(20))


BAD_DATA = [
    ("empty.csv", ""),
    ("binary.csv", bytes(range(256)) * 8),
    ("nan.csv", HEAD + ROWS + "5, nan\n"),
    ("inf.csv", HEAD + "1, inf\n" + ROWS),
    ("wrong unit.csv", HEAD.replace("[1/GPa]", "[furlong]") + ROWS),
    ("huge.csv", HEAD + ROWS + "1e5, 1e301\n"),  # past materials.data's range
]


def test_fit_material_refuses_bad_data_naming_the_file(cli_batch, put, h):
    # every bad data file in one child (the start-up paid once), each named in its refusal
    names = [put(name, content).name for name, content in BAD_DATA]
    runs = cli_batch([["fit-material", name, "--model", "prony"] for name in names])
    for name, done in zip(names, runs, strict=True):
        h.refused(done, name)


@pytest.mark.parametrize("chain", ["GKELVINx", "GMAXWELL0", "GKELVIN-1"])
def test_a_malformed_library_chain_is_bad_input_not_a_verdict(chain, cli, h):
    done = cli("equivalent", h.ROOT / "netlists" / "kelvin.net", chain)
    h.refused(done, chain)


def _no_infinity_symbol(text: str) -> None:
    """No sympy infinity printed as a value (``oo``, ``-oo``, ``zoo``) nor nan; ``E(oo)``,
    the name of the limit, may stand."""
    import re

    values = text.replace("E(oo)", "E(omega->infinity)")
    assert not re.search(r"(?<![A-Za-z])(-?oo|zoo|nan)(?![A-Za-z])", values), text[-2000:]


def test_a_lone_dashpot_prints_no_zoo(cli, put):
    done = cli("material", put("dash.net", "D1 a 0 2\nF1 a 0 1\n").name, "--port", "a,0")
    assert done.status == 0, done.err
    _no_infinity_symbol(done.out)
    assert "tan delta  = unbounded" in done.out
    # a dashpot alone has no spring in series: E(s) = 2 s grows without bound (was "= oo")
    assert "glassy modulus E(oo) = unbounded" in done.out
    # E*(i w) = 2 i w by hand: E' = 0, E'' = 2 w
    assert "E'(omega)  = 0" in done.out


def test_a_lone_dashpot_on_a_tiny_specimen_has_q_equal_c_l_over_a_s(cli, put):
    # Q(s) = c (L/A) s by hand: c = 2 N s/m, L/A = 1 m / 1e-50 m^2.  sympy's nsimplify took
    # 1e-50 for 0, so L/A was zoo and Q(s) = zoo*s (an internal error at 1e-300).
    import json

    import sympy as sp

    done = cli("material", put("dash.net", "D1 a 0 2\n").name, "--port", "a,0", "--json",
               "--area", "1e-50", "--length", "1")
    assert done.status == 0, done.err
    _no_infinity_symbol(done.out)
    got = json.loads(done.out)
    s = sp.Symbol("s")
    assert sp.simplify(sp.sympify(got["Q"]) / sp.sympify(got["P"]) - 2 * 10**50 * s) == 0
    assert got["glassy"].startswith("unbounded")


@pytest.mark.parametrize(("net", "extra", "says"), [
    # L/A = 1e-600 underflows: the moduli were all 0 ("Q(s) = 0", order (0, -oo))
    ("D1 a 0 2\n", ("--area", "1e300", "--length", "1e-300"), "beyond floating point"),
    # a dashpot of zero damping is left out: nothing between the ports (was Q = 0, -oo)
    ("D1 a 0 0\n", (), "carries no force"),
])
@pytest.mark.slow
def test_a_material_beyond_floating_point_or_empty_is_refused(net, extra, says, cli, put, h):
    done = cli("material", put("m.net", net).name, "--port", "a,0", *extra)
    h.refused(done, says)
    _no_infinity_symbol(done.err + done.out)


@pytest.mark.parametrize(("sig", "status", "says"), [
    (signal.SIGTERM, 143, ""), (signal.SIGINT, 130, "interrupted")])
def test_a_signal_mid_computation_exits_cleanly(sig, status, says, tmp_path, h):
    rectifier = h.ROOT / "netlists" / "valves" / "rectifier.net"
    marker = tmp_path / "in-the-engine"
    args = [sys.executable, "-c", _MARKED_ENGINE, str(marker), "simulate", str(rectifier),
            "--t-end", "2", "--dt", "1e-6", "--to", "q(V1)",
            "--time-limit", "600"]  # 2e6 steps: ~40 s
    # (--time-limit 600: the run's own pricing must not stop it before the signal; 2e6
    # steps, not 1e7, so that its arrays fit the 1 GiB cap)
    def caps() -> None:  # the suite's 1 GiB memory cap; CPU room for the wait below
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
        resource.setrlimit(resource.RLIMIT_CPU, (30, 31))
        # a suite started in the background (`pytest ... &` in a script) ignores SIGINT, and
        # a child inherits that: Python then installs no KeyboardInterrupt handler, the run
        # finishes and exits 0.  The user at a terminal has SIGINT delivered; so does this.
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    child = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=h.ENV, cwd=tmp_path, preexec_fn=caps)
    # past start-up (slow on a shared machine), inside the valve engine: the child says when
    # it enters it (a fixed 6 s wait here was most of this test's time)
    deadline = time.monotonic() + 60
    while not marker.exists() and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert marker.exists() and child.poll() is None, "the child never reached the engine"
    time.sleep(0.2)  # into its steps
    child.send_signal(sig)
    _, err = child.communicate(timeout=60)
    assert child.returncode == status, err[-2000:]
    assert "Traceback" not in err and says in err


#: The command line with the valve engine's entry marked: a file (argv[1]) is written as
#: ``simulate_switches`` starts, then the engine runs unchanged.
_MARKED_ENGINE = """
import sys
from pathlib import Path
import ve_circuits.timedomain.netswitches as engine
marker, real = Path(sys.argv.pop(1)), engine.simulate_switches
def marked(*args, **kwargs):
    marker.touch()
    return real(*args, **kwargs)
engine.simulate_switches = marked
from ve_circuits.cli.app import main
sys.exit(main(sys.argv[1:]))
"""
