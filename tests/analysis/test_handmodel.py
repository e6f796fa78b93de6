"""Checking hand derivations (the paper's matrices) against the netlists."""

from __future__ import annotations

from pathlib import Path

import pytest
import sympy as sp

from ve_circuits import HandModelError, compare, read_hand_model, read_netlist

NETLISTS = Path(__file__).resolve().parents[2] / "netlists"
PAPER = NETLISTS / "paper"
m, k, k0, c0 = sp.symbols("m k k0 c0")


def test_kelvin_paper_matrices_are_the_netlist_dynamics():
    result = compare(read_netlist(NETLISTS / "kelvin.net"),
                     read_hand_model(PAPER / "kelvin_hand.toml"))
    assert result.equivalent
    T = sp.Matrix(result.transformation)
    # u2 = f(K0)/k0 by hand (the Kelvin spring k0 carries k0*u2): first row of T
    assert result.netlist_states == ("v(top)", "f(K1)", "f(K0)")
    assert [sp.simplify(x) for x in T.row(0)] == [0, 0, 1 / k0]
    # u2' = v(mid) = (f(K1) - f(K0))/c0 (dashpot force is the difference)
    assert [sp.simplify(x - y) for x, y in zip(T.row(1), [0, 1 / c0, -1 / c0], strict=True)] \
        == [0, 0, 0]


def test_maxwell_paper_matrices_need_the_load_derivative():
    result = compare(read_netlist(NETLISTS / "maxwell.net"),
                     read_hand_model(PAPER / "maxwell_hand.toml"))
    assert result.equivalent
    T = sp.Matrix(result.transformation)
    # u = f(K1)/k, u' = v(top)
    assert list(T.row(0)) == [0, 1 / k, 0]
    assert list(T.row(1)) == [1, 0, 0]
    assert any("derivative" in note for note in result.notes)


def test_dropping_the_load_derivative_is_a_different_model():
    result = compare(read_netlist(NETLISTS / "maxwell.net"),
                     read_hand_model(PAPER / "maxwell_hand_without_dF.toml"))
    assert not result.equivalent
    # monic form: numerator s^1 coefficient is 1/m with F', 0 without
    assert [(d.where, d.netlist, d.hand) for d in result.differences] == [("num s^1", 1 / m, 0)]
    assert "DIFFERENT" in result.report()


def test_a_wrong_hand_matrix_is_caught_with_the_coefficient(tmp_path):
    text = (PAPER / "kelvin_hand.toml").read_text().replace('"-k/m"', '"-k0/m"')
    bad = tmp_path / "kelvin_typo.toml"
    bad.write_text(text)
    result = compare(read_netlist(NETLISTS / "kelvin.net"), read_hand_model(bad))
    assert not result.equivalent
    wheres = {d.where: sp.simplify(d.difference) for d in result.differences}
    # den s^1 (monic): netlist k/m, hand k0/m
    assert sp.simplify(wheres["den s^1"] - (k0 - k) / m) == 0


@pytest.mark.parametrize("body,needle", [
    ('netlist_input = "F1"\n', "netlist_output"),
    ('netlist_input = "F1"\nnetlist_output = "x(mid)"\n[input]\nname = "F"\n[model]\n'
     'states = ["a"]\nA = [["__import__(1)"]]\nf = ["F"]\nC = [["1"]]\n', "bad entry"),
    ('netlist_input = "F1"\nnetlist_output = "x(mid)"\n[input]\nname = "F"\n[model]\n'
     'states = ["a", "b"]\nA = [["0"]]\nf = ["F"]\nC = [["1"]]\n', "rows"),
    ('netlist_input = "F1"\nnetlist_output = "x(mid)"\n[input]\nname = "F"\n[model]\n'
     'states = ["a"]\nA = [["0"]]\nf = ["F*F"]\nC = [["1"]]\n', "not linear"),
    ("this is = = not toml", "not valid TOML"),
])
def test_bad_hand_files_name_file_and_line(tmp_path, body, needle):
    path = tmp_path / "hand.toml"
    path.write_text(body)
    with pytest.raises(HandModelError) as err:
        read_hand_model(path)
    assert needle in str(err.value)
    assert str(path) in str(err.value)


def test_the_dropped_form_is_the_response_of_the_arm_node():
    # k0/(m c0 s^3 + m k0 s^2 + c0 (k+k0) s + k k0): the node between k0 and c0, by hand:
    # the dashpot force c0 s x_arm equals the arm spring's k0 (x_top - x_arm).
    from ve_circuits import transfer_function

    s = sp.Symbol("s")
    hand = read_hand_model(PAPER / "maxwell_hand_without_dF.toml").transfer_function()
    arm = transfer_function(read_netlist(NETLISTS / "maxwell.net"), "F1", "x(arm)")
    written = k0 / (m * c0 * s**3 + m * k0 * s**2 + c0 * (k + k0) * s + k * k0)
    assert sp.cancel(hand.expr - written) == 0
    assert sp.cancel(arm.expr - written) == 0
