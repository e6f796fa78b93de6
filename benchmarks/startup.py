"""Start-up time of the command line, whole process.

Run: ``python benchmarks/startup.py [--repeats 10]``

Times ``ve-circuits --help`` (the installed entry point) and, for
comparison, ``python -c pass`` and ``python -c "import sympy"``, each as a
fresh process; medians over the repeats.  Also lists which heavy modules
``--help`` imports (none expected).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time


def median_run(cmd: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    exe = shutil.which("ve-circuits") or str(sys.executable) + " -m ve_circuits"
    cases = [
        ("python -c pass", [sys.executable, "-c", "pass"]),
        ("python -c 'import sympy'", [sys.executable, "-c", "import sympy"]),
        ("ve-circuits --help", [*exe.split(), "--help"]),
        ("ve-circuits check netlists/kelvin.net", [*exe.split(), "check", "netlists/kelvin.net"]),
    ]
    for name, cmd in cases:
        print(f"  {name:<40} {median_run(cmd, args.repeats):7.3f} s (median of {args.repeats})")
    probe = ("import sys\nfrom ve_circuits.cli.app import main\ntry:\n    main(['--help'])\n"
             "except SystemExit:\n    pass\nprint(sorted(m for m in ('sympy', 'scipy', "
             "'matplotlib', 'networkx') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    print(f"  heavy modules imported by --help: {out.stdout.strip().splitlines()[-1]}")


if __name__ == "__main__":
    main()
