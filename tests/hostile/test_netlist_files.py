"""Hostile netlists through every command that reads one: includes (a DAG bomb, files
outside ``--include-root``, files that are not netlists, whose text must not be echoed),
``.param`` chains that are arithmetic, and the generic families (empty, binary, NaN, 1e+-300,
a wrong unit)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

RC = "K1 a 0 1\nD1 a 0 1\nF1 a 0 1\n"

#: Each command that reads a netlist, as the arguments after the file.
READERS = {
    "check": [], "ss": [], "tf": ["--from", "F1", "--to", "x(a)"],
    "analog": ["--analogy", "force-voltage"],
    "spice": ["--analogy", "force-voltage", "--t-end", "1", "--dt", "0.01"],
    "simulate": ["--t-end", "1"],
    "draw": ["-o", "out.png"], "material": ["--port", "a,0"], "equivalent": ["GKELVIN1"],
    "compare": [Path(__file__).resolve().parents[2] / "netlists" / "paper" / "kelvin_hand.toml"],
}


GENERIC = {
    "empty": ("", "empty netlist"),
    "binary": (b"\x00\x01\x02K1 a 0 1\n", "binary"),
    "nan": ("K1 a 0 nan\nF1 a 0 1\n", "nan"),
    "inf": ("K1 a 0 inf\nF1 a 0 1\n", "inf"),
    "1e301": ("K1 a 0 1e301\nF1 a 0 1\n", "1e301"),
    "1e-301": ("K1 a 0 1e-301\nF1 a 0 1\n", "1e-301"),
    "wrong unit": ("K1 a 0 4furlong\nF1 a 0 1\n", "4furlong"),
    "a huge size": ("".join(f"K{i} a 0 1\n" for i in range(100_001)), "100000"),
}


@pytest.mark.slow
def test_check_refuses_the_generic_families(cli_batch, put, h):
    # every family in one child (the start-up paid once); each case its own file
    cases = sorted(GENERIC)
    names = [put(f"bad-{i}.net", GENERIC[case][0]).name for i, case in enumerate(cases)]
    for case, name, done in zip(cases, names, cli_batch([["check", n] for n in names]),
                                strict=True):
        h.refused(done, name)
        assert GENERIC[case][1].lower() in done.err.lower(), (case, done.err)


# the same reader behind every other command: a few families each
@pytest.mark.parametrize("case", ["binary", "1e301", "empty", "nan", "wrong unit", "huge file"])
@pytest.mark.slow
def test_every_netlist_reader_refuses_them_too(case, cli_batch, put, h):
    if case == "huge file":  # sparse, one byte over the input cap: refused by its stat
        text, message = "", "the limit is 67108864 bytes"
    else:
        text, message = GENERIC[case]
    bad = put("bad.net", text).name
    if case == "huge file":
        with open(put("bad.net", ""), "wb") as handle:
            handle.truncate(64 * 2**20 + 1)
    commands = sorted(set(READERS) - {"check"})
    for command, done in zip(commands, cli_batch([[c, bad, *READERS[c]] for c in commands]),
                             strict=True):
        h.refused(done, "bad.net")
        assert message.lower() in done.err.lower(), (command, done.err)


def _bomb(put, levels: int = 30) -> str:
    """A DAG of includes: each file includes the next twice (2^levels reads)."""
    for i in range(levels):
        put(f"inc{i}.net", f".include inc{i + 1}.net\n.include inc{i + 1}.net\n")
    put(f"inc{levels}.net", "* the bottom\n")
    return put("bomb.net", ".include inc0.net\n" + RC).name


@pytest.mark.parametrize("command", ["check", "simulate"])
def test_an_include_bomb_stops_at_the_include_budget(command, cli, put, h):
    done = cli(command, _bomb(put), *READERS[command])
    h.refused(done, "1,000", "files read through .include")


def test_an_include_of_a_file_that_is_not_a_netlist_echoes_none_of_it(cli, put, h):
    secret = put("secret.txt", "root:x:0:0:SECRET-LINE:/root:/bin/bash\nK1 a 0 1\n")
    net = put("spy.net", f".include {secret}\n" + RC)
    done = cli("check", net.name)
    h.refused(done, "secret.txt", "not a netlist")
    assert "SECRET-LINE" not in done.err + done.out


def test_one_word_lines_of_another_file_are_not_echoed(cli, put, h):
    put("hostname", "myhost\n")
    net = put("spy.net", ".include hostname\n" + RC)
    done = cli("check", net.name)
    h.refused(done, "hostname", "not a netlist")
    assert "myhost" not in done.err


OUTSIDE = [("check", "../outside.net"), ("check", "/etc/passwd"), ("check", "link.net"),
           ("simulate", "../outside.net"), ("draw", "link.net")]


def test_include_root_refuses_what_is_outside_it(cli_batch, tmp_path, h):
    (tmp_path / "outside.net").write_text("K2 a 0 1\n")
    root = tmp_path / "root"
    root.mkdir()
    (root / "link.net").symlink_to(tmp_path / "outside.net")
    cases = []
    for i, (command, include) in enumerate(OUTSIDE):  # one capped child for all five
        (root / f"main{i}.net").write_text(f".include {include}\n" + RC)
        cases.append([command, f"root/main{i}.net", *READERS[command], "--include-root",
                      "root"])
    for (command, include), done in zip(OUTSIDE, cli_batch(cases), strict=True):
        assert done.status == 2, (command, include, done.err)
        h.refused(done, "include root")


def test_include_root_allows_what_is_inside_it(cli, tmp_path):
    root = tmp_path / "root"
    (root / "sub").mkdir(parents=True)
    (root / "sub" / "spring.net").write_text("K2 a 0 1\n")
    (root / "main.net").write_text(".include sub/spring.net\n.lib ve:models.lib\n" + RC)
    done = cli("check", "root/main.net", "--include-root", "root")
    assert done.status == 0, done.err
    assert "2 springs" in done.out


def test_include_root_holds_for_csv_sources(cli, tmp_path, h):
    (tmp_path / "f.csv").write_text("0,0\n1,1\n")
    root = tmp_path / "root"
    root.mkdir()
    (root / "main.net").write_text("K1 a 0 1\nD1 a 0 1\nF1 a 0 CSV(../f.csv)\n")
    done = cli("simulate", "root/main.net", "--t-end", "1", "--include-root", "root")
    h.refused(done, "include root")


def test_include_root_in_the_api(tmp_path):
    import ve_circuits as vc
    from ve_circuits.netlist.parser import parse_netlist, read_netlist

    (tmp_path / "outside.net").write_text("K2 a 0 1\n")
    (tmp_path / "root").mkdir()
    main = tmp_path / "root" / "main.net"
    main.write_text(".include ../outside.net\n" + RC)
    assert len(read_netlist(main).elements) == 4  # no root: the include is read
    with pytest.raises(vc.NetlistError, match="outside the include root"):
        read_netlist(main, include_root=tmp_path / "root")
    with pytest.raises(vc.NetlistError, match="outside the include root"):
        parse_netlist(".include ../outside.net\n" + RC, base_dir=tmp_path / "root",
                      include_root=str(tmp_path / "root"))


@pytest.mark.slow
def test_a_param_chain_is_arithmetic_in_check(cli, put):
    # p_i = (p_{i-1} + q)(p_{i-1} + r): p0 = 3, q = 1, r = 2 give 20, 462, 214832, ...
    lines = [".param q=1 r=2 p0=3"] + [f".param p{i}={{(p{i - 1}+q)*(p{i - 1}+r)}}"
                                       for i in range(1, 6)]
    net = put("chain.net", "\n".join([*lines, "K1 a 0 p5", "D1 a 0 1", "F1 a 0 1"]) + "\n")
    start = time.monotonic()
    done = cli("check", net.name)
    assert done.status == 0, done.err
    assert "1 state" in done.out
    # the check's own work (parse + states) is well under a second; the rest is start-up
    assert time.monotonic() - start < 30


def test_a_param_chain_check_takes_under_a_second_in_process(tmp_path, capsys):
    from ve_circuits.cli.app import main
    from ve_circuits.netlist.parser import parse_netlist

    lines = [".param q=1 r=2 p0=3"] + [f".param p{i}={{(p{i - 1}+q)*(p{i - 1}+r)}}"
                                       for i in range(1, 6)]
    text = "\n".join([*lines, "K1 a 0 p5", "D1 a 0 1", "F1 a 0 1"]) + "\n"
    (tmp_path / "chain.net").write_text(text)
    parse_netlist("K1 a 0 1\nF1 a 0 1")  # imports paid before the clock starts
    start = time.process_time()
    assert main(["check", str(tmp_path / "chain.net")]) == 0
    assert time.process_time() - start < 1.0
    assert "1 state" in capsys.readouterr().out
    # the value is the exact integer of the chain, by hand
    p = 3
    for _ in range(5):
        p = (p + 1) * (p + 2)
    assert parse_netlist(text).numeric().element("K1").value == p
