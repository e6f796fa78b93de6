"""Hostile input (issue 9): every family answered with exit 2, a message naming the
file (and line) or the path, no traceback, within a time bound - and output files
either untouched or complete, never partial, also under SIGTERM and a full disk.

Cases that could block or hang (FIFO, devices, symlink loops, SIGTERM) run the real
command line in a subprocess with a timeout; the others call ``cli.app.main``.
Expected values come from closed forms (x = t^2/2 for a unit force on a 1 kg mass).
"""

from __future__ import annotations

import errno
import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import ve_circuits as vc
from ve_circuits.analog import spice
from ve_circuits.cli.app import main
from ve_circuits.netlist.parser import parse_netlist

RC = "K1 a 0 1\nD1 a 0 1\nF1 a 0 1\n"  # x(t) = 1 - exp(-t) under a unit force
MASS = "M1 a 1\nF1 a 0 1\n"  # x(t) = t^2 / 2
ENV = {**os.environ, "MPLBACKEND": "Agg"}


def run_cli(args: list[str], *, timeout: float = 60.0, cwd: Path | None = None
            ) -> subprocess.CompletedProcess[str]:
    """The real command line in a child process, killed if it outlives ``timeout``."""
    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], capture_output=True,
                          text=True, timeout=timeout, env=ENV, cwd=cwd, check=False)


def call(args: list[str], capsys: pytest.CaptureFixture[str], *, bound: float = 30.0
         ) -> tuple[int, str, str]:
    """``main(args)`` with its exit status, stdout, stderr, checked to end within ``bound``."""
    start = time.monotonic()
    status = main(args)
    elapsed = time.monotonic() - start
    out, err = capsys.readouterr()
    assert elapsed < bound, f"{args} took {elapsed:.1f} s"
    return status, out, err


def refused(status: int, err: str, *names: str) -> None:
    """Exit 2, one message naming each of ``names``, no traceback."""
    assert status == 2, err
    assert "Traceback" not in err and "internal error" not in err, err
    for name in names:
        assert name in err, err


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------------
# Input files: regular files only, size cap, no FIFOs, devices, symlink loops
# ---------------------------------------------------------------------------


def test_fifo_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.net"
    os.mkfifo(fifo)
    done = run_cli(["check", str(fifo)], timeout=30)
    refused(done.returncode, done.stderr, f"{fifo}: error:", "FIFO")


