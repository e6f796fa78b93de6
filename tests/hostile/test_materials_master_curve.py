"""The hostile families for ``master-curve`` (issue 24's time-temperature superposition) and
for ``fit-material`` reading the shift function a master-curve file carries: bad input exits 2
naming the file (and the line where there is one), never a traceback."""

from __future__ import annotations

import os

import pytest

HEAD = "t [s], G [MPa], temperature [C]\n"


def rows(temps=(0.0, 20.0, 40.0), n=8) -> str:
    """Sweeps made here: G = 1 + 9/(1 + t/a_T) MPa, log10 a_T = -(T - 20)/10 (any smooth law)."""
    out = []
    for temp in temps:
        a = 10.0 ** (-(temp - 20.0) / 10)
        out += [f"{10 ** (k / 2):.6g}, {1 + 9 / (1 + 10 ** (k / 2) / a):.9g}, {temp:g}\n"
                for k in range(n)]
    return "".join(out)


GOOD = HEAD + rows()


@pytest.mark.parametrize(("name", "content", "says"), [
    ("empty.csv", "", "empty.csv:1"),
    ("binary.csv", bytes(range(256)) * 8, "binary.csv"),
    ("nan.csv", GOOD.replace("\n", "\nnan, 3, 20\n", 3)[:-1] + "\n", "nan.csv:"),
    ("nan_temp.csv", GOOD + "1, 3, nan\n", "nan_temp.csv:26"),
    ("huge.csv", GOOD.replace("1, 10, 0", "1, 1e300, 0") + "30, 1e300, 40\n", "huge.csv"),
    ("tiny.csv", GOOD + "31, 1e-300, 40\n", "tiny.csv"),
    ("one_temperature.csv", HEAD + rows((20.0,)), "one temperature only"),
    ("wrong_unit.csv", GOOD.replace("[MPa]", "[furlong]"), "wrong_unit.csv:1"),
    ("ragged.csv", GOOD + "1, 2\n", "ragged.csv:26"),
    ("two_temperatures.csv", HEAD + rows((0.0, 20.0)), "3 or more temperatures besides"),
    ("no_temperature.csv", "t [s], G [MPa]\n1, 2\n2, 1.5\n3, 1.2\n4, 1.1\n", "temperature"),
])
def test_master_curve_refuses_bad_sweeps_naming_the_file(name, content, says, cli, put, h):
    put(name, content)
    done = cli("master-curve", name, "--tref", "20")
    h.refused(done, name.split(".")[0], says)


def test_duplicate_temperatures_are_refused(cli, put, h):
    text = "t [s], G [MPa], temperature [C], set\n" + "".join(
        f"{line.rstrip()}, {k // 8}\n" for k, line in enumerate(rows((0.0, 20.0, 20.2))
                                                              .splitlines()))
    put("dup.csv", text)
    h.refused(cli("master-curve", "dup.csv", "--tref", "20"), "dup.csv", "same temperature")


def test_a_reference_temperature_no_sweep_has_is_refused(cli, put, h):
    put("good.csv", GOOD)
    h.refused(cli("master-curve", "good.csv", "--tref", "27"), "27", "no sweep within")
    h.refused(cli("master-curve", "good.csv", "--tref", "nan"), "--tref")


@pytest.mark.slow
def test_outputs_a_directory_or_an_existing_file_through_a_symlink(cli, put, h, tmp_path):
    put("good.csv", GOOD)
    (tmp_path / "adir").mkdir()
    done = cli("master-curve", "good.csv", "--tref", "20", "--out", "adir")
    h.refused(done, "adir")
    put("old.csv", "keep me\n")
    os.symlink(tmp_path / "old.csv", tmp_path / "link.csv")
    done = cli("master-curve", "good.csv", "--tref", "20", "--out", "link.csv")
    h.refused(done, "link.csv")
    assert (tmp_path / "old.csv").read_text() == "keep me\n"
    os.symlink(tmp_path / "loop.csv", tmp_path / "loop.csv")
    h.refused(cli("master-curve", "loop.csv", "--tref", "20"), "loop.csv")


@pytest.mark.slow
def test_a_broken_shift_comment_in_a_master_curve_is_refused(cli, put, h):
    body = "t [s], G [Pa]\n" + "".join(f"{10 ** k:g}, {1e6 + 1e7 / (1 + 10 ** k):.9g}\n"
                                        for k in range(-3, 5))
    put("m.csv", "# shift function: WLF, T_ref = 20 C, C1 = x, C2 = 101\n" + body)
    h.refused(cli("fit-material", "m.csv", "--model", "prony", "--export", "abaqus",
                  "--export-file", "m.inp"), "m.csv", "does not read")
    put("a.csv", "# shift function: Arrhenius, T_ref = 20 C, Ea = 1e5\n" + body)
    h.refused(cli("fit-material", "a.csv", "--model", "prony", "--export", "ansys",
                  "--export-file", "a.inp"), "a.csv", "WLF shift only")
