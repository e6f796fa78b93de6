"""Bad input (issue #2, section 7): one clear error with the line, exit 2, no traceback.

Every case runs through the command line (``ve_circuits.cli.app.main``) and
through the parser, and checks the exception's ``line``, ``source`` and
``expected`` as well as its message.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ve_circuits.cli.app import main
from ve_circuits.errors import NetlistError
from ve_circuits.netlist.parser import parse_netlist, read_netlist

OK_TAIL = "M1 a 1\nK1 a 0 4\nF1 a 0 1\n"

# name -> (netlist text, line of the error, a fragment of the message)
CASES: dict[str, tuple[str, int, str]] = {
    # the list in the issue
    "unknown letter": ("M1 a 1\nQ1 a 0 4\n", 2, "unknown element letter 'Q'"),
    "electrical letter in mech": ("M1 a 1\nR1 a 0 4\n", 2, "unknown element letter 'R'"),
    "missing value": ("M1 a 1\nK1 a 0\n", 2, "spring K1 is missing a value"),
    "missing nodes": ("M1 a 1\nK1 a\n", 2, "missing two nodes and a value"),
    "mass without value": ("M1 a\nK1 a 0 1\n", 1, "mass M1 needs a node and a value"),
    "duplicate name": ("M1 a 1\nK1 a 0 4\nk1 a 0 5\n", 3, "duplicate element name K1"),
    "malformed number": ("M1 a 1\nK1 a 0 4.5.6\n", 2, "bad value '4.5.6'"),
    "bad suffix": ("M1 a 1\nK1 a 0 4q\n", 2, "unknown scale suffix 'q'"),
    "unit letters": ("M1 a 1\nK1 a 0 10uF\n", 2, "unknown scale suffix 'uF'"),
    "self parameter": (".param a={a+1}\n" + OK_TAIL, 1, "'a' is defined in terms of itself"),
    "parameter cycle": (".param a={2*b}\n.param b={c}\n.param c=a\n" + OK_TAIL, 1,
                        "(a -> b -> c -> a)"),
    "zero mass": ("M1 a 0\nK1 a 0 1\n", 1, "mass m must be positive, got 0"),
    "negative stiffness": ("M1 a 1\nK1 a 0 -4\n", 2, "stiffness k must be positive"),
    "negative damping via param": (".param c=-1\nM1 a 1\nD1 a 0 c\n", 3,
                                   "damping c must be positive, got c = -1"),
    "unknown directive": (".foo bar\n" + OK_TAIL, 1, "unknown directive '.foo'"),
    "subckt without ends": (".subckt kel a b\nK1 a b 1\n" + OK_TAIL, 1,
                            "'.subckt KEL' has no '.ends'"),
    "ends without subckt": (OK_TAIL + ".ends\n", 4, "'.ends' without '.subckt'"),
    "wrong port count": (".subckt kel a b\nK1 a b 1\n.ends\nM1 a 1\nX1 a kel\n", 5,
                         "X1 connects 1 nodes but subcircuit KEL has 2 ports"),
    "unknown subckt": ("M1 a 1\nX1 a 0 nope\n", 2, "unknown subcircuit 'nope'"),
    "unknown subckt param": (".subckt kel a b k=1\nK1 a b k\n.ends\nM1 a 1\nX1 a 0 kel c=2\n",
                             5, "sets unknown parameter(s) c"),
    "not arithmetic": ("M1 a 1\nK1 a 0 {__import__('os')}\n", 2, "unexpected character"),
    "attribute access": ("M1 a 1\nK1 a 0 {k.__class__}\n", 2, "unexpected character '.'"),
    "empty": ("", 1, "empty netlist"),
    "only comments": ("* nothing\n; here\n\n", 1, "empty netlist"),
    "only directives": (".title x\n.param a=1\n.end\n", 3, "empty netlist"),  # last line
    # what a careless or hostile user writes
    "huge exponent": ("M1 a 1\nK1 a 0 {10**10**10}\n", 2, "exponent 1e+10 is too large"),
    "huge power of a param": (".param n=1e10\nM1 a 1\nK1 a 0 {2**n}\n", 3, "too large"),
    "exp of log trick": (".param n=1e10\nM1 a 1\nK1 a 0 {exp(n*log(1+1p))}\n", 3,
                         "exponent 1e+10 is too large"),
    "deep parentheses": ("M1 a 1\nK1 a 0 {" + "(" * 500 + "1" + ")" * 500 + "}\n", 2,
                         "nested too deeply"),
    "very long line": ("M1 a 1\nK1 a 0 " + "1" * 200_000 + "\n", 2, "characters long"),
    "long number": ("M1 a 1\nK1 a 0 " + "1" * 150 + "\n", 2, "150 digits"),
    "param without =": (".param k 4\n" + OK_TAIL, 1, "malformed parameter assignment 'k'"),
    "param with nothing": (".param\n" + OK_TAIL, 1, "'.param' with no assignment"),
    "param twice": (".param k=1 k=2\n" + OK_TAIL, 1, "parameter 'k' defined twice"),
    "unbalanced brace": ("M1 a 1\nK1 a 0 {k\n", 2, "missing '}'"),
    "unbalanced close": ("M1 a 1\nK1 a 0 k}\n", 2, "unbalanced '}'"),
    "unbalanced paren": ("M1 a 1\nF1 a 0 SIN(0 1 2\n", 2, "missing ')'"),
    "unicode node": ("M1 a 1\nK1 a \u00e4 4\n", 2, "bad node name '\u00e4'"),
    "unicode name": ("M1 a 1\nK\u00e41 a 0 4\n", 2, "bad element name"),
    "dotted node": ("M1 a 1\nK1 a x1.mid 4\n", 2, "'.' is reserved for subcircuit paths"),
    "param named like a function": (".param sqrt=2\n" + OK_TAIL, 1,
                                    "parameter name 'sqrt' is reserved"),
    "param named s": (".param s=2\n" + OK_TAIL, 1, "parameter name 's' is reserved"),
    "free symbol s": ("M1 a 1\nK1 a 0 s\n", 2, "'s' is reserved"),
    "bad param name": (".param 2k=1\n" + OK_TAIL, 1, "bad parameter name '2k'"),
    "zero stiffness": ("M1 a 1\nK1 a 0 0\n", 2, "must be positive, got 0"),
    "tiny negative": ("M1 a 1\nK1 a 0 {1-10**-30-1}\n", 2, "must be positive"),
    "1e999": ("M1 a 1\nK1 a 0 1e999\n", 2, "number '1e999' is too large"),
    "1e-999": ("M1 a 1\nK1 a 0 1e-999\n", 2, "too small"),
    "nan as a name": ("M1 a 1\nK1 a 0 nan\n", 2, "'nan' is not allowed"),
    "inf as a name": ("M1 a 1\nF1 a 0 {-inf}\n", 2, "'inf' is not allowed"),
    "inf via param": (".param big=inf\n" + OK_TAIL, 1, "'inf' is not allowed"),
    "division by zero param": (".param z=0\nM1 a 1\nF1 a 0 {1/z}\n", 3, "division by zero"),
    "sqrt of negative": ("M1 a 1\nK1 a 0 {sqrt(-4)}\n", 2, "not a real number"),
    "recursive subckt": (".subckt loop a b\nX1 a b loop\n.ends\nM1 a 1\nX1 a 0 loop\n", 2,
                         "subcircuit LOOP instantiates itself"),
    "mutually recursive subckt": (
        ".subckt p a b\nXq a b q\n.ends\n.subckt q a b\nXp a b p\n.ends\nM1 a 1\nX1 a 0 p\n",
        5, "(P -> Q -> P)"),
    "duplicate instance": (".subckt e a b\n.ends\nM1 a 1\nX1 a 0 e\nx1 a 0 e\n", 5,
                           "duplicate subcircuit instance name X1"),
    "frame as port": (".subckt kel a 0\nK1 a 0 1\n.ends\n" + OK_TAIL, 1, "is the frame"),
    "nested subckt definition": (".subckt a p q\n.subckt b p q\n.ends\n" + OK_TAIL, 2,
                                 "nested '.subckt' definition"),
    "param inside subckt": (".subckt a p q\n.param z=1\n.ends\n" + OK_TAIL, 2,
                            "'.param' inside subcircuit A"),
    "mass second node": ("M1 a b 1\nK1 a 0 1\n", 1, "a mass is always referenced"),
    "mass on the frame": ("M1 gnd 1\nK1 a 0 1\n", 1, "mass M1 sits on the frame"),
    "both ends on one node": ("M1 a 1\nK1 a A 1\n", 2, "both ends on node 'a'"),
    "too many fields": ("M1 a 1\nK1 a 0 4 5\n", 2, "too many fields for spring K1"),
    "continuation first": ("+ K1 a 0 4\n" + OK_TAIL, 1, "continuation line '+'"),
    "SIN too few": ("M1 a 1\nK1 a 0 1\nF1 a 0 SIN(0 1)\n", 3, "SIN() takes 3 to 6 values"),
    "SIN too many": ("M1 a 1\nK1 a 0 1\nF1 a 0 SIN(0 1 2 3 4 5 6)\n", 3, "got 7"),
    "PULSE too few": ("M1 a 1\nK1 a 0 1\nF1 a 0 PULSE(1)\n", 3, "PULSE() takes 2 to 7"),
    "PULSE negative time": ("M1 a 1\nK1 a 0 1\nF1 a 0 PULSE(0 1 -1)\n", 3,
                            "PULSE() delay is negative"),
    "PWL odd": ("M1 a 1\nK1 a 0 1\nF1 a 0 PWL(0 1 2)\n", 3, "time-value pairs"),
    "PWL backwards": ("M1 a 1\nK1 a 0 1\nF1 a 0 PWL(0 0 2 1 1 0)\n", 3,
                      "PWL() time 1 comes before 2"),
    "unknown waveform": ("M1 a 1\nK1 a 0 1\nF1 a 0 AM(0 1)\n", 3, "unknown waveform 'AM'"),
    "CSV missing": ("M1 a 1\nK1 a 0 1\nF1 a 0 CSV(nope.csv)\n", 3, "CSV file 'nope.csv' not"),
    "CSV empty": ("M1 a 1\nK1 a 0 1\nF1 a 0 CSV()\n", 3, "CSV() needs a file name"),
    "bad domain": (".domain pneumatic\n" + OK_TAIL, 1, "unknown domain 'pneumatic'"),
    "domain too late": (OK_TAIL + ".domain electrical\n", 4, "'.domain' after the first"),
    "control character": ("M1 a 1\nK1 a 0 4\x07\n", 2, "control character U+0007"),
    "include without file": (".include\n" + OK_TAIL, 1, "'.include' needs a file name"),
    "include missing": (".include nowhere.net\n" + OK_TAIL, 1, "'nowhere.net' not found"),
    "include a folder": (".include .\n" + OK_TAIL, 1, "names a folder"),
    "include itself": (".include bad.net\n" + OK_TAIL, 1, "includes itself"),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_cli_exit_2_with_line(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
                              ) -> None:
    text, line, fragment = CASES[case]
    path = tmp_path / "bad.net"
    path.write_text(text, encoding="utf-8")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(f"{path}:{line}: error: "), err[:300]
    assert fragment in err


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_exception_fields(case: str, tmp_path: Path) -> None:
    text, line, fragment = CASES[case]
    path = tmp_path / "bad.net"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(NetlistError) as info:
        read_netlist(path)
    err = info.value
    assert err.line == line
    assert err.source == str(path)
    assert fragment in err.message
    assert err.expected  # every message says what was expected
    assert str(err).startswith(f"{path}:{line}: error: {err.message} (expected {err.expected})")


def test_error_includes_the_line_text() -> None:
    with pytest.raises(NetlistError) as info:
        parse_netlist("M1 a 1\n  K1 a 0 -4   ; oops\n", source="x.net")
    assert info.value.text == "K1 a 0 -4   ; oops"
    assert str(info.value).endswith("\n    K1 a 0 -4   ; oops")


def test_included_file_errors_point_into_that_file(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "part.net").write_text("K1 a 0 1\nK2 a 0 oops$\n")
    top = tmp_path / "top.net"
    top.write_text("M1 a 1\n.include part.net\n")
    assert main(["check", str(top)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{(tmp_path / 'part.net').resolve()}:2: error: bad value 'oops$'")


def test_include_cycle_through_two_files(tmp_path: Path) -> None:
    (tmp_path / "a.net").write_text(".include b.net\nM1 a 1\n")
    (tmp_path / "b.net").write_text("K1 a 0 1\n.include a.net\n")
    with pytest.raises(NetlistError) as info:
        read_netlist(tmp_path / "a.net")
    assert info.value.line == 2
    assert info.value.source == str((tmp_path / "b.net").resolve())
    assert "include cycle: a.net -> b.net -> a.net" in info.value.message


def test_subcircuit_error_says_which_instance() -> None:
    with pytest.raises(NetlistError) as info:
        parse_netlist(".subckt s a b k=1\nK1 a b k\n.ends\nM1 n 1\nX7 n 0 s k=-3\n")
    assert info.value.line == 2  # the element line inside the subcircuit
    assert "[in subcircuit instance X7 at <string>:5]" in info.value.message


@pytest.mark.parametrize(
    ("data", "line", "fragment"),
    [
        (b"\x7fELF\x02\x01\x01\x00\x00\x00", 1, "binary file"),
        (b"M1 a 1\nK1 a 0 4\n\xff\xfe bad\n", 3, "not valid UTF-8 text (byte 0xff)"),
        (b"M1 a 1\nK1 a 0 \xe9\n", 2, "not valid UTF-8"),  # Latin-1 e-acute
    ],
)
def test_binary_and_non_utf8(data: bytes, line: int, fragment: str, tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.net"
    path.write_bytes(data)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(f"{path}:{line}: error: ")
    assert fragment in err


def test_missing_file_and_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(tmp_path / "nope.net")]) == 2
    assert main(["check", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"{tmp_path / 'nope.net'}: error: no such file" in err
    assert f"{tmp_path}: error: is a folder, not a regular file (expected a netlist file)" in err


def test_bom_file_is_fine(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bom.net"
    path.write_bytes(b"\xef\xbb\xbf" + OK_TAIL.replace("\n", "\r\n").encode())
    assert main(["check", str(path)]) == 0
    assert "1 mass" in capsys.readouterr().out


# --- values needed as numbers --------------------------------------------------


def test_parameter_without_value_when_numbers_are_needed(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "free.net"
    path.write_text(".param m=1\nM1 a m\nK1 a 0 k\nF1 a 0 1\n")
    assert main(["ss", str(path), "--numeric"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(f"{path}:3: error: parameter k of K1 has no value and a number is "
                          "needed (expected '.param k=VALUE' or --param NAME=VALUE)")


@pytest.mark.parametrize(
    ("param", "fragment"),
    [("k=-1", ":3: error: stiffness k must be positive, got k = -1"),
     ("k=0", ":3: error: stiffness k must be positive"),
     ("k=abc", "error: parameter k: bad value 'abc'"),
     ("k=1e999", "error: parameter k: bad value '1e999'"),
     ("k=nan", "'nan' is not allowed")],
)
def test_bad_param_on_the_command_line(param: str, fragment: str, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "k.net"
    path.write_text("M1 a 1\nF1 a 0 1\nK1 a 0 k\n")
    assert main(["ss", str(path), "--param", param]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert fragment in err


# --- fuzzing -------------------------------------------------------------------

_LINES = st.sampled_from([
    "M1 a 1", "K1 a 0 4", "F1 a 0 1", "D1 a b 2", "K2 b 0 {k*2}", ".param k=3",
    ".param k={k}", ".subckt s p q", ".ends", "X1 a 0 s", "+ 5", "* c", ".end",
    ".include x.net", "V1 a 0 SIN(0 1 2)", "F2 a 0 PWL(0 1 2", "S1 b 0 1m", ".domain electrical",
    "R1 a 0 1", "", "\t", ";", "{", "}", "(", "M1", "K1 a", "X", ".", "+",
])
_JUNK = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=30)


# The deadline is the "never hangs" bound, generous so a loaded CI machine cannot trip it.
@settings(deadline=5000, max_examples=200, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(_LINES, _JUNK), max_size=12))
def test_fuzz_parser_only_raises_netlist_error(lines: list[str]) -> None:
    text = "\n".join(lines)
    try:
        net = parse_netlist(text, source="<fuzz>")
    except NetlistError as err:
        assert err.source.startswith("<fuzz>") or err.source.endswith("x.net")
        return
    assert net.elements


def test_an_unknown_output_on_a_long_string_names_the_closest_not_every_element():
    """A 3,000-segment rod string has ~9,000 elements: the error listed them all (120k
    characters).  It now names the closest names and the count."""
    from ve_circuits.errors import AnalysisError
    from ve_circuits.netlist.outputs import parse_output
    from ve_circuits.netlist.parser import parse_netlist

    n = 400
    lines = [f"M{i} n{i} 1\nK{i} {f'n{i - 1}' if i > 1 else '0'} n{i} 50" for i in range(1, n + 1)]
    net = parse_netlist("\n".join(lines))
    with pytest.raises(AnalysisError) as err:
        parse_output("f(K4000)", net)
    message = str(err.value)
    assert len(message) < 300 and "K400" in message and "800 elements in all" in message
    with pytest.raises(AnalysisError) as err:
        parse_output("x(n4000)", net)
    assert len(str(err.value)) < 300 and "n400" in str(err.value)
    small = parse_netlist("M1 a 1\nK1 a 0 5")
    with pytest.raises(AnalysisError, match=r"elements: M1, K1\)"):
        parse_output("f(K2)", small)


def test_a_huge_bad_line_is_echoed_by_its_head_and_length(tmp_path):
    # a 100,000-character line (a binary blob, a minified export) is named and shown in
    # part: the error keeps its file, line and reason, not 100 kB of the line
    from ve_circuits.errors import NetlistError
    from ve_circuits.netlist.parser import read_netlist

    path = tmp_path / "huge.net"
    path.write_text("M1 a 1\nK1 a 0 " + "9" * 100_000 + "x\n")
    with pytest.raises(NetlistError) as err:
        read_netlist(path)
    text = str(err.value)
    assert f"{path}:2: error:" in text
    assert len(text) < 1500


def test_an_error_echoes_a_long_line_by_its_head_and_length():
    from ve_circuits.errors import InputFileError

    err = InputFileError("no MD column", source="s.csv", line=1, text="x," * 50_000)
    assert str(err).startswith("s.csv:1: error: no MD column")
    assert str(err).endswith(" ... (100,000 characters)") and len(str(err)) < 400