def test_include_of_a_fifo_points_at_the_include_line(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.net")
    net = write(tmp_path, "top.net", "M1 a 1\n.include pipe.net\nF1 a 0 1\n")
    done = run_cli(["check", str(net)], timeout=30)
    refused(done.returncode, done.stderr, f"{net}:2: error:", "FIFO")


def test_dev_zero_is_refused_without_reading(tmp_path: Path) -> None:
    net = write(tmp_path, "inc.net", "M1 a 1\nF1 a 0 1\n.include /dev/zero\n")
    done = run_cli(["check", str(net)], timeout=30)
    refused(done.returncode, done.stderr, f"{net}:3: error:", "device")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom", "/dev/null"])
def test_devices_are_refused(device: str, tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    status, _, err = call(["check", device], capsys, bound=5)
    refused(status, err, f"{device}: error:", "device")
    net = write(tmp_path, "inc.net", f"M1 a 1\nF1 a 0 1\n.include {device}\n")
    status, _, err = call(["check", str(net)], capsys, bound=5)
    refused(status, err, f"{net}:3: error:", "device")


@pytest.mark.slow
def test_csv_source_from_a_device_or_fifo(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.csv")
    for name in ("/dev/zero", "pipe.csv"):
        net = write(tmp_path, "csv.net", f"M1 a 1\nK1 a 0 1\nF1 a 0 CSV({name})\n")
        done = run_cli(["simulate", str(net), "--to", "x(a)", "--t-end", "1"], timeout=30)
        refused(done.returncode, done.stderr, f"{net}:3: error:", "not a regular file")


def test_symlink_loop(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "a.net").symlink_to(tmp_path / "b.net")
    (tmp_path / "b.net").symlink_to(tmp_path / "a.net")
    status, _, err = call(["check", str(tmp_path / "a.net")], capsys)
    refused(status, err, f"{tmp_path / 'a.net'}: error:", "symlink loop")
    net = write(tmp_path, "top.net", MASS + ".include a.net\n")
    status, _, err = call(["check", str(net)], capsys)
    refused(status, err, f"{net}:3: error:")


def test_oversized_file_is_refused_before_reading(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    from ve_circuits.safeio import MAX_INPUT_BYTES

    big = tmp_path / "big.net"
    with big.open("wb") as handle:  # sparse: no disk used, no time spent
        handle.truncate(MAX_INPUT_BYTES + 1)
    status, _, err = call(["check", str(big)], capsys, bound=5)
    refused(status, err, f"{big}: error:", f"the limit is {MAX_INPUT_BYTES} bytes")
    series = tmp_path / "load.csv"
    series.symlink_to(big)
    net = write(tmp_path, "rc.net", RC)
    status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1",
                           "--input-csv", f"F1={series}"], capsys, bound=5)
    refused(status, err, f"{series}: error:", "the limit is")


def test_card_and_hand_model_from_a_device(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "k.net", "M1 a 1\nK1 a 0 4\nD1 a 0 1\nF1 a 0 1\n")
    status, _, err = call(["compare", str(net), "/dev/zero"], capsys)
    refused(status, err, "/dev/zero: error:", "device")
    status, _, err = call(["fit", str(net), "--card", "/dev/zero", "--fit", "k"], capsys)
    refused(status, err, "/dev/zero", "device")


# ---------------------------------------------------------------------------
# Expressions: exact numbers capped by size, not only by depth
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("value", [
    "{(1+1e-10)**1000}",  # 10,000 digits: "Exceeds the limit (4300 digits)" before
    "{((1+1e-10)**1000)**1000}",  # hung for minutes
    "{(1.0000000001**100)**100}",
    "{" + "*".join(["1.23456789012345678901234567890"] * 60) + "}",
])
def test_exact_rationals_capped_by_size(value: str, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "pow.net", f"K1 a 0 {value}\nD1 a 0 1\nF1 a 0 1\n")
    status, _, err = call(["check", str(net)], capsys, bound=5)
    refused(status, err, f"{net}:1: error:", "digits")


def test_param_chain_capped(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # five levels of .param products of a long decimal, exact at every level
    text = (".param a=1.2345678901 b={a*a*a*a*a} c={b*b*b*b*b} d={c*c*c*c*c} e={d*d*d*d*d}\n"
            "K1 x 0 {e}\nD1 x 0 1\nF1 x 0 1\n")
    net = write(tmp_path, "chain.net", text)
    status, _, err = call(["check", str(net)], capsys, bound=10)  # symbolic in a: fast
    assert status == 0, err
    # with the numbers, e = a**625 exactly would have ~6,900 digits
    status, _, err = call(["simulate", str(net), "--to", "x(x)", "--t-end", "1"], capsys,
                          bound=10)
    refused(status, err, f"{net}:2: error:", "digits")


def test_exact_power_of_a_parameter_value(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    # a**900 stays symbolic while parsing; substituting a computes 9,000 digits exactly
    net = write(tmp_path, "p.net", ".param a=1.2345678901\nK1 x 0 {a**900}\nD1 x 0 1\nF1 x 0 1\n")
    status, _, err = call(["simulate", str(net), "--to", "x(x)", "--t-end", "1"], capsys, bound=5)
    refused(status, err, f"{net}:2: error:", "digits")


def test_exact_limit_is_the_documented_one() -> None:
    from ve_circuits.netlist.expr import LIMITS, parse_expression

    limit = int(LIMITS["max_exact_digits"])
    assert limit == 1000
    # (1 + 1e-10)**n has about 10 n digits in its denominator 10**(10 n)
    value = parse_expression("(1+1e-10)**85", lambda n: None)
    assert value == (1 + sp.Rational(1, 10**10)) ** 85
    with pytest.raises(ValueError, match="digits"):
        parse_expression("(1+1e-10)**101", lambda n: None)


# ---------------------------------------------------------------------------
# Grids counted with their breakpoints before allocation; NaN/inf never printed
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(("args", "says"), [
    (["--t-end", "1", "--dt", "5e-324"], ("too small for t_end", "a float can count")),
    (["--t-end", "1", "--dt", "1e-12"], ("time grid", "the limit is")),
])
def test_grid_too_fine(args: list[str], says: tuple[str, str], tmp_path: Path,
                       capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "rc.net", RC)
    status, _, err = call(["simulate", str(net), "--to", "x(a)", *args], capsys, bound=5)
    refused(status, err, *says)
    assert "inf" not in err  # no "simulating inf time steps", no "about inf points"


def test_picosecond_pulse_over_1000_s(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "ps.net", "K1 a 0 1\nD1 a 0 1\nF1 a 0 PULSE(0 1 0 1p 1p 1p 4p)\n")
    status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1000", "--dt", "1"],
                          capsys, bound=5)
    refused(status, err, "input breakpoints", "the limit is")
    status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1000", "--dt", "1",
                           "--input", "F1=PWL(0 0 1p 1 2p 0)"], capsys, bound=5)
    assert status == 0, err  # a short PWL over the same span is fine


def test_nan_is_never_printed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "k.net", "M1 top 1\nK1 top mid 4\nK0 mid 0 4\nD0 mid 0 0.2\n"
                "F1 top 0 10\n")
    out_csv = tmp_path / "out.csv"
    status, out, err = call(["simulate", str(net), "--to", "x(top)", "--t-end", "1e300",
                             "--csv", str(out_csv)], capsys)
    refused(status, err, "not finite")
    assert "nan" not in out.lower()
    assert not out_csv.exists()
    assert not list(tmp_path.glob(".out.csv*"))


