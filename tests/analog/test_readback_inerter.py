"""An inerter written into an analogue deck reads back as an inerter (issue 18).

The element table's rows carry each kind's analogue letter; a force-current capacitor
(a force-voltage inductor) is the analogue of both the mass and the inerter, and the
reader picks the row: the one the writer named the element after, else the mass on an
element to the frame and the inerter between two nodes.  Round trips: netlist with B ->
analogue deck (plain and with a plunger) -> netlist read back -> the same kinds and the
same transfer function, checked against closed forms worked here.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import ve_circuits as vc
from ve_circuits.analog.analogy import electrical_analogue, mechanical_analogue
from ve_circuits.analog.hydraulic import hydraulic_analogue_text
from ve_circuits.analog.readback import parse_deck, read_back

ANALOGIES = ("force-current", "force-voltage")
# b x'' + k x = F: x/F = 1/(b s^2 + k), omega^2 = k/b
OSCILLATOR = ".param b=2 k=8\nB1 a 0 {b}\nK1 a 0 {k}\nF1 a 0 1\n"
# the inerter between two masses (tests/netlist/test_inerter.py): Cramer on
# [[m1+b, -b], [-b, m2+b]] s^2 + diag(k1, k2) gives x(c)/F = b s^2 / det
TWO_MASSES = "M1 a 1\nM2 c 1\nB1 a c 2\nK1 a 0 10\nK2 c 0 10\nF1 a 0 1\n"
# the same two masses with a plunger on mass a into a resistance and a compliance: the
# hydraulic deck's reader (readback.py), not the plain one
PLUNGED = TWO_MASSES + "HA1 a 0 h 0 0.01\nHR1 h q 1e9\nHC1 q 1e-10\n"


def _kinds(net) -> dict[str, str]:
    return {e.name: e.kind.noun for e in net.elements}


def _poles(net) -> np.ndarray:
    """The poles by imaginary part (these are undamped or nearly: a real part of 1e-16
    must not reorder them)."""
    lam = np.linalg.eigvals(vc.numeric_state_space(net, outputs=[]).A)
    return lam[np.argsort(lam.imag)]


@pytest.mark.parametrize("analogy", ANALOGIES)
def test_a_plain_deck_reads_the_oscillator_back_to_its_inerter(analogy):
    deck = electrical_analogue(vc.parse_netlist(OSCILLATOR), analogy=analogy).analogue
    back = mechanical_analogue(deck, analogy=analogy).mechanical
    assert _kinds(back)["B1"] == "inerter"
    assert "M1" not in _kinds(back)
    node = next(n for n in back.element("B1").nodes if n != "0")  # force-voltage: n1
    tf = vc.transfer_function(back, "F1", f"x({node})")
    s, b, k = sp.symbols("s b k")
    # the force source may come back the other way round (F1 0 n1): the sign is the node
    # order's, the dynamics 1/(b s^2 + k) are the inerter's
    assert sp.simplify((tf.num / tf.den) ** 2 - 1 / (b * s**2 + k) ** 2) == 0
    omega = np.sqrt(8.0 / 2.0)
    assert np.allclose(_poles(back), [-1j * omega, 1j * omega], atol=1e-12)


@pytest.mark.parametrize("analogy", ANALOGIES)
def test_a_plain_deck_reads_an_inerter_between_two_nodes_back(analogy):
    deck = electrical_analogue(vc.parse_netlist(TWO_MASSES), analogy=analogy).analogue
    back = mechanical_analogue(deck, analogy=analogy).mechanical
    kinds = _kinds(back)
    assert (kinds["B1"], kinds["M1"], kinds["M2"]) == ("inerter", "mass", "mass")
    # det = (3 s^2 + 10)^2 - 4 s^4 = (5 s^2 + 10)(s^2 + 10): omega^2 = 2 and 10
    w = np.sqrt([2.0, 10.0])
    assert np.allclose(_poles(back), [-1j * w[1], -1j * w[0], 1j * w[0], 1j * w[1]],
                       atol=1e-12)
    if analogy == "force-current":  # the same nodes: the same transfer function
        assert back.element("B1").nodes == ("a", "c")
        tf = vc.transfer_function(back, "F1", "x(c)")
        s = sp.Symbol("s")
        hand = 2 * s**2 / ((3 * s**2 + 10) ** 2 - 4 * s**4)
        assert sp.simplify(tf.num / tf.den - hand) == 0


@pytest.mark.parametrize("analogy", ANALOGIES)
def test_a_plunger_deck_reads_the_inerter_back(analogy):
    original = vc.parse_netlist(PLUNGED)
    text = hydraulic_analogue_text(original, analogy=analogy)
    back = read_back(parse_deck(text, source="deck.cir"), analogy=analogy).netlist
    kinds = _kinds(back)
    assert (kinds["B1"], kinds["M1"], kinds["M2"]) == ("inerter", "mass", "mass")
    np.testing.assert_allclose(_poles(back), _poles(original), rtol=1e-9, atol=1e-9)
    if analogy == "force-current":
        assert back.element("B1").nodes == ("a", "c")
        s = 3j  # x(c)/F of the original at one frequency, from its own state space
        num = vc.numeric_state_space(back, outputs=["x(c)"])
        ref = vc.numeric_state_space(original, outputs=["x(c)"])

        def h(m):
            A, B, C = (np.asarray(x, float) for x in (m.A, m.B, m.C))
            return (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B))[0, 0]

        assert abs(h(num) - h(ref)) <= 1e-9 * abs(h(ref))


def test_a_capacitor_between_two_nodes_with_a_plain_name_is_an_inerter():
    # a hand-written deck: C1 joins a and b, so no mass can stand for it
    off = parse_deck("C1 a b 2\nL1 b 0 1\nG_HA1_M a 0 h 0 0.01\nG_HA1_H 0 h a 0 0.01\n"
                     "R_HR1 h 0 1e9\n")
    back = read_back(off).netlist
    inerter = [e for e in back.elements if e.kind.noun == "inerter"]
    assert [e.nodes for e in inerter] == [("a", "b")]
