"""Fixtures shared by test files: the ladder netlist the assembly tests build, and the
command line as a subprocess."""

from __future__ import annotations

import subprocess
import sys

import pytest

from ve_circuits.cli.app import one_blas_thread  # loads no numpy

# One BLAS thread in the test processes, as the command line takes by itself: xdist runs a
# worker per core, and OpenBLAS's spinning threads in each contend with the other
# (tests/timedomain + tests/pump: 95-109 s threaded, 69-72 s on one thread, the same
# minutes). Set before numpy loads in any test process (pytest reads this file before it
# starts the workers, which inherit it); a count the caller set is left alone.
one_blas_thread()


def _ladder(N: int, c: float, kv: bool) -> str:
    """N masses m = 2 in a chain of springs k = 300 (the last to the frame), driven by F1 at
    n1; dashpots c across the springs (``kv``, Kelvin-Voigt) or from each mass to the frame."""
    lines = [f".param m=2 k=300 c={c}", "F1 n1 0 1"]
    lines += [f"M{i} n{i} m" for i in range(1, N + 1)]
    lines += [f"K{i} n{i} n{i + 1} k" for i in range(1, N)] + [f"K{N} n{N} 0 k"]
    if kv:
        lines += [f"D{i} n{i} n{i + 1} c" for i in range(1, N)] + [f"D{N} n{N} 0 c"]
    else:
        lines += [f"D{i} n{i} 0 c" for i in range(1, N + 1)]
    return "\n".join(lines)


@pytest.fixture
def ladder():
    """:func:`_ladder`: ``ladder(N, c, kv)`` is the netlist text."""
    return _ladder


def _damped_chain(rng, n: int, alpha: float, *, sinks=None, extra: float = 0.0):
    """The matrix of a classically damped chain (the friction engine's rod-string block):
    ``n`` masses (5-50 kg) on ``n + 1`` springs (1e4-1e6 N/m, to the frame at both ends),
    frame dashpots ``alpha m``; states: positions, velocities, then the sinks
    ``sinks(rng, n)`` gives (rows ``{column: coefficient}``, drawn after the masses and
    springs: a friction's stretch ``e' = v`` is ``{n + i: 1.0}``); ``extra``: more damping
    on the last mass (a plunger's drag: not a classical chain); the states in a random
    order."""
    import numpy as np  # (not at the top: the BLAS thread setting precedes numpy)

    m, k = rng.uniform(5, 50, n), rng.uniform(1e4, 1e6, n + 1)
    rows = [] if sinks is None else sinks(rng, n)
    size = 2 * n + len(rows)
    A = np.zeros((size, size))
    A[:n, n:2 * n] = np.eye(n)
    for i in range(n):
        A[n + i, i] = -(k[i] + k[i + 1]) / m[i]
        if i:
            A[n + i, i - 1] = k[i] / m[i]
        if i + 1 < n:
            A[n + i, i + 1] = k[i + 1] / m[i]
        A[n + i, n + i] = -alpha
    A[2 * n - 1, 2 * n - 1] -= extra
    for r, row in enumerate(rows):
        for c, value in row.items():
            A[2 * n + r, c] = value
    order = rng.permutation(size)
    return A[np.ix_(order, order)]


@pytest.fixture
def damped_chain():
    """:func:`_damped_chain`: ``damped_chain(rng, n, alpha, sinks=..., extra=...)`` is the
    block's matrix (tests/timedomain: the chain forms and the reduced modes)."""
    return _damped_chain


def _run_cli(*argv: str, cwd=None) -> subprocess.CompletedProcess:
    """``python -m ve_circuits ARGV`` as a user runs it (text out, 120 s at most)."""
    return subprocess.run([sys.executable, "-m", "ve_circuits", *argv], capture_output=True,
                          text=True, timeout=120, cwd=cwd)


@pytest.fixture
def cli():
    """:func:`_run_cli`: ``cli("simulate", path, ...)`` is the finished process."""
    return _run_cli


def _record_returns(patch, module, name: str) -> list:
    """What ``module.name`` returns from now on, in a list as it returns it (the function
    itself still runs), through ``patch`` (a pytest MonkeyPatch: undone with it)."""
    seen = []
    real = getattr(module, name)

    def spy(*args, **kwargs):
        out = real(*args, **kwargs)
        seen.append(out)
        return out

    patch.setattr(module, name, spy)
    return seen


@pytest.fixture
def record_returns():
    """:func:`_record_returns` (stateless: a hypothesis example may use it with its own
    patch): ``seen = record_returns(monkeypatch, plots, "plot_response")``."""
    return _record_returns


#: One child for many command lines: ``main(argv)`` (what ``python -m ve_circuits`` runs)
#: per case, its stdout and stderr captured apart; the interpreter and the imports, most of a
#: case's CPU, are paid once.  A case that escapes ``main`` is reported with its traceback.
_BATCH = """
import contextlib, io, json, sys, traceback
from ve_circuits.cli.app import main
results = []
for argv in json.loads(sys.argv[1]):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as stop:
            status = stop.code if isinstance(stop.code, int) else 1
        except BaseException:
            traceback.print_exc()
            status = 1
    results.append([status, out.getvalue(), err.getvalue()])
sys.__stdout__.write(json.dumps(results))
"""


@pytest.fixture(scope="session")
def batch_program() -> str:
    """The source of a child that runs many command lines (``python -c SOURCE JSON``, the
    JSON a list of argument lists) and prints ``[[status, stdout, stderr], ...]``."""
    return _BATCH