# ---------------------------------------------------------------------------
# Numerical health: right or refused, never a confident wrong number
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("k", ["1e-150", "1e-125"])
def test_tiny_spring_is_refused(k: str, tmp_path: Path,
                                capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "soft.net", f"M1 a 1\nK1 a 0 {k}\nF1 a 0 1\n")
    status, out, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1", "--dt", "0.5"],
                            capsys)
    refused(status, err, "span", "condition number")
    assert out == ""


@pytest.mark.parametrize("k", ["1e-50", "1e-90"])
def test_small_spring_is_right(k: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # x(1) = (1 - cos(w))/(k) with w = sqrt(k) -> 1/2 - k/24 + ...: 0.5 to 1e-12
    net = write(tmp_path, "soft.net", f"M1 a 1\nK1 a 0 {k}\nF1 a 0 1\n")
    status, out, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1", "--dt", "0.5"],
                            capsys)
    assert status == 0, err
    last = out.strip().splitlines()[-1].split(",")
    assert float(last[0]) == 1.0
    assert abs(float(last[1]) - 0.5) < 1e-12


def test_tiny_force_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "f.net", "K1 a 0 1\nD1 a 0 1\nF1 a 0 1e-160\n")
    status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1"], capsys)
    refused(status, err, "1e-160")


# ---------------------------------------------------------------------------
# Budgets: check streams 10^4-10^5 elements, symbolic algebra stops with a message
# ---------------------------------------------------------------------------


def test_check_on_a_large_netlist_is_linear(tmp_path: Path) -> None:
    n = 3333  # 10^4 elements: 197 s and 2.9 GB before
    lines = [".param k=1000 m=0.1 c=0.01"]
    for i in range(1, n + 1):
        lines += [f"K{i} {'0' if i == 1 else f'n{i - 1}'} n{i} k", f"M{i} n{i} m", f"D{i} n{i} 0 c"]
    lines.append(f"F1 n{n} 0 1")
    net = write(tmp_path, "big.net", "\n".join(lines) + "\n")
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    start = time.monotonic()
    done = run_cli(["check", str(net)], timeout=60)
    elapsed = time.monotonic() - start
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    assert done.returncode == 0, done.stderr
    assert f"{2 * n} states" in done.stdout  # n velocities and n spring forces
    assert elapsed < 30
    assert before > 0 or peak_mb < 400, peak_mb  # Linux reports KiB


def test_check_counts_states_like_the_state_space(monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str],
                                                  tmp_path: Path) -> None:
    from ve_circuits.cli import check as app

    # series spring-mass-dashpot with a dependent store (two masses tied by a dashpot
    # only are independent; two springs in series through a massless node are not)
    text = "M1 a 1\nK1 a b 2\nK2 b 0 3\nD1 b 0 1\nM2 c 2\nK3 a c 1\nF1 a 0 1\n"
    net = write(tmp_path, "n.net", text)
    full = vc.state_space(parse_netlist(text), outputs=[])
    monkeypatch.setattr(app, "_CHECK_ASSEMBLE_MAX", 0)
    status, out, err = call(["check", str(net)], capsys)
    assert status == 0, err
    assert f"{full.order} states" in out
    assert all(s in out for s in full.states)


