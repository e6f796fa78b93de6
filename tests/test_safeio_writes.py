"""Every file ve_circuits writes goes through the one writer (ve_circuits.safeio) and
keeps its promises (docs/errors.md, "Files"): the user's normal mode, symlinks written
through, the format the name says, ``-`` for stdout, no clobbering even by a concurrent
writer, names up to the file system's limit, no temporary file after SIGTERM or SIGHUP,
``cannot write PATH: reason`` (exit 2) for a folder, a read-only folder or a name too long.

The writer is tested directly; the command line in a child process, for every command
option that writes a file.  Expected file contents are read back (a CSV's rows, an SVG's
XML header, a PNG's signature), never compared with a run of the code itself.
"""

from __future__ import annotations

import errno
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ve_circuits import safeio
from ve_circuits.errors import OutputFileError
from ve_circuits.safeio import check_target, final_plot_path, write_atomic

ROOT = Path(__file__).resolve().parents[1]
RODS = str(ROOT / "netlists/data/rods/taper_86.toml")
CARD = str(ROOT / "netlists/data/cards/rodstring_20seg.csv")
CARD_RODS = str(ROOT / "netlists/data/rods/rodstring_20seg.toml")
KELVIN = str(ROOT / "netlists/kelvin.net")
KELVIN_CARD = str(ROOT / "netlists/data/cards/kelvin_known.csv")
DMA = str(ROOT / "netlists/materials/dma_sls.csv")
RC = "K1 a 0 1\nD1 a 0 1\nF1 a 0 1\n"  # x(t) = 1 - exp(-t) under a unit force
SWEEPS = str(ROOT / "tests/data/pyvisco/time_raw.csv")
WELL = str(ROOT / "netlists/data/wells/example_unit.toml")
UNIT_CARD = str(ROOT / "netlists/data/cards/unit_example.csv")
LOAD = str(ROOT / "netlists/data/polished_rod_load.csv")
ENV = {**os.environ, "MPLBACKEND": "Agg"}
PNG = b"\x89PNG\r\n\x1a\n"


