"""The generic hostile families (empty, binary, NaN/inf, 1e+-300, a wrong unit, a huge size)
through the commands the older hostile files did not reach: the card readers (`analyze`,
`torque`, `fit`), the well readers (`design`, `analyze --well`, `torque --well`, `predict
--rods/--unit`), the course commands (`bode`, `pzmap`, `phase`, `loop`), `simulate --units`,
and the readers of a netlist behind `equivalent`.  Each family of a command runs in one capped
child (``cli_batch``): the interpreter is paid once.  The output families (a folder, a symlink,
a read-only folder, SIGTERM mid-write) are in tests/test_safeio_writes.py (``WRITERS``).

"Huge" is a sparse file one byte over the 64 MiB input cap (``safeio.MAX_INPUT_BYTES``): it
must be refused from its ``stat``, before a byte is read.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WELL = ROOT / "netlists" / "data" / "wells" / "example_unit.toml"
RODS = ROOT / "netlists" / "data" / "rods" / "taper_86.toml"
CARD = ROOT / "netlists" / "data" / "cards" / "unit_example.csv"
KELVIN = ROOT / "netlists" / "kelvin.net"
HUGE = 64 * 2**20 + 1


def _huge(path: Path) -> Path:
    with open(path, "wb") as handle:
        handle.truncate(HUGE)  # sparse: no disk is used, the size is what stat says
    return path


def _card(value: str | None = None, unit: str = "lbf") -> str:
    """The example card with its fourth sample's load replaced by ``value``."""
    lines = CARD.read_text(encoding="utf-8").splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("t,"))
    if value is not None:
        t, x, _ = lines[head + 4].split(",")
        lines[head + 4] = f"{t},{x},{value}"
    return "\n".join(lines).replace("load=lbf", f"load={unit}") + "\n"


CARD_FAMILIES = {
    "empty": ("", "not a card"),
    "binary": (bytes(range(256)) * 8, "not UTF-8"),
    "nan": (_card("nan"), "nan"),
    "inf": (_card("inf"), "inf"),
    "1e300": (_card("1e300"), "1e300"),
    "wrong unit": (_card(unit="furlong"), "furlong"),
}
CARD_READERS = {
    "analyze": lambda f: ["analyze", f, "--well", WELL],
    "torque": lambda f: ["torque", f, "--well", WELL],
    "fit": lambda f: ["fit", KELVIN, "--card", f],
}


def _families(cli_batch, put, h, readers, families, ext, huge_says):
    """Every reader on every family in one capped child (the start-up paid once)."""
    names = sorted(families)
    files = [put(f"f{i}.{ext}", families[n][0]).name for i, n in enumerate(names)]
    files.append(_huge(put(f"huge.{ext}", "")).name)
    says = [families[n][1] for n in names] + [huge_says]
    cases = [(c, n, f, s) for c in sorted(readers)
             for n, f, s in zip([*names, "huge"], files, says, strict=True)]
    done = cli_batch([readers[c](f) for c, _, f, _ in cases])
    for (command, name, file, message), answer in zip(cases, done, strict=True):
        h.refused(answer, file)
        if message:
            assert message.lower() in answer.err.lower(), (command, name, answer.err[-800:])


@pytest.mark.parametrize("command", sorted(CARD_READERS))
def test_card_readers_refuse_the_families(command, cli_batch, put, h):
    _families(cli_batch, put, h, {command: CARD_READERS[command]}, CARD_FAMILIES, "csv",
              "larger than")


@pytest.mark.parametrize("command", sorted(CARD_READERS))
def test_a_load_of_1e_minus_300_is_a_zero_load_not_a_fault(command, cli_batch, put, h):
    # 1e-300 lbf in one sample is a load of zero there: an answer (or a verdict), finite
    done = cli_batch([CARD_READERS[command](put("tiny.csv", _card("1e-300")).name)])[0]
    assert done.status in (0, 1), done.err[-2000:]
    assert "Traceback" not in done.err and "internal error" not in done.err
    h.finite_output(done)


def _well(old: str, new: str) -> str:
    text = WELL.read_text(encoding="utf-8").replace("../rods/taper_86.toml", str(RODS))
    assert old in text
    return text.replace(old, new)