@pytest.mark.slow
def test_symbolic_budget_names_the_numeric_alternative(tmp_path: Path) -> None:
    lines = []
    for i in range(1, 11):
        nxt = f"n{i + 1}" if i < 10 else "0"
        lines += [f"M{i} n{i} m{i}", f"D{i} n{i} 0 c{i}", f"K{i} n{i} {nxt} k{i}"]
    net = write(tmp_path, "ladder.net", "\n".join([*lines, "F1 n1 0 1"]) + "\n")
    start = time.monotonic()
    done = run_cli(["tf", str(net), "--from", "F1", "--to", "v(n10)", "--time-limit", "2"],
                   timeout=60)
    assert time.monotonic() - start < 30
    refused(done.returncode, done.stderr, "too large to simplify symbolically", "--numeric")


# ---------------------------------------------------------------------------
# Output files: atomic, never replaced unasked, one path per output, OS errors exit 2
# ---------------------------------------------------------------------------


def test_existing_outputs_are_not_replaced(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "rc.net", RC)
    csv = write(tmp_path, "out.csv", "precious\n")
    png = write(tmp_path, "n.png", "precious\n")
    base = ["simulate", str(net), "--to", "x(a)", "--t-end", "1"]
    status, _, err = call([*base, "--csv", str(csv)], capsys)
    refused(status, err, str(csv), "--force")
    # --plot n writes n.png: that is the name checked
    status, _, err = call([*base, "--plot", str(tmp_path / "n")], capsys)
    refused(status, err, str(png), "--force")
    assert csv.read_text() == "precious\n" and png.read_text() == "precious\n"
    status, _, err = call([*base, "--plot", str(tmp_path / "n"), "--force"], capsys)
    assert status == 0, err
    assert png.read_bytes().startswith(b"\x89PNG")
    assert (png.stat().st_mode & 0o777) == 0o666 & ~_umask()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("plot", ["same.csv", "same.csv.png"])
def test_two_outputs_on_one_path(plot: str, tmp_path: Path,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "rc.net", RC)
    csv_path = "same.csv.png" if plot == "same.csv.png" else "same.csv"
    status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1",
                           "--csv", str(tmp_path / csv_path), "--plot", str(tmp_path / plot)],
                          capsys)
    if plot == "same.csv":  # a plot named .csv: refused (it once went to same.csv.png)
        refused(status, err, "'.csv' is not a plot format", ".png, .svg")
        assert list(tmp_path.iterdir()) == [tmp_path / "rc.net"]
    else:
        refused(status, err, "both name", "same.csv.png")
        assert not (tmp_path / "same.csv.png").exists()


@pytest.mark.parametrize("target", ["missing/out.csv", "afile/out.csv", "folder.png"])
def test_os_write_errors_exit_2_with_path(target: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "rc.net", RC)
    write(tmp_path, "afile", "x")
    (tmp_path / "folder.png").mkdir()
    for option in ("--csv", "--plot"):
        status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1", option,
                               str(tmp_path / target), "--force"], capsys)
        refused(status, err, str(tmp_path / target.split("/")[0]))
    status, _, err = call(["analog", str(net), "--analogy", "force-current", "-o",
                           str(tmp_path / target), "--force"], capsys)
    refused(status, err, str(tmp_path / target.split("/")[0]))


def test_devices_and_links_as_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A rename onto /dev/full would replace the device node itself (we run as root in
    CI): non-regular targets are refused; a symlink stays a link to the new file."""
    from ve_circuits.errors import OutputFileError
    from ve_circuits.safeio import write_atomic

    net = write(tmp_path, "rc.net", RC)
    for device in ("/dev/full", "/dev/null"):
        if not os.path.exists(device):
            continue
        before = os.stat(device)
        status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1", "--csv",
                               device, "--force"], capsys)
        refused(status, err, f"cannot write {device}", "not a regular file")
        with pytest.raises(OutputFileError, match="not a regular file"):
            write_atomic(device, b"x", force=True)
        after = os.stat(device)
        assert (after.st_mode, after.st_rdev, after.st_ino) == \
            (before.st_mode, before.st_rdev, before.st_ino)
    real = write(tmp_path, "real.csv", "old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real.name)
    status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1", "--csv",
                           str(link), "--force"], capsys)
    assert status == 0, err
    assert link.is_symlink() and real.read_text().startswith("t,x(a)\n")


def _full_disk(monkeypatch: pytest.MonkeyPatch) -> None:
    """ENOSPC on fsync, as a full disk reports it on flush (simulated)."""
    real_fsync = os.fsync

    def fsync(fd: int) -> None:
        real_fsync(fd)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", fsync)


def test_full_disk_simulated(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                             capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "rc.net", RC)
    old = write(tmp_path, "out.csv", "old,complete\n")
    _full_disk(monkeypatch)
    for option, path in (("--csv", old), ("--plot", tmp_path / "p.png")):
        status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "1", option,
                               str(path), "--force"], capsys)
        refused(status, err, f"cannot write {path}", "No space left on device")
    assert old.read_text() == "old,complete\n"  # --force: replaced only once complete
    assert not (tmp_path / "p.png").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv", "rc.net"]  # no temp files


@pytest.fixture
def tiny_disk(tmp_path: Path):
    """A real 64 KiB tmpfs (needs root and mount permission; skipped otherwise)."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                          capture_output=True, check=False)
    if done.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (not root or not permitted); "
                    "test_full_disk_simulated covers ENOSPC by monkeypatching")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=False)


