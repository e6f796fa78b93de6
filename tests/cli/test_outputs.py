"""The command line: outputs, JSON shapes and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import sympy as sp

from ve_circuits.cli.app import main

NETLISTS = Path(__file__).resolve().parents[2] / "netlists"
KELVIN = str(NETLISTS / "kelvin.net")
MAXWELL = str(NETLISTS / "maxwell.net")
m, k, k0, c0, s = sp.symbols("m k k0 c0 s")


def _json(capsys):
    return json.loads(capsys.readouterr().out)


def test_tf_json_kelvin_u2(capsys):
    assert main(["tf", KELVIN, "--from", "F1", "--to", "x(mid)", "--json"]) == 0
    out = _json(capsys)
    assert out["from"] == "F1" and out["to"] == "x(mid)"
    ratio = sp.sympify(out["num"]) / sp.sympify(out["den"])
    hand = k / (m * c0 * s**3 + m * (k + k0) * s**2 + k * c0 * s + k * k0)
    assert sp.cancel(ratio - hand) == 0


def test_tf_json_maxwell_u(capsys):
    assert main(["tf", MAXWELL, "--from", "F1", "--to", "x(top)", "--json"]) == 0
    out = _json(capsys)
    ratio = sp.sympify(out["num"]) / sp.sympify(out["den"])
    hand = (c0 * s + k0) / (m * c0 * s**3 + m * k0 * s**2 + c0 * (k + k0) * s + k * k0)
    assert sp.cancel(ratio - hand) == 0


def test_tf_param_substitution_and_numeric(capsys):
    assert main(["tf", KELVIN, "--from", "F1", "--to", "x(mid)", "--param", "k=2",
                 "--json"]) == 0
    out = _json(capsys)
    assert "k" not in out["parameters"]
    assert main(["tf", KELVIN, "--from", "F1", "--to", "x(mid)", "--numeric", "--json"]) == 0
    out = _json(capsys)
    assert out["parameters"] == [] and out["dc_gain"] == "1/4"
    assert len(out["poles"]) == 3


def test_ss_json_has_names_and_parsable_matrices(capsys):
    assert main(["ss", KELVIN, "--to", "x(mid)", "--to", "f(K1)", "--json"]) == 0
    out = _json(capsys)
    assert out["states"] == ["v(top)", "f(K1)", "f(K0)"]
    assert out["inputs"] == ["F1"] and out["outputs"] == ["x(mid)", "f(K1)"]
    A = sp.Matrix([[sp.sympify(x) for x in row] for row in out["A"]])
    # Newton on the mass: m v' = F - f(K1)
    assert list(A.row(0)) == [0, -1 / m, 0]
    assert len(out["C"]) == 2 and len(out["D"][0]) == 1


def test_ss_json_reports_the_derivative_term(tmp_path, capsys):
    path = tmp_path / "shaker.net"
    path.write_text("M1 a 2\nV1 a 0 1\nD1 a 0 3\n")
    assert main(["ss", str(path), "--to", "f(V1)", "--json"]) == 0
    out = _json(capsys)
    assert out["proper"] is False
    assert out["D_derivatives"] == [[["2"]]]


def test_compare_exit_codes(capsys):
    assert main(["compare", KELVIN, str(NETLISTS / "paper" / "kelvin_hand.toml")]) == 0
    assert "EQUIVALENT" in capsys.readouterr().out
    assert main(["compare", MAXWELL, str(NETLISTS / "paper" / "maxwell_hand_without_dF.toml"),
                 "--json"]) == 1
    out = _json(capsys)
    assert out["equivalent"] is False and out["differences"]


def test_check_summary(capsys):
    assert main(["check", KELVIN]) == 0
    text = capsys.readouterr().out
    assert "5 elements" in text and "3 states" in text


def test_unknown_output_is_a_usage_error(capsys):
    assert main(["tf", KELVIN, "--from", "F1", "--to", "x(nowhere)"]) == 2
    err = capsys.readouterr().err
    assert "nowhere" in err and "Traceback" not in err


def test_unknown_param_and_bad_param_syntax(capsys):
    assert main(["tf", KELVIN, "--from", "F1", "--to", "x(mid)", "--param", "zz=1"]) == 2
    assert "zz" in capsys.readouterr().err
    assert main(["tf", KELVIN, "--from", "F1", "--to", "x(mid)", "--param", "k"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err


@pytest.mark.slow
def test_demo_prints_both_models_and_the_verdicts(capsys):
    assert main(["demo", "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert text.count("EQUIVALENT") == 2
    assert "DIFFERENT dynamics" in text
    assert "identical: yes" in text


def test_bad_arguments_exit_2(capsys):
    assert main(["tf", KELVIN]) == 2
    assert main(["no-such-command"]) == 2


def test_outputs_may_be_one_comma_list(capsys):
    """--to 'x(mid),x(top)' is two outputs; a comma inside parentheses is part of a name."""
    kelvin = str(Path(__file__).resolve().parents[2] / "netlists" / "kelvin.net")
    assert main(["simulate", kelvin, "--to", "x(mid), x(top)", "--to", "x(top,mid)",
                 "--t-end", "0.1", "--dt", "0.1"]) == 0
    header = capsys.readouterr().out.splitlines()[0]
    assert header == 't,x(mid),x(top),"x(top,mid)"'