def _drop_dac_override() -> None:
    """In a child of root: give up the capabilities that ignore file modes
    (CAP_DAC_OVERRIDE 1, CAP_DAC_READ_SEARCH 2) from the bounding set, so that after exec
    a read-only folder is read-only to it too (PR_CAPBSET_DROP = 24)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (1, 2):
        if libc.prctl(24, cap, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def cli(args: list[str], *, umask: int | None = None, modes_hold: bool = False,
        timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """The real command line in a child (with its own umask; ``modes_hold``: without
    root's power to write into a read-only folder)."""
    def setup() -> None:
        if umask is not None:
            os.umask(umask)
        if modes_hold and os.geteuid() == 0:
            _drop_dac_override()

    return subprocess.run([sys.executable, "-m", "ve_circuits", *args], capture_output=True,
                          text=True, timeout=timeout, env=ENV, check=False,
                          preexec_fn=setup if umask is not None or modes_hold else None)


def refused(done: subprocess.CompletedProcess[str], *texts: str) -> None:
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr and "internal error" not in done.stderr, done.stderr
    for text in texts:
        assert text in done.stderr, done.stderr


# Every command option that writes a file: (name, argv with OUT for the file, plot?).
WRITERS = [
    ("analog -o", ["analog", "{net}", "--analogy", "force-voltage", "-o", "OUT"], False),
    ("spice -o", ["spice", "{net}", "--analogy", "force-voltage", "--t-end", "1", "--dt",
                  "0.1", "-o", "OUT"], False),
    ("simulate --csv", ["simulate", "{net}", "--to", "x(a)", "--t-end", "1", "--dt", "0.1",
                        "--csv", "OUT"], False),
    ("simulate --plot", ["simulate", "{net}", "--to", "x(a)", "--t-end", "1", "--dt", "0.1",
                         "--plot", "OUT"], True),
    ("fit --table", ["fit", KELVIN, "--card", KELVIN_CARD, "--table", "OUT"], False),
    ("fit --plot", ["fit", KELVIN, "--card", KELVIN_CARD, "--plot", "OUT"], True),
    ("rodstring -o", ["rodstring", RODS, "--segments", "5", "--damping", "viscous:c=0.3",
                      "-o", "OUT"], False),
    ("downhole --csv", ["downhole", CARD, "--rods", CARD_RODS, "--damping", "viscous:c=0.4",
                        "--csv", "OUT"], False),
    ("downhole --plot", ["downhole", CARD, "--rods", CARD_RODS, "--damping", "viscous:c=0.4",
                         "--plot", "OUT"], True),
    ("fit-rods --plot", ["fit-rods", CARD, "--rods", CARD_RODS, "--plot", "OUT"], True),
    ("draw -o", ["draw", "{net}", "-o", "OUT"], True),
    ("material -o", ["material", "{net}", "--port", "a,0", "-o", "OUT"], False),
    ("material --plot", ["material", "{net}", "--port", "a,0", "--plot", "OUT"], True),
    ("fit-material -o", ["fit-material", DMA, "--model", "zener", "-o", "OUT"], False),
    ("fit-material --plot", ["fit-material", DMA, "--model", "zener", "--plot", "OUT"], True),
    ("predict --plot", ["predict", "--steps", "200", "--plot", "OUT"], True),
    ("master-curve --out", ["master-curve", SWEEPS, "--tref", "2.5", "--out", "OUT"], False),
    ("master-curve --plot", ["master-curve", SWEEPS, "--tref", "2.5", "--plot", "OUT"], True),
    ("master-curve -o", ["master-curve", SWEEPS, "--tref", "2.5", "-o", "OUT"], False),
    ("analyze --csv", ["analyze", UNIT_CARD, "--well", WELL, "--csv", "OUT"], False),
    ("analyze --plot", ["analyze", UNIT_CARD, "--well", WELL, "--plot", "OUT"], True),
    ("torque --csv", ["torque", UNIT_CARD, "--well", WELL, "--csv", "OUT"], False),
    ("torque --plot", ["torque", UNIT_CARD, "--well", WELL, "--plot", "OUT"], True),
    ("design --csv", ["design", WELL, "--spm", "8", "--stroke", "86", "--plunger", "1.75",
                      "--csv", "OUT"], False),
    ("design --plot", ["design", WELL, "--spm", "8", "--stroke", "86", "--plunger", "1.75",
                       "--plot", "OUT"], True),
    ("bode --csv", ["bode", "{net}", "--from", "F1", "--to", "x(a)", "--csv", "OUT"], False),
    ("bode --plot", ["bode", "{net}", "--from", "F1", "--to", "x(a)", "--plot", "OUT"], True),
    ("pzmap --csv", ["pzmap", "{net}", "--from", "F1", "--to", "x(a)", "--csv", "OUT"], False),
    ("pzmap --plot", ["pzmap", "{net}", "--from", "F1", "--to", "x(a)", "--plot", "OUT"], True),
    ("loop --csv", ["loop", KELVIN, "--to", "x(top)", "--input-csv", f"F1={LOAD}", "--csv",
                    "OUT"], False),
    ("loop --plot", ["loop", KELVIN, "--to", "x(top)", "--input-csv", f"F1={LOAD}", "--plot",
                     "OUT"], True),
    ("phase --csv", ["phase", "{net}", "--node", "a", "--t-end", "1", "--csv", "OUT"], False),
    ("phase --plot", ["phase", "{net}", "--node", "a", "--t-end", "1", "--plot", "OUT"], True),
]
IDS = [name for name, _, _ in WRITERS]


def argv(template: list[str], out: str | Path, net: Path) -> list[str]:
    return [str(out) if a == "OUT" else a.replace("{net}", str(net)) for a in template]


@pytest.fixture
def net(tmp_path: Path) -> Path:
    path = tmp_path / "rc.net"
    path.write_text(RC, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- the writer


@pytest.mark.parametrize("mask", [0o022, 0o077])
def test_a_new_file_gets_0666_less_the_umask(tmp_path, mask):
    old = os.umask(mask)
    try:
        path = write_atomic(tmp_path / "a.txt", "one\n", force=False)
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask  # not mkstemp's 0600


def test_a_replaced_file_keeps_its_mode(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old\n")
    path.chmod(0o640)
    write_atomic(path, "new\n", force=True)
    assert path.read_text() == "new\n" and stat.S_IMODE(path.stat().st_mode) == 0o640


def test_a_symlink_is_written_through(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    with pytest.raises(OutputFileError, match="exists; not overwriting"):
        write_atomic(link, "new\n", force=False)
    write_atomic(link, "new\n", force=True)
    assert link.is_symlink() and real.read_text() == "new\n"
    dangling = tmp_path / "dangling.csv"
    dangling.symlink_to(tmp_path / "later.csv")
    write_atomic(dangling, "made\n", force=False)
    assert dangling.is_symlink() and (tmp_path / "later.csv").read_text() == "made\n"


def _racing(target: Path, text: str):
    """Data for write_atomic that lets another writer finish first, in the middle."""
    def write(handle) -> None:
        target.write_text("the other writer's complete file\n")
        handle.write(text.encode())
    return write


def test_no_clobber_holds_when_another_writer_wins_the_race(tmp_path):
    # the target is free when the write starts and taken before it ends: a check then a
    # rename would replace the other file; create-exclusive refuses
    target = tmp_path / "out.csv"
    with pytest.raises(OutputFileError, match="exists; not overwriting"):
        write_atomic(target, _racing(target, "mine\n"), force=False)
    assert target.read_text() == "the other writer's complete file\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]  # no .part left


def test_no_clobber_holds_without_hard_links(tmp_path, monkeypatch):
    def no_links(src, dst):
        raise OSError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(safeio.os, "link", no_links)
    target = tmp_path / "out.csv"
    write_atomic(target, "first\n", force=False)  # the O_EXCL way
    assert target.read_text() == "first\n"
    other = tmp_path / "other.csv"
    with pytest.raises(OutputFileError, match="exists; not overwriting"):
        write_atomic(other, _racing(other, "mine\n"), force=False)
    assert other.read_text() == "the other writer's complete file\n"


def test_names_up_to_the_limit_work_and_longer_ones_are_refused(tmp_path):
    limit = os.pathconf(tmp_path, "PC_NAME_MAX")
    longest = tmp_path / ("n" * (limit - 4) + ".csv")
    assert write_atomic(longest, "ok\n", force=False).read_text() == "ok\n"
    for length in (241, 250):
        write_atomic(tmp_path / ("m" * (length - 4) + ".csv"), "ok\n", force=False)
    with pytest.raises(OutputFileError, match=f"file name is {limit + 1} bytes long, the "
                       f"file system allows {limit}"):
        write_atomic(tmp_path / ("n" * (limit - 3) + ".csv"), "no\n", force=False)


def test_a_folder_or_a_missing_folder_is_cannot_write(tmp_path):
    with pytest.raises(OutputFileError, match=f"cannot write {tmp_path}: it is a folder"):
        write_atomic(tmp_path, "x", force=True)
    with pytest.raises(OutputFileError, match=r"cannot write .*/nope/a\.csv: No such file"):
        check_target(tmp_path / "nope" / "a.csv", force=False)


def test_a_failed_write_leaves_no_temporary_file(tmp_path):
    def boom(handle) -> None:
        handle.write(b"partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomic(tmp_path / "a.csv", boom, force=False)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("name", "written"), [
    ("card", "card.png"), ("card.svg", "card.svg"), ("card.PDF", "card.PDF")])
def test_plot_names(name, written):
    assert final_plot_path(name).name == written


def test_an_unknown_plot_extension_names_the_accepted_ones():
    with pytest.raises(OutputFileError, match=r"'\.xyz' is not a plot format \(use one of "
                       r"\.png, \.svg, \.pdf"):
        final_plot_path("card.xyz")


def test_save_plot_writes_the_format_the_name_says(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure()
    fig.add_subplot().plot([0, 1], [1, 0])
    assert safeio.save_plot(fig, tmp_path / "a.svg", force=False).read_bytes().startswith(
        b"<?xml")
    assert safeio.save_plot(fig, tmp_path / "b", force=False).read_bytes().startswith(PNG)
    assert (tmp_path / "b.png").exists() and not (tmp_path / "b").exists()
    assert safeio.save_plot(fig, tmp_path / "c.pdf", force=False).read_bytes().startswith(
        b"%PDF")


# --------------------------------------------------------------------------- every command


def _family(folder: Path, outs: dict[str, Path], program: str, *, modes_hold: bool = False
            ) -> dict[str, subprocess.CompletedProcess[str]]:
    """Every writer of ``outs`` (its name -> the file it is to write) in one child
    (``program``: the ``batch_program`` fixture)."""
    import json

    net = folder / "rc.net"
    net.write_text(RC, encoding="utf-8")
    templates = {name: template for name, template, _ in WRITERS}
    cases = [argv(templates[name], out, net) for name, out in outs.items()]
    done = subprocess.run([sys.executable, "-c", program, json.dumps(cases)],
                          capture_output=True, text=True, timeout=300, env=ENV, check=False,
                          preexec_fn=_drop_dac_override if modes_hold and os.geteuid() == 0
                          else None)
    assert done.returncode == 0, done.stderr[-3000:]
    return {name: subprocess.CompletedProcess(case, status, "", err) for name, case,
            (status, _, err) in zip(outs, cases, json.loads(done.stdout), strict=True)}


def _outputs(family: str, folder: Path) -> dict[str, Path]:
    """The file each writer is asked to write in ``family``, its folders made."""
    plots = {name: plot for name, _, plot in WRITERS}
    if family == "folder":
        outs = {name: folder / (f"folder{i}.png" if plots[name] else f"folder{i}")
                for i, name in enumerate(IDS)}
        for out in outs.values():
            out.mkdir()
        return outs
    if family == "too long":
        return {name: folder / ("x" * 300 + (".png" if plots[name] else ".txt"))
                for name in IDS}
    if family == "read-only":
        outs = {}
        for i, name in enumerate(IDS):
            locked = folder / f"locked{i}"
            locked.mkdir(mode=0o555)
            outs[name] = locked / ("out.png" if plots[name] else "out.txt")
        return outs
    return {name: folder / f"card{i}.xyz" for i, name in enumerate(IDS) if plots[name]}


@pytest.fixture(scope="module")
def refusals(tmp_path_factory, batch_program):
    """``refusals(family)``: (outputs, results) of every writer's refusal of one kind of
    output, run in one child the first time a test of the family asks (a process a writer
    spent ~0.2-0.5 s starting for a 1 ms refusal); each writer is still its own test with
    its own file."""
    done: dict[str, tuple] = {}

    def get(family: str):
        if family not in done:
            folder = tmp_path_factory.mktemp(family.replace(" ", "-"))
            outs = _outputs(family, folder)
            done[family] = outs, _family(folder, outs, batch_program,
                                         modes_hold=family == "read-only")
        return done[family]

    return get


@pytest.mark.parametrize("name", IDS)
def test_every_writer_refuses_a_folder(refusals, name):
    outs, done = refusals("folder")
    refused(done[name], f"cannot write {outs[name]}", "folder")


@pytest.mark.parametrize("name", IDS)
def test_every_writer_refuses_a_name_too_long(refusals, name):
    _, done = refusals("too long")
    refused(done[name], "cannot write", "bytes long, the file system allows")


@pytest.mark.parametrize("name", IDS)
def test_every_writer_refuses_a_read_only_folder(refusals, name):
    outs, done = refusals("read-only")
    refused(done[name], f"cannot write {outs[name]}", "not writable")
    assert list(outs[name].parent.iterdir()) == []


@pytest.mark.parametrize("name", [n for n, _, p in WRITERS if p])
def test_every_plot_refuses_an_unknown_extension(refusals, name):
    outs, done = refusals("unknown extension")
    refused(done[name], "'.xyz' is not a plot format", ".png, .svg")
    assert not outs[name].exists()


@pytest.mark.parametrize("mask", [0o022, 0o077])
@pytest.mark.parametrize("template", [WRITERS[6][1], WRITERS[10][1]], ids=["text", "plot"])
@pytest.mark.slow
def test_the_command_line_writes_with_the_users_umask(tmp_path, net, mask, template):
    out = tmp_path / ("out.svg" if template[0] == "draw" else "out.net")
    done = cli(argv(template, out, net), umask=mask)
    assert done.returncode == 0, done.stderr
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~mask


@pytest.mark.slow
def test_the_command_line_writes_through_a_symlink(tmp_path, net):
    real = tmp_path / "real.net"
    real.write_text("old\n")
    link = tmp_path / "link.net"
    link.symlink_to(real)
    refused(cli(argv(WRITERS[6][1], link, net)), f"{link} exists")
    done = cli([*argv(WRITERS[6][1], link, net), "--force"])
    assert done.returncode == 0, done.stderr
    assert link.is_symlink() and ".subckt" in real.read_text().lower()


@pytest.mark.slow
def test_a_plot_is_written_in_the_format_its_name_says(tmp_path, net):
    svg = tmp_path / "x.svg"
    assert cli(argv(WRITERS[3][1], svg, net)).returncode == 0
    assert svg.read_bytes().startswith(b"<?xml") and b"<svg" in svg.read_bytes()[:400]
    bare = tmp_path / "card"
    done = cli(argv(WRITERS[3][1], bare, net))
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "card.png").read_bytes().startswith(PNG) and not bare.exists()
    assert f"wrote {bare}.png" in done.stderr  # the real name


def test_a_csv_to_stdout(net):
    done = cli(argv(WRITERS[2][1], "-", net))
    assert done.returncode == 0, done.stderr
    rows = done.stdout.splitlines()
    assert rows[0].startswith("t,") and len(rows) == 12  # t = 0, 0.1, ..., 1
    dh = cli(argv(WRITERS[7][1], "-", net))
    assert dh.returncode == 0, dh.stderr
    csv_rows = [r for r in dh.stdout.splitlines() if not r.startswith("#")]
    assert csv_rows[0].startswith("t,") and all(r.count(",") == csv_rows[0].count(",")
                                                for r in csv_rows)  # the CSV alone
    assert "method" in dh.stderr and "method" not in dh.stdout  # the report on stderr


def test_a_plot_to_stdout_is_refused(net):
    refused(cli(argv(WRITERS[3][1], "-", net)), "cannot write a plot to stdout")


@pytest.mark.parametrize("options", [["--csv", "SAME", "--plot", "SAME"],
                                     ["--csv", "SAME", "--plot", "SAME", "--force"]])
def test_the_same_file_twice_is_refused(tmp_path, net, options):
    same = str(tmp_path / "same.png")
    for base in (WRITERS[2][1][:-2], WRITERS[7][1][:-2]):
        done = cli(argv(base, "", net) + [same if o == "SAME" else o for o in options])
        refused(done, "both name", same)
    assert not Path(same).exists()


@pytest.mark.slow
def test_two_concurrent_writers_one_wins(tmp_path, net):
    out = tmp_path / "rods.net"
    command = [sys.executable, "-m", "ve_circuits", *argv(WRITERS[6][1], out, net)]
    children = [subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 env=ENV) for _ in range(4)]
    codes = sorted(child.wait(timeout=120) for child in children)
    errors = [child.stderr.read().decode() for child in children]
    assert codes == [0, 2, 2, 2], errors
    assert all("Traceback" not in e for e in errors)
    assert out.read_text().rstrip().lower().endswith(".ends")  # one complete file
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")] == []


#: The command line with its first fsync held: it says so (a file ``in-fsync`` in the folder
#: ``$HANDSHAKE``) and then waits, 60 s at most, for the test's file ``go`` there, which the
#: test writes only after it has sent its signal: the signal comes mid-write, between the
#: temporary file's write and its fsync, and nobody sleeps longer than the handshake takes.
_SLOW_FSYNC = """
import os, sys, time
real = os.fsync
folder = os.environ["HANDSHAKE"]
def held(fd):
    if not os.path.exists(os.path.join(folder, "go")):
        open(os.path.join(folder, "in-fsync"), "w").close()
        deadline = time.monotonic() + 60
        while not os.path.exists(os.path.join(folder, "go")) and time.monotonic() < deadline:
            time.sleep(0.01)
    real(fd)
os.fsync = held
from ve_circuits.cli.app import main
sys.exit(main(sys.argv[1:]))
"""


def _held_writer(argv: list[str], target: Path, handshake: Path, signum: int,
                 disposition) -> subprocess.Popen:
    """The command line of ``argv`` with its first fsync held (:data:`_SLOW_FSYNC`),
    ``signum`` at ``disposition`` in it; returned once it is inside that fsync, its
    temporary file beside ``target``."""
    child = subprocess.Popen([sys.executable, "-c", _SLOW_FSYNC, *argv],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             env={**ENV, "HANDSHAKE": str(handshake)},
                             preexec_fn=lambda: signal.signal(signum, disposition))
    deadline = time.monotonic() + 120
    while child.poll() is None and time.monotonic() < deadline:
        if (handshake / "in-fsync").exists():
            break  # written, waiting in fsync
        time.sleep(0.01)
    assert child.poll() is None, "the child ended before the write"
    assert (handshake / "in-fsync").exists(), "the child did not reach the write in 120 s"
    assert [p for p in target.parent.iterdir() if p.name.endswith(".part")]  # mid-write
    return child


#: One writer of every command that writes a file, under SIGTERM (SIGHUP too for the first).
SIGNALLED = ["rodstring -o", "simulate --plot", "master-curve --out", "bode --csv",
             "torque --csv", "analog -o", "spice -o", "fit --table", "downhole --csv",
             "fit-rods --plot", "draw -o", "material -o", "fit-material -o", "predict --plot",
             "analyze --csv", "design --csv", "pzmap --csv", "loop --csv", "phase --csv"]


@pytest.mark.parametrize(("name", "signum"), [
    *[(n, signal.SIGTERM) for n in SIGNALLED],
    *[(n, signal.SIGHUP) for n in SIGNALLED[:5]]],
    ids=[*[f"{n}-TERM" for n in SIGNALLED], *[f"{n}-HUP" for n in SIGNALLED[:5]]])
def test_a_signal_mid_write_leaves_no_temporary_file(tmp_path, tmp_path_factory, net, signum,
                                                      name):
    index = IDS.index(name)
    out = tmp_path / ("out.png" if WRITERS[index][2] else "out.net")
    # the signal as a terminal delivers it: a suite run under nohup (or from a background
    # job) passes SIGHUP ignored to its children, and the command line rightly keeps an
    # ignored signal ignored
    handshake = tmp_path_factory.mktemp("handshake")
    child = _held_writer(argv(WRITERS[index][1], out, net), out, handshake, signum,
                         signal.SIG_DFL)
    child.send_signal(signum)
    (handshake / "go").touch()  # after the signal: were it lost, the write would go on
    _, err = child.communicate(timeout=60)
    assert child.returncode == 128 + signum, err
    assert b"Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rc.net"]  # no .part, no out


# --------------------------------------------------------------------------- one writer

#: Writes that are not a user's file: a deck in a private temporary folder for ngspice.
_SCRATCH = {"analog/spice.py": 1, "analog/hydraulic.py": 1, "analog/behavioural.py": 1}


def _writes(tree) -> list[tuple[int, str]]:
    """Calls that write a file: os.replace/rename/link, mkstemp, savefig, write_text,
    write_bytes, open(..., 'w'/'a'/'x')."""
    import ast

    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
        owner = getattr(getattr(func, "value", None), "id", None)
        mode = next((a.value for a in node.args[1:2] if isinstance(a, ast.Constant)), "")
        if (name in ("replace", "rename", "link") and owner == "os") or name in (
                "mkstemp", "savefig", "write_text", "write_bytes"):
            found.append((node.lineno, name))
        elif name == "open" and isinstance(mode, str) and set(mode) & set("wax"):
            found.append((node.lineno, f"open {mode!r}"))
    return found


@pytest.mark.slow
def test_only_the_one_writer_writes_files():
    import ast

    package = Path(safeio.__file__).parent
    seen: dict[str, int] = {}
    for path in sorted(package.rglob("*.py")):
        rel = str(path.relative_to(package))
        writes = _writes(ast.parse(path.read_text(encoding="utf-8")))
        if writes and rel != "safeio.py":
            seen[rel] = len(writes)
    assert seen == _SCRATCH


def test_the_scan_finds_a_writer():
    import ast

    tree = ast.parse("import os\nos.replace(a, b)\nfig.savefig(p)\nopen(p, 'w')\n"
                     "Path(p).write_text(t)\ns.replace('a', 'b')\nopen(p)\n")
    assert [n for _, n in _writes(tree)] == ["replace", "savefig", "open 'w'", "write_text"]


def test_every_writer_refuses_to_replace_through_a_symlink_without_force(tmp_path, net,
                                                                          batch_program):
    # one child for all the writers (main(argv) each): the link's target exists, so each
    # must stop before any work with "LINK exists" and leave the target as it was
    import json

    cases = []
    for i, (_, template, plot) in enumerate(WRITERS):
        real = tmp_path / f"real{i}{'.png' if plot else '.txt'}"
        real.write_text("old\n")
        link = tmp_path / f"link{i}{'.png' if plot else '.txt'}"
        link.symlink_to(real)
        cases.append(argv(template, link, net))
    done = subprocess.run([sys.executable, "-c", batch_program, json.dumps(cases)],
                          capture_output=True, text=True, timeout=120, env=ENV, check=True)
    for (name, _, plot), (status, _, err), i in zip(WRITERS, json.loads(done.stdout),
                                                 range(len(WRITERS)), strict=True):
        link = tmp_path / f"link{i}{'.png' if plot else '.txt'}"
        assert status == 2 and f"{link} exists" in err and "Traceback" not in err, (name, err)
        assert link.is_symlink() and link.read_text() == "old\n", name


@pytest.mark.parametrize("command", [["demo", "--figures"], ["examples"]], ids=["demo", "examples"])
def test_the_folder_writers_refuse_a_file_or_a_read_only_folder_before_any_work(tmp_path,
                                                                               command):
    afile = tmp_path / "afile"
    afile.write_text("mine\n")
    done = cli([*command, str(afile)])
    refused(done, str(afile), "not a folder")
    assert done.stdout == "" and afile.read_text() == "mine\n"  # demo printed nothing first
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    done = cli([*command, str(locked)], modes_hold=True)
    refused(done, str(locked))
    assert done.stdout == "" and list(locked.iterdir()) == []


def test_an_ignored_sighup_stays_ignored_and_the_write_finishes(tmp_path, tmp_path_factory,
                                                                net):
    # under nohup SIGHUP arrives ignored: the command line must not turn it into an exit
    index = IDS.index("rodstring -o")
    out = tmp_path / "out.net"
    handshake = tmp_path_factory.mktemp("handshake")
    child = _held_writer(argv(WRITERS[index][1], out, net), out, handshake, signal.SIGHUP,
                         signal.SIG_IGN)
    child.send_signal(signal.SIGHUP)
    (handshake / "go").touch()  # only now may the held fsync return: the signal came mid-write
    _, err = child.communicate(timeout=60)
    assert child.returncode == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.net", "rc.net"]