def test_full_disk_real(tiny_disk: Path, tmp_path: Path) -> None:
    net = write(tmp_path, "rc.net", RC)
    old = write(tiny_disk, "out.csv", "old,complete\n")
    # 20,000 rows (~500 kB) cannot fit in 64 KiB
    done = run_cli(["simulate", str(net), "--to", "x(a)", "--t-end", "20", "--dt", "0.001",
                    "--csv", str(old), "--force"])
    refused(done.returncode, done.stderr, f"cannot write {old}", "No space left on device")
    assert old.read_text() == "old,complete\n"
    assert [p.name for p in tiny_disk.iterdir()] == ["out.csv"]


# The real command line in a child whose fsync takes 5 s, so that SIGTERM surely
# arrives while the new file is written but not yet in place (a kill at a random time
# could miss the window on a fast disk).
_SLOW_FSYNC = """
import os, sys, time
real = os.fsync
def slow(fd):
    time.sleep(5)
    real(fd)
os.fsync = slow
from ve_circuits.cli.app import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_sigterm_mid_write_leaves_old_or_complete(tmp_path: Path) -> None:
    net = write(tmp_path, "rc.net", RC)
    target = write(tmp_path, "out.csv", "old,complete\n")
    child = subprocess.Popen(
        [sys.executable, "-c", _SLOW_FSYNC, "simulate", str(net), "--to", "x(a)", "--t-end",
         "100", "--dt", "0.001", "--csv", str(target), "--force"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV)
    deadline = time.monotonic() + 60
    while child.poll() is None and time.monotonic() < deadline:
        parts = list(tmp_path.glob(".out.csv.*.part"))
        if parts and parts[0].stat().st_size > 1_000_000:  # the rows are being written
            break
        time.sleep(0.01)
    assert child.poll() is None, "the child ended before the write"
    child.send_signal(signal.SIGTERM)
    _, err = child.communicate(timeout=30)
    assert child.returncode == 128 + signal.SIGTERM, err
    assert b"Traceback" not in err
    assert target.read_text() == "old,complete\n"  # --force replaces only a complete file
    assert not list(tmp_path.glob(".out.csv*")), "temporary file left behind"
    # and without the kill the new file is complete: 1e5 + 1 rows and the header
    done = run_cli(["simulate", str(net), "--to", "x(a)", "--t-end", "100", "--dt", "0.001",
                    "--csv", str(target), "--force"])
    assert done.returncode == 0, done.stderr
    rows = target.read_text().splitlines()
    assert len(rows) == 100_002 and rows[0] == "t,x(a)"
    assert abs(float(rows[-1].split(",")[1]) - (1 - np.exp(-100))) < 1e-12


# ---------------------------------------------------------------------------
# SPICE decks at size
# ---------------------------------------------------------------------------


def _deck(tmp: Path):
    net = parse_netlist("M1 a 1\nK1 a 0 4\nD1 a 0 1\nF1 a 0 1\n")
    return spice.spice_deck(net, analogy="force-voltage", t_end=1.0, dt=0.01, outputs=["x(a)"])


@pytest.mark.skipif(spice.find_ngspice() is None and not os.environ.get("REQUIRE_NGSPICE"),
                    reason="ngspice not installed")
def test_long_sums_run_in_ngspice(tmp_path: Path) -> None:
    """700 terms in one 'let' make ngspice print 'let: too many args' and write no data;
    built from partial sums they give 700 times the vector."""
    from dataclasses import replace

    deck = _deck(tmp_path)
    (mech,) = [line.split()[1] for line in deck.text.splitlines() if line.startswith("let ")]
    terms = ["(1)*v(n2)"] * 700
    lets = "\n".join(spice._let_lines(mech, [f"({1 / 700!r})*{t}" for t in terms]))
    text = "\n".join(lets if line.startswith("let ") else line
                     for line in deck.text.splitlines()) + "\n"
    ours = spice.run_ngspice(deck)
    chunked = spice.run_ngspice(replace(deck, text=text))
    # v(n2) is the spring's charge/ C.. whatever it is, 700 * (1/700) * v equals v itself
    assert np.allclose(chunked.y, ours.y, rtol=1e-9, atol=1e-12)
    one_let = "\n".join(f"let {mech} = " + " + ".join(terms) if line.startswith("let ") else line
                        for line in deck.text.splitlines()) + "\n"
    with pytest.raises(vc.AnalysisError, match=r"too many args|no such vector|no data"):
        spice.run_ngspice(replace(deck, text=one_let))


@pytest.mark.skipif(spice.find_ngspice() is None and not os.environ.get("REQUIRE_NGSPICE"),
                    reason="ngspice not installed")
def test_missing_columns_are_noticed(tmp_path: Path) -> None:
    from dataclasses import replace

    deck = _deck(tmp_path)
    text = "\n".join(line.rsplit(" ", 1)[0] if line.startswith("wrdata") else line
                     for line in deck.text.splitlines()) + "\n"
    with pytest.raises(vc.AnalysisError, match="missing data"):
        spice.run_ngspice(replace(deck, text=text))


def test_deck_header_grows_linearly() -> None:
    from ve_circuits.analog.spice import _SHOWN_READING

    # springs in series: x(n1) is the sum of every spring's stretch, N terms, so the
    # N readings of the default outputs would print N^2/2 terms in the header
    sizes = {}
    for n in (20, 80):
        lines = [f"K{i} n{i} n{i + 1} 1000" for i in range(1, n + 1)]
        lines += [f"M1 n{n + 1} 0.1", f"D1 n{n + 1} 0 0.1", "F1 n1 0 1"]
        deck = spice.spice_deck(parse_netlist("\n".join(lines)), analogy="force-current",
                                t_end=0.1, dt=1e-3)
        assert max(len(r.terms) for r in deck.readings) >= n  # the long readings are there
        header = [line for line in deck.text.splitlines() if line.startswith("*")]
        readings = [line for line in header if line.startswith("*   x(")]
        assert len(readings) >= n + 1
        assert max(len(line) for line in readings) < 2 * _SHOWN_READING + 80
        sizes[n] = sum(len(line) for line in header)
    assert sizes[80] < 6 * sizes[20], sizes  # 4x the segments: ~4x the header, not 16x


# ---------------------------------------------------------------------------
# Python API at the boundary
# ---------------------------------------------------------------------------


def test_numpy_scalars_are_numbers() -> None:
    net = parse_netlist(".param m=1\nM1 a m\nK1 a 0 4\nF1 a 0 1\n")
    for value in (np.float64(2), np.float32(2), np.int64(2), np.int8(2)):
        assert net.with_values({"m": value}).element("M1").value == 2
    with pytest.raises(TypeError, match="expected a number"):
        net.with_values({"m": np.bool_(True)})


def test_one_output_string_is_one_output() -> None:
    net = parse_netlist(MASS)
    assert vc.state_space(net, outputs="x(a)").outputs == ("x(a)",)
    r = vc.simulate(net, outputs="x(a)", t_end=1.0, dt=0.5)
    assert r.names == ("x(a)",)
    assert np.allclose(r["x(a)"], r.t**2 / 2, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("call_", [
    lambda net: vc.state_space("netlists/kelvin.net"),
    lambda net: vc.numeric_state_space(net, outputs=[1]),
    lambda net: vc.transfer_function(net, 1, "x(a)"),
    lambda net: vc.transfer_function(net, "F1", ["x(a)"]),
    lambda net: vc.simulate(net, outputs=42, t_end=1.0),
    lambda net: net.with_values(["m"]),
    lambda net: net.with_values({1: 2}),
    lambda net: vc.read_netlist(3),
])
def test_wrong_types_are_type_errors(call_) -> None:
    net = parse_netlist(MASS)
    with pytest.raises(TypeError, match=r"expected|must be"):
        call_(net)


# ---------------------------------------------------------------------------
# Docs and code agree: one test per documented limit or rule
# ---------------------------------------------------------------------------

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _table_rows(text: str, first_header: str) -> dict[str, str]:
    """The two first cells of each row of the markdown table whose header starts so."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_header}"))
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        rows[cells[0]] = cells[1]
    return rows


