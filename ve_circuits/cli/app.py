"""The ``ve-circuits`` command line: routing only (the commands live in their modules).

Exit status: 0 success, 1 a negative verdict (``compare``: not equivalent) or an
unexpected failure, 2 bad input or bad arguments (``FILE:LINE: error: ...`` on
stderr, never a traceback).  Set ``VE_CIRCUITS_DEBUG=1`` to see tracebacks of
unexpected failures.  A command runs its linear algebra on one BLAS thread unless the
environment asks for more (:func:`one_blas_thread`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence

from ve_circuits import __version__
from ve_circuits.cli.common import EXIT_FAIL, EXIT_OK, EXIT_USAGE, INCLUDE_ROOT
from ve_circuits.errors import VeCircuitsError

__all__ = ["main"]


#: Each command module of ve_circuits.cli and the subcommands its ``register()`` adds, in
#: the order of --help (docs/architecture.md: how to add a command).  A command runs
#: with only its own module imported; --help, and a name not listed here, import them all.
COMMANDS: dict[str, tuple[str, ...]] = {
    "check": ("check",),
    "symbolic": ("ss", "tf", "compare"),
    "demo": ("demo",),
    "analogy": ("analog", "spice"),
    "simulate": ("simulate",),
    "fit": ("fit",),
    "wells": ("rodstring", "downhole", "fit-rods"),
    "teach": ("draw",),
    "materials": ("material", "equivalent", "fit-material", "master-curve"),
    "pump": ("leakage", "predict"),
    "analyze": ("analyze",),
    "unit": ("torque", "design"),
    "course": ("bode", "pzmap", "loop", "examples", "phase"),
}


def _build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; with ``command``, only the module that registers it is imported."""
    parser = argparse.ArgumentParser(
        prog="ve-circuits",
        description="Acausal circuit-analogy simulator for lumped viscoelastic mechanical "
        "systems.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    modules = [m for m, names in COMMANDS.items() if command in names] or list(COMMANDS)
    for module in modules:
        importlib.import_module(f"ve_circuits.cli.{module}").register(sub)
    return parser


def _command(argv: Sequence[str]) -> str | None:
    """The subcommand named on the command line (the first argument that is not an
    option: the top-level options take no value), or None.

    >>> _command(["--version"]), _command(["simulate", "k.net"])
    (None, 'simulate')
    """
    return next((arg for arg in argv if not arg.startswith("-")), None)


def split_outputs(text: str) -> list[str]:
    """Output names separated by commas outside parentheses (``x(n1,n2)`` is one).

    >>> split_outputs("p(c), q(V1),x(a,b)")
    ['p(c)', 'q(V1)', 'x(a,b)']
    """
    pieces, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        depth += (ch == "(") - (ch == ")")
        if ch == "," and depth == 0:
            pieces.append(text[start:i])
            start = i + 1
    pieces.append(text[start:])
    return [p.strip() for p in pieces if p.strip()] or [text]


#: The variables by which the BLAS libraries numpy and scipy load (OpenBLAS, MKL, BLIS,
#: an OpenMP build) are told how many threads to use.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS",
                    "MKL_NUM_THREADS", "BLIS_NUM_THREADS")


def one_blas_thread(environ: dict | None = None) -> bool:
    """One BLAS thread for this process (and its children) unless the environment already
    names a thread count: sets OpenBLAS's, MKL's and BLIS's variables to 1 when none of
    :data:`THREAD_VARIABLES` is set and numpy is not loaded yet (after that a variable
    changes nothing).  Returns whether it set them.

    The commands' linear algebra is many small products and factorizations (a rod
    string's blocks, a step's exponentials): a second thread cannot speed those up, and
    threads that wait by spinning contend with every other busy process (``predict
    --segments 100`` on a loaded 2-core machine: 9.9-12.5 s threaded, 1.2-1.3 s on one
    thread, benchmarks/threads.py).  A large dense problem on an idle many-core machine
    may gain from threads: set ``OPENBLAS_NUM_THREADS=N`` (docs/errors.md).

    >>> env = {"OMP_NUM_THREADS": "4"}
    >>> one_blas_thread(env), env
    (False, {'OMP_NUM_THREADS': '4'})
    """
    environ = os.environ if environ is None else environ
    if "numpy" in sys.modules or any(name in environ for name in THREAD_VARIABLES):
        return False
    for name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS"):
        environ[name] = "1"
    return True


def _terminated(signum: int, frame: object) -> None:
    # SIGTERM and SIGHUP (the terminal closed) unwind like Ctrl-C, so a file being
    # written is removed, never left partial.
    raise SystemExit(128 + signum)


def _unquoted_waveform(argv: list[str]) -> str:
    """A hint when a waveform with spaces was given unquoted (the shell split it).

    >>> _unquoted_waveform(["simulate", "k.net", "--input", "F1=SIN(0", "1", "1)"])
    "ve-circuits: hint: quote a waveform with spaces: --input 'F1=SIN(0 1 1)'"
    >>> _unquoted_waveform(["simulate", "k.net", "--input", "F1=SIN(0 1 1)"])
    ''
    """
    for i, arg in enumerate(argv):
        value = arg.split("=", 1)[1] if arg.startswith("--input=") else (
            argv[i + 1] if arg == "--input" and i + 1 < len(argv) else None)
        if value is None or value.count("(") <= value.count(")"):
            continue
        start = i + (0 if arg.startswith("--input=") else 1)
        pieces = [value]
        for rest in argv[start + 1:]:
            pieces.append(rest)
            if ")" in rest:
                break
        return f"ve-circuits: hint: quote a waveform with spaces: --input '{' '.join(pieces)}'"
    return ""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    one_blas_thread()
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):  # no SIGHUP on Windows
            # a signal ignored by the parent (nohup) stays ignored
            if signum is not None and signal.getsignal(signum) is not signal.SIG_IGN:
                signal.signal(signum, _terminated)
    parser = _build_parser(_command(sys.argv[1:] if argv is None else list(argv)))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse: 2 for bad arguments, 0 for --help
        hint = _unquoted_waveform(sys.argv[1:] if argv is None else list(argv))
        if exit_.code == 2 and hint:
            print(hint, file=sys.stderr)
        return int(exit_.code or 0)
    if isinstance(getattr(args, "to", None), list):  # --to 'p(c),q(V1)' as well as --to twice
        args.to = [piece for item in args.to for piece in split_outputs(item)]
    INCLUDE_ROOT.set(getattr(args, "include_root", None))
    try:
        return int(args.run(args))
    except VeCircuitsError as err:
        print(err if str(err).count(": error: ") else f"ve-circuits: error: {err}",
              file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("ve-circuits: interrupted", file=sys.stderr)
        return 130
    except MemoryError as err:  # a limit the budgets did not foresee (ulimit -v, a busy host)
        print(f"ve-circuits: error: out of memory ({err or 'no detail'}): the problem is too "
              "large for the memory this process may use; make it smaller", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        return EXIT_OK
    except Exception as err:  # anything else: exit 1, one line, no traceback
        if os.environ.get("VE_CIRCUITS_DEBUG"):
            raise
        print(f"ve-circuits: internal error: {type(err).__name__}: {err} "
              "(set VE_CIRCUITS_DEBUG=1 for a traceback)", file=sys.stderr)
        return EXIT_FAIL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
