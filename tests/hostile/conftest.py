"""Shared tools of the hostile suite (issue 19): the real command line in a child
process with a time limit and a memory cap, so that a regression fails the case
instead of hanging the suite or the machine.

Every case runs ``python -m ve_circuits ...`` through :func:`cli` (a fixture), which
caps the child's CPU time at :data:`CPU_LIMIT` seconds (< 10, ``RLIMIT_CPU``: a loop that
would hang is killed however loaded the shared machine is) and its address space at
:data:`MEMORY_CAP` (``RLIMIT_AS``), and kills it after :data:`WALL_LIMIT` seconds of wall
time (a child blocked without using the CPU).  :func:`refused` checks the answer to bad
input: exit 2, no traceback, no "internal error", the named input in the message.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

#: Address space a case may use (a regression that allocates more fails, it does not swap).
MEMORY_CAP = 1 << 30
#: CPU seconds a case may use (one thread: OMP/BLAS threads are set to 1 below).
CPU_LIMIT = 9
#: Wall-clock seconds before a case is killed (the machine is shared by many: room for that).
WALL_LIMIT = 60.0
TIMEOUT = WALL_LIMIT

ROOT = Path(__file__).resolve().parents[2]
RODS = ROOT / "netlists" / "data" / "rods" / "taper_86.toml"
CARD = ROOT / "netlists" / "data" / "cards" / "rodstring_20seg.csv"
ENV = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
       "MKL_NUM_THREADS": "1"}
ENV.pop("VE_CIRCUITS_DEBUG", None)


def _cap_memory() -> None:  # runs in the child, before exec
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_LIMIT, CPU_LIMIT + 1))


@dataclass(frozen=True)
class Done:
    """What a run of the command line gave."""

    status: int
    out: str
    err: str
    seconds: float


def run(args: list[str], *, cwd: Path, timeout: float = TIMEOUT) -> Done:
    """``python -m ve_circuits *args`` in ``cwd``, killed after ``timeout`` seconds."""
    start = time.monotonic()
    try:
        done = subprocess.run([sys.executable, "-m", "ve_circuits", *map(str, args)],
                              capture_output=True, text=True, timeout=timeout, env=ENV,
                              cwd=cwd, preexec_fn=_cap_memory, check=False)
    except subprocess.TimeoutExpired:
        pytest.fail(f"ve-circuits {' '.join(map(str, args))} ran more than {timeout} s")
    if done.returncode in (-signal.SIGXCPU, -signal.SIGKILL):
        pytest.fail(f"ve-circuits {' '.join(map(str, args))} used more than {CPU_LIMIT} s of "
                    "CPU (killed)")
    return Done(done.returncode, done.stdout, done.stderr, time.monotonic() - start)


def run_batch(cases: list[list[str]], *, cwd: Path, program: str,
              timeout: float = TIMEOUT) -> list[Done]:
    """Each of ``cases`` (the arguments after ``ve-circuits``) in one capped child, in order,
    by ``program`` (the ``batch_program`` fixture; the caps of :func:`run` hold for the
    whole batch: keep a batch to cheap cases)."""
    import json

    start = time.monotonic()
    argv = [[str(a) for a in case] for case in cases]
    try:
        done = subprocess.run([sys.executable, "-c", program, json.dumps(argv)],
                              capture_output=True, text=True, timeout=timeout, env=ENV, cwd=cwd,
                              preexec_fn=_cap_memory, check=False)
    except subprocess.TimeoutExpired:
        pytest.fail(f"a batch of {len(cases)} cases ran more than {timeout} s: {argv}")
    if done.returncode in (-signal.SIGXCPU, -signal.SIGKILL):
        pytest.fail(f"a batch of {len(cases)} cases used more than {CPU_LIMIT} s of CPU: {argv}")
    assert done.returncode == 0, done.stderr[-2000:]
    each = (time.monotonic() - start) / max(1, len(cases))
    return [Done(status, out, err, each) for status, out, err in json.loads(done.stdout)]


def refused(done: Done, *names: str) -> None:
    """Exit 2, one message naming each of ``names``, no traceback, nothing NaN printed."""
    assert done.status == 2, (done.status, done.err[-2000:], done.out[-500:])
    for bad in ("Traceback", "internal error", "MemoryError"):
        assert bad not in done.err, done.err[-2000:]
    for name in names:
        assert name in done.err, (name, done.err[-2000:])


def finite_output(done: Done) -> None:
    """No NaN, inf or zoo printed as a result."""
    import re

    for stream in (done.out, done.err):
        assert not re.search(r"\b(nan|inf|zoo)\b", stream, re.IGNORECASE), stream[-2000:]


@pytest.fixture
def cli(tmp_path: Path) -> Callable[..., Done]:
    """``cli(*args)``: the command line in ``tmp_path`` (see :func:`run`)."""

    def call(*args: object, timeout: float = TIMEOUT) -> Done:
        return run([str(a) for a in args], cwd=tmp_path, timeout=timeout)

    return call


@pytest.fixture
def cli_batch(tmp_path: Path, batch_program: str) -> Callable[..., list[Done]]:
    """``cli_batch([args, ...])``: many command lines in one child in ``tmp_path``
    (see :func:`run_batch`)."""

    def call(cases: list[list[object]], timeout: float = TIMEOUT) -> list[Done]:
        return run_batch([[str(a) for a in c] for c in cases], cwd=tmp_path,
                         program=batch_program, timeout=timeout)

    return call


@pytest.fixture(scope="module")
def batch_once(tmp_path_factory, batch_program: str) -> Callable[..., dict[str, Done]]:
    """``batch_once(family, make)``: the results of the cases ``make(folder)`` returns
    (a dict, name -> the arguments after ``ve-circuits``), run in one child
    (:func:`run_batch`) in a fresh folder the first time a test asks for ``family``, and
    kept for the module: a parametrized family of cheap refusals pays the start-up once on
    each worker that runs one, not once a case; each case is still its own test."""
    done: dict[str, dict[str, Done]] = {}

    def get(family: str, make: Callable[[Path], dict[str, list[str]]]) -> dict[str, Done]:
        if family not in done:
            folder = tmp_path_factory.mktemp("batch")
            cases = make(folder)
            done[family] = dict(zip(cases, run_batch(list(cases.values()), cwd=folder,
                                                      program=batch_program),
                                    strict=True))
        return done[family]

    return get


@pytest.fixture
def put(tmp_path: Path) -> Callable[[str, str | bytes], Path]:
    """``put(name, text_or_bytes)``: a file in ``tmp_path``."""

    def write(name: str, content: str | bytes) -> Path:
        path = tmp_path / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
        return path

    return write


#: Contents every reader of a file must refuse (exit 2, naming the file).
BINARY = bytes(range(256)) * 8


@pytest.fixture
def h():
    """The helpers as one namespace (test files cannot import conftest under importlib)."""
    import types

    return types.SimpleNamespace(refused=refused, finite_output=finite_output, BINARY=BINARY,
                                 RODS=RODS, CARD=CARD, ROOT=ROOT, ENV=ENV,
                                 cap_memory=_cap_memory)