def test_netlist_doc_limits_table_is_the_code() -> None:
    from ve_circuits.netlist.expr import LIMITS

    rows = _table_rows((DOCS / "netlist.md").read_text(encoding="utf-8"), "Limit")
    assert rows["magnitude of any number or intermediate result"] == \
        "zero, or 1e-300 <= \\|x\\| <= 1e300"
    assert LIMITS["max_magnitude"] == 1e300 and LIMITS["min_magnitude"] == 1e-300
    assert rows["exponent `y` in `x**y` (and in `exp(y*log(x))`)"] == \
        f"\\|y\\| <= {LIMITS['max_exponent']:g}"
    assert rows["nesting (parentheses, signs, powers, calls)"] == \
        f"{LIMITS['max_depth']:g} levels"
    assert rows["length of one expression"] == f"{LIMITS['max_length']:g} characters"
    assert rows["digits in one number"] == f"{LIMITS['max_digits']:g}"
    assert rows["digits of any exact rational a value computes"] == \
        f"{LIMITS['max_exact_digits']:g}"


def test_errors_doc_limits_are_the_code() -> None:
    from ve_circuits.analysis.health import MAX_SPREAD
    from ve_circuits.budget import SYMBOLIC_BUDGET
    from ve_circuits.netlist.parser import MAX_ELEMENTS
    from ve_circuits.safeio import MAX_INPUT_BYTES
    from ve_circuits.timedomain.gridsize import MAX_GRID_POINTS

    rows = _table_rows((DOCS / "errors.md").read_text(encoding="utf-8"), "What")
    assert rows["elements, after flattening subcircuits"] == str(MAX_ELEMENTS)
    assert rows["size of any input file (netlist, include, CSV, card, TOML)"] == \
        f"{MAX_INPUT_BYTES // 2**20} MiB"
    assert rows["time points of a simulation (steps + input breakpoints)"] == \
        f"{MAX_GRID_POINTS:.0e}".replace("e+0", "e")
    assert rows["spread of nonzero entries of the numeric `[A B]`"] == f"{MAX_SPREAD:.0e}" \
        .replace("e+", "e")
    assert rows["symbolic `ss` / `tf` (not `--numeric`)"].startswith(f"{SYMBOLIC_BUDGET:g} s")