WELL_FAMILIES = {
    "empty": ("", None),
    "binary": (bytes(range(256)) * 8, "not a text file"),
    "nan": (_well('"4500ft"', '"nanft"'), "nanft"),
    "1e300": (_well('"4500ft"', '"1e300ft"'), "1e+300 ft"),
    "1e-300": (_well('"4500ft"', '"1e-300ft"'), "depth"),
    "wrong unit": (_well('"4500ft"', '"4500furlong"'), "furlong"),
}
WELL_READERS = {
    "design": lambda f: ["design", f, "--spm", "8", "--stroke", "86", "--plunger", "1.75"],
    "analyze": lambda f: ["analyze", CARD, "--well", f],
    "torque": lambda f: ["torque", CARD, "--well", f],
    "predict --unit": lambda f: ["predict", "--unit", f, "--steps", "200"],
}


def test_well_readers_refuse_the_families(cli_batch, put, h):
    # ids kept in the text for the coverage matrix: [design] [analyze] [torque] [predict --unit]
    _families(cli_batch, put, h, WELL_READERS, WELL_FAMILIES, "toml", "limit is 1000000 bytes")


def test_design_counts_a_huge_sweep_before_it_runs(cli_batch, h):
    base = ["design", WELL, "--stroke", "64,86,100", "--plunger", "1.5,1.75"]
    many, too_many = cli_batch([[*base, "--spm", "1:1000:0.01"], [*base, "--spm", "1:40:0.1"]])
    h.refused(many, "--spm", "99901 values")
    h.refused(too_many, "2346", "--max-settings")  # 391 x 3 x 2 settings, counted first


def test_predict_refuses_a_bad_rods_file_of_every_family(cli_batch, put, h):
    files = [put("e.toml", "").name, put("b.toml", bytes(range(256)) * 8).name,
             _huge(put("huge.toml", "")).name]
    for file, done in zip(files, cli_batch([["predict", "--rods", f, "--steps", "200"]
                                            for f in files]), strict=True):
        h.refused(done, file)


NET = "M1 a 1\nK1 a 0 {k}\nD1 a 0 1\nF1 a 0 1\n"
NET_FAMILIES = {
    "empty": ("", "empty netlist"),
    "binary": (b"\x00\x01\x02K1 a 0 1\n", "binary"),
    "nan": (NET.format(k="nan"), "nan"),
    "inf": (NET.format(k="inf"), "inf"),
    "1e301": (NET.format(k="1e301"), "1e301"),
    "1e-301": (NET.format(k="1e-301"), "1e-301"),
    "wrong unit": (NET.format(k="4furlong"), "4furlong"),
}
NET_READERS = {
    "bode": ["--from", "F1", "--to", "x(a)"], "pzmap": ["--from", "F1", "--to", "x(a)"],
    "phase": ["--node", "a", "--t-end", "1"],
    "loop": ["--to", "x(a)", "--input-csv", "F1=load.csv"],
    "simulate --units": ["--t-end", "1", "--units", "klbf/in"],
    "equivalent": ["GKELVIN1"],
}
LOAD = "t [s],load [N]\n" + "".join(f"{i / 10},{(-1) ** i}\n" for i in range(11))


def _argv(command: str, file: str) -> list[str]:
    return [command.split()[0], file, *NET_READERS[command]]


@pytest.mark.parametrize("group", [("bode", "pzmap", "equivalent"),
                                   ("phase", "loop", "simulate --units")],
                         ids=["bode pzmap equivalent", "phase loop simulate --units"])
def test_course_and_other_netlist_readers_refuse_the_families(group, cli_batch, put, h):
    put("load.csv", LOAD)
    readers = {c: (lambda f, c=c: _argv(c, f)) for c in group}
    _families(cli_batch, put, h, readers, NET_FAMILIES, "net", "limit is 67108864 bytes")


@pytest.mark.parametrize("k", ["1e-300", "1e300"])
def test_pzmap_prints_no_pole_floating_point_lost(k, cli, put, h):
    # M s^2 + s + k: with k = 1e-300 the slow pole is -1e-300 (-k/c to first order);
    # np.roots of the polynomial printed it as 0 with exit 0.  The model's entries span
    # 1e300, beyond what floating point holds: refused like `tf --numeric` refuses it.
    done = cli("pzmap", put("m.net", NET.format(k=k)).name, "--from", "F1", "--to", "x(a)")
    h.refused(done, "span")
    assert "pole" not in done.out


def test_pzmap_still_gives_the_poles_of_a_plain_oscillator(cli, put):
    # M s^2 + k, M = 1, k = 4: poles +-2j exactly (hand algebra)
    done = cli("pzmap", put("m.net", "M1 a 1\nK1 a 0 4\nF1 a 0 1\n").name, "--from", "F1",
               "--to", "x(a)")
    assert done.status == 0, done.err
    poles = sorted(float(row.split(",")[3]) for row in done.out.splitlines()[1:]
                   if ",pole," in row)
    assert poles == pytest.approx([-2.0, 2.0], abs=1e-12)


