"""Hostile rods files and rodstring options (issue 19): every command that reads a rods
file (rodstring, downhole, fit-rods, predict --rods) answers a bad one with exit 2 naming
the file; nothing a user writes (a material, a name, a file name) becomes netlist syntax."""

from __future__ import annotations

import pytest

from ve_circuits.netlist.parser import parse_netlist

HEAD = 'units = "oilfield"\nfluid_sg = 1.0\n'
SECTION = '[[section]]\nsize = "1"\nlength = 1000\n'
DAMP = ["--damping", "viscous:c=0.1"]


def _command(kind: str, rods: str, h) -> list[str]:
    """The command line of each reader of a rods file."""
    return {
        "rodstring": ["rodstring", rods, "--segments", "2", *DAMP],
        "downhole": ["downhole", h.CARD, "--rods", rods, *DAMP],
        "fit-rods": ["fit-rods", h.CARD, "--rods", rods, "--model", "viscous"],
        "predict": ["predict", "--rods", rods, "--spm", "6", "--stroke", "100in"],
    }[kind]


BAD_RODS = {
    "empty": ("", "must say units"),
    "binary": (b"\x00\x01\xff" * 200, "not UTF-8"),
    "nested 5000 deep": (HEAD + "x = " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    "fluid_sg true": ('units = "oilfield"\nfluid_sg = true\n' + SECTION, "fluid_sg"),
    "fluid_sg nan": ('units = "oilfield"\nfluid_sg = nan\n' + SECTION, "fluid_sg"),
    "length inf": (HEAD + '[[section]]\nsize = "1"\nlength = inf\n', "length"),
    "length 1e300": (HEAD + '[[section]]\nsize = "1"\nlength = 1e300\n', "longer than any well"),
    "length 1e-300": (HEAD + '[[section]]\nsize = "1"\nlength = 1e-300\n', "shorter than"),
    "modulus 1e300": (HEAD + SECTION + "modulus = 1e300\n", "modulus"),
    "wrong unit system": ('units = "furlong"\nfluid_sg = 1\n' + SECTION, "units"),
    "diameter in metres as inches": (HEAD + "[[section]]\ndiameter = 0.022\nlength = 100\n",
                                     "not a sucker rod"),
    "3000 sections": (HEAD + SECTION * 3000, "budget"),
    "material with a newline": (HEAD + SECTION + 'material = "x\\nK99 top 0 1e9"\n'
                                "modulus = 30.5e6\ndensity = 490\n", "material"),
    "material a number": (HEAD + SECTION + "material = 5\n", "material"),
}


def test_rodstring_refuses_a_bad_rods_file(cli_batch, put, h):
    # every bad rods file in one child (the start-up paid once), each its own file
    cases = sorted(BAD_RODS)
    names = [put(f"bad-{i}.toml", BAD_RODS[case][0]).name for i, case in enumerate(cases)]
    runs = cli_batch([_command("rodstring", name, h) for name in names])
    for case, name, done in zip(cases, names, runs, strict=True):
        h.refused(done, name, BAD_RODS[case][1])
        assert "K99" not in done.out, case


# The same reader serves the other commands: a few cases each show it is the one used.
@pytest.mark.parametrize("case", ["nested 5000 deep", "material with a newline"])
def test_every_other_reader_refuses_a_bad_rods_file(case, cli_batch, put, h):
    content, message = BAD_RODS[case]
    rods = put("bad.toml", content)
    kinds = ["downhole", "fit-rods", "predict"]  # in one capped child, the start-up paid once
    for kind, done in zip(kinds, cli_batch([_command(k, rods.name, h) for k in kinds]),
                          strict=True):
        assert done.status == 2, (kind, done.err)
        h.refused(done, "bad.toml", message)


@pytest.mark.parametrize("name", ["a b", "", "x;y", ".end", "a\nK99 top 0 1e9", "*c"])
def test_a_subcircuit_name_the_netlist_cannot_hold_is_refused(name, cli, h):
    done = cli("rodstring", h.RODS, "--segments", "2", *DAMP, "--name", name)
    h.refused(done, "subcircuit name")
    assert ".subckt" not in done.out


def test_a_good_name_is_the_subcircuit_name(cli, h):
    done = cli("rodstring", h.RODS, "--segments", "2", *DAMP, "--name", "rods_86")
    assert done.status == 0, done.err
    assert ".subckt rods_86 top pump" in done.out


def test_a_file_name_with_a_newline_stays_a_comment(cli, put, h, tmp_path):
    # the rods file's name goes into the netlist's header comment
    rods = put("r\nK99 top 0 1e9.toml", HEAD + SECTION)
    done = cli("rodstring", rods.name, "--segments", "2", *DAMP)
    assert done.status == 0, done.err
    text = done.out + "X1 top bot rodstring\nK1 bot 0 1\nF1 top 0 1\n"
    names = [e.name for e in parse_netlist(text).elements]
    assert not any(n.endswith("K99") for n in names), names
    assert all(not line.startswith("K99") for line in done.out.splitlines())


def test_too_many_cells_are_refused_before_the_netlist_is_built(cli, h):
    # taper_86 has 3 sections: 3 x 20000 = 60000 cells, over the 20000 budget
    done = cli("rodstring", h.RODS, "--segments", "20000", *DAMP)
    h.refused(done, "60,000", "budget", "--segments")


def test_a_rods_file_over_its_size_cap_is_refused(cli, put, h):
    rods = put("big.toml", HEAD + "# " + "x" * 1_100_000 + "\n" + SECTION)
    h.refused(cli("rodstring", rods.name, "--segments", "2", *DAMP), "big.toml")