def test_literal_1e300_is_allowed_and_no_more() -> None:
    assert parse_netlist("K1 a 0 1e300\nD1 a 0 1\nF1 a 0 1").element("K1").value == 10**300
    assert parse_netlist("K1 a 0 1e288T\nD1 a 0 1\nF1 a 0 1").element("K1").value == 10**300
    assert parse_netlist("K1 a 0 1e-300\nD1 a 0 1\nF1 a 0 1").element("K1").value == \
        sp.Rational(1, 10**300)
    for text in ("1.0000001e300", "1e301", "9e-301"):
        with pytest.raises(vc.NetlistError, match=r"too (large|small)"):
            parse_netlist(f"K1 a 0 {text}\nD1 a 0 1\nF1 a 0 1")


def test_params_keyword_in_an_instance_is_ignored() -> None:
    body = ".subckt kel a b k=1\nK1 a b k\nD1 a b 1\n.ends\n"
    for line in ("X1 top 0 kel params: k=3", "X1 top 0 kel PARAMS: k=3", "X1 top 0 kel k=3"):
        net = parse_netlist(body + line + "\nM1 top 1\nF1 top 0 1\n")
        assert net.element("X1.K1").value == 3


def test_param_chain_depth_is_the_documented_one() -> None:
    def chain(n: int) -> str:  # p1={p2}, ..., p(n-1)={pn}, pn=1: n names resolved at once
        params = [f".param p{i}={{p{i + 1}}}" for i in range(1, n)] + [f".param p{n}=1"]
        return "\n".join([*params, "K1 a 0 p1", "D1 a 0 1", "F1 a 0 1"])

    assert parse_netlist(chain(50)).numeric().element("K1").value == 1
    with pytest.raises(vc.NetlistError, match="more than 50 other parameters"):
        parse_netlist(chain(51))
    # defined in order, a chain of any length is resolved one step at a time
    forward = [".param p0=1"] + [f".param p{i}={{p{i - 1}}}" for i in range(1, 200)]
    net = parse_netlist("\n".join([*forward, "K1 a 0 p199", "D1 a 0 1", "F1 a 0 1"]))
    assert net.numeric().element("K1").value == 1