def test_loop_refuses_a_bad_load_file_of_every_family(cli_batch, put, h):
    put("kv.net", "K1 a 0 4\nD1 a 0 1\nF1 a 0 1\n")
    loads = {"empty": "", "binary": bytes(range(256)) * 8,
             "nan": LOAD.replace(",-1\n", ",nan\n", 1),
             "wrong unit": LOAD.replace("[N]", "[furlong]")}
    files = [put(f"l{i}.csv", text).name for i, text in enumerate(loads.values())]
    files.append(_huge(put("huge.csv", "")).name)
    done = cli_batch([["loop", "kv.net", "--to", "x(a)", "--input-csv", f"F1={f}"]
                      for f in files])
    for file, answer in zip(files, done, strict=True):
        h.refused(answer, file)


@pytest.mark.parametrize("load", ["1e301", "1e-301", "1e308"])
def test_loop_under_a_load_beyond_1e300_answers_in_finite_numbers_or_refuses(load, cli, put, h):
    # a linear network under a load of 1e301 N moves 1e301/|k + jcw| m: finite, so printed;
    # a load whose response overflows is refused, never printed as inf
    put("kv.net", "K1 a 0 4\nD1 a 0 1\nF1 a 0 1\n")
    put("l.csv", LOAD.replace(",1\n", f",{load}\n", 1))
    done = cli("loop", "kv.net", "--to", "x(a)", "--input-csv", "F1=l.csv")
    assert done.status in (0, 2), done.err[-2000:]
    assert "Traceback" not in done.err and "internal error" not in done.err
    h.finite_output(done)


def test_a_course_sweep_over_its_count_is_refused(cli_batch, put, h):
    put("p.net", ".param k=4\nM1 a 1\nK1 a 0 k\nD1 a 0 1\nF1 a 0 1\n")
    done = cli_batch([[c, "p.net", "--from", "F1", "--to", "x(a)", "--sweep", "k=1:2:51"]
                      for c in ("bode", "pzmap")])
    for answer in done:
        h.refused(answer, "50")


def test_phase_refuses_a_huge_grid_before_it_runs(cli, put, h):
    done = cli("phase", put("m.net", NET.format(k=4)).name, "--node", "a", "--t-end", "1e6",
               "--dt", "1e-6")
    h.refused(done)
    assert "points" in done.err or "grid" in done.err, done.err


def test_examples_into_a_file_or_a_read_only_folder(cli_batch, put, tmp_path, h):
    put("afile", "x")
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    cases = [["examples", "afile"]]
    if os.geteuid() != 0:  # root writes into a read-only folder
        cases.append(["examples", "locked/ex"])
    for case, done in zip(cases, cli_batch(cases), strict=True):
        h.refused(done, case[1])
    assert list(locked.iterdir()) == []


SWEEPS = ROOT / "tests" / "data" / "pyvisco" / "time_raw.csv"
DATA_READERS = {
    "master-curve": lambda f: ["master-curve", f, "--tref", "20"],
    "fit-material": lambda f: ["fit-material", f, "--model", "zener"],
    "downhole": lambda f: ["downhole", f, "--rods", RODS, "--damping", "viscous:c=0.4"],
    "fit-rods": lambda f: ["fit-rods", f, "--rods", RODS, "--model", "viscous"],
    "rodstring": lambda f: ["rodstring", f, "--segments", "2", "--damping", "viscous:c=0.3"],
    "compare": lambda f: ["compare", KELVIN, f],
}


def test_every_data_reader_refuses_a_file_over_the_input_cap(cli_batch, put, h):
    # a sparse file one byte over 64 MiB: refused from its stat, before a byte is read
    huge = _huge(put("huge.csv", "")).name
    commands = sorted(DATA_READERS)
    for command, done in zip(commands, cli_batch([DATA_READERS[c](huge) for c in commands]),
                             strict=True):
        h.refused(done, huge)
        assert any(cap in done.err for cap in ("67108864 bytes", "1000000 bytes", "64 MiB")), (
            command, done.err)


def test_fit_material_counts_its_arms_before_the_fit(cli_batch, h):
    data = ROOT / "netlists" / "materials" / "relaxation_6decades.csv"
    over, beyond = cli_batch([["fit-material", data, "--model", "prony", "--arms", "201"],
                              ["fit-material", data, "--model", "prony", "--max-arms", "3000"]])
    h.refused(over, "201", "--max-arms")
    h.refused(beyond, "--max-arms")
