"""The command line runs its linear algebra on one BLAS thread unless the environment asks
for more (ve_circuits.cli.app.one_blas_thread): a fresh process is asked how many threads
it holds after a command that loaded numpy and scipy (Linux's /proc/self/task)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ve_circuits.cli.app import THREAD_VARIABLES, one_blas_thread

ROOT = Path(__file__).resolve().parents[2]

# a command that loads numpy (and scipy's BLAS) in the child, then what it holds
_PROBE = """
import os, sys
from ve_circuits.cli.app import main
status = main(["simulate", sys.argv[1], "--t-end", "0.01", "--dt", "0.001", "--to", "x(m)"])
import numpy, scipy.linalg
scipy.linalg.expm(numpy.eye(40))
print(status, "numpy" in sys.modules, len(os.listdir("/proc/self/task")),
      [os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")])
"""


def _child(tmp_path, **env) -> list[str]:
    net = tmp_path / "m.net"
    net.write_text("F1 m 0 1\nM1 m 1\nK1 m 0 100\n")
    clean = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    out = subprocess.run([sys.executable, "-c", _PROBE, str(net)], capture_output=True,
                         text=True, env={**clean, **env}, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1].split(" ", 3)


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux's /proc")
def test_a_command_holds_one_thread_when_the_environment_names_none(tmp_path):
    status, loaded, threads, seen = _child(tmp_path)
    assert (status, loaded) == ("0", "True")
    assert threads == "1"  # OpenBLAS's pool would add a thread per further core
    assert seen == "['1', None]"


def test_a_thread_count_the_user_set_is_left_alone(tmp_path):
    *_, seen = _child(tmp_path, OMP_NUM_THREADS="3")
    assert seen == "[None, '3']"  # OpenBLAS then reads OMP_NUM_THREADS: the user's 3
    *_, seen = _child(tmp_path, OPENBLAS_NUM_THREADS="2")
    assert seen == "['2', None]"


def test_after_numpy_is_loaded_nothing_is_set():
    # in a process that loaded numpy already (a notebook calling main) a variable would
    # change nothing in it and only reach its children: none is set
    import numpy  # noqa: F401

    env: dict[str, str] = {}
    assert one_blas_thread(env) is False and env == {}