def test_include_nesting_is_the_documented_one(tmp_path: Path) -> None:
    def nest(n: int) -> Path:
        folder = tmp_path / f"n{n}"
        folder.mkdir()
        for i in range(n):
            (folder / f"f{i}.net").write_text(f".include f{i + 1}.net\n")
        (folder / f"f{n}.net").write_text("M1 a 1\nF1 a 0 1\n")
        return folder / "f0.net"

    assert len(vc.read_netlist(nest(50)).elements) == 2
    with pytest.raises(vc.NetlistError, match="more than 50 files deep"):
        vc.read_netlist(nest(52))


def test_unicode_spaces_separate_fields_as_documented() -> None:
    plain = parse_netlist("M1 a 1\nK1 a 0 {2*k}\nF1 a 0 1\n.param k=2")
    for space in ("\u00a0", "\u2009", "\u3000"):
        text = f"M1{space}a 1\nK1 a{space}0 {{2*{space}k}}\nF1 a 0 1\n.param{space}k=2"
        net = parse_netlist(text)
        assert [(e.name, e.nodes, e.value) for e in net.elements] == \
            [(e.name, e.nodes, e.value) for e in plain.elements]


def test_ragged_input_csv_rows(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    net = write(tmp_path, "rc.net", RC)
    ragged = write(tmp_path, "ragged.csv", "t,load\n0,0\n1,1,5\n2,2\n3,3,7,8\n")
    status, out, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "3", "--dt", "1",
                             "--input-csv", f"F1={ragged}"], capsys)
    assert status == 0, err
    t, x = np.loadtxt(out.splitlines(), delimiter=",", skiprows=1).T
    # u = t (extra cells ignored): x' = t - x, x(0) = 0 -> x = t - 1 + exp(-t)
    assert np.allclose(x, t - 1 + np.exp(-t), rtol=1e-10, atol=1e-12)
    for bad, line in (("t,load\n0,0\n1\n2,2\n", 3), ("t,load\n0,0\n1,,5\n2,2\n", 3)):
        path = write(tmp_path, "bad.csv", bad)
        status, _, err = call(["simulate", str(net), "--to", "x(a)", "--t-end", "2",
                               "--input-csv", f"F1={path}"], capsys)
        refused(status, err, f"{path}:{line}: error:")


def test_grid_limit_is_exact() -> None:
    from ve_circuits.errors import ResourceError
    from ve_circuits.timedomain import waveforms as wf
    from ve_circuits.timedomain.gridsize import MAX_GRID_POINTS, check_grid

    step = wf.Step(1.0)
    assert check_grid(1.0, 1.0 / (MAX_GRID_POINTS - 3), [step]) <= MAX_GRID_POINTS
    with pytest.raises(ResourceError, match="the limit is 5e\\+07"):
        check_grid(1.0, 1.0 / MAX_GRID_POINTS, [step])


def test_spread_limit_is_exact() -> None:
    from ve_circuits.analysis.health import MAX_SPREAD, check_numerical_health
    from ve_circuits.errors import NumericalError

    B = np.array([[1.0], [0.0]])
    check_numerical_health(np.array([[0.0, -1.0], [1 / MAX_SPREAD, 0.0]]), B)
    with pytest.raises(NumericalError, match="condition number"):
        check_numerical_health(np.array([[0.0, -1.0], [0.5 / MAX_SPREAD, 0.0]]), B)


def test_simulate_param_applies_once(capsys: pytest.CaptureFixture[str]) -> None:
    """'simulate --param k=2' failed with an internal KeyError (the value was applied twice)."""
    from scipy.integrate import solve_ivp

    kelvin = str(Path(__file__).resolve().parents[2] / "netlists" / "kelvin.net")
    status, out, err = call(["simulate", kelvin, "--to", "x(top)", "--t-end", "3", "--dt",
                             "0.5", "--param", "k=2"], capsys)
    assert status == 0, err
    t, x = np.loadtxt(out.splitlines(), delimiter=",", skiprows=1).T
    m, k, k0, c0, w0 = 1.0, 2.0, 4.0, 0.2, 10.0  # kelvin.net with k = 2

    def rhs(_t: float, y: np.ndarray) -> list[float]:  # hand-written equations
        x_top, v_top, x_mid = y
        spring = k * (x_top - x_mid)
        return [v_top, (w0 - spring) / m, (spring - k0 * x_mid) / c0]

    ref = solve_ivp(rhs, (0, 3), [0, 0, 0], t_eval=t, rtol=1e-11, atol=1e-12, method="Radau")
    assert np.allclose(x, ref.y[0], rtol=1e-7, atol=1e-9)
    status, _, err = call(["simulate", kelvin, "--to", "x(top)", "--t-end", "3", "--param",
                           "q=2"], capsys)
    refused(status, err, "no parameter 'q'")
