"""ve_circuits: acausal circuit-analogy simulator for lumped viscoelastic mechanical systems.

Write masses, springs, dashpots and sources in a netlist; get the state space,
exact transfer functions, time responses, electrical analogues and SPICE decks.

>>> import ve_circuits as vc
>>> net = vc.parse_netlist(".param m=1 k=4\\nM1 a m\\nK1 a 0 k\\nF1 a 0 1")
>>> vc.transfer_function(net, "F1", "x(a)").expr
1/(k + m*s**2)
"""

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ve_circuits.analysis.handmodel import Comparison, HandModel, compare, read_hand_model
    from ve_circuits.analysis.laplace import TransferFunction, transfer_function
    from ve_circuits.analysis.statespace import (
        NumericStateSpace,
        StateSpace,
        numeric_state_space,
        s,
        state_space,
    )
    from ve_circuits.netlist.elements import Domain, Role
    from ve_circuits.netlist.parser import FRAME, Element, Netlist, parse_netlist, read_netlist
    from ve_circuits.netlist.topology import check_network
from ve_circuits._lazy import lazy_names
from ve_circuits.errors import (
    AnalysisError,
    HandModelError,
    NetlistError,
    TopologyError,
    VeCircuitsError,
)

__version__ = "0.1.0"

# Everything but the errors loads sympy (0.3 s) or scipy: imported on first use so
# `import ve_circuits` and `ve-circuits --help` stay quick.
_LAZY = {
    "Comparison": "analysis.handmodel", "HandModel": "analysis.handmodel",
    "compare": "analysis.handmodel", "read_hand_model": "analysis.handmodel",
    "TransferFunction": "analysis.laplace", "transfer_function": "analysis.laplace",
    "NumericStateSpace": "analysis.statespace", "StateSpace": "analysis.statespace",
    "numeric_state_space": "analysis.statespace", "s": "analysis.statespace",
    "state_space": "analysis.statespace",
    "Domain": "netlist.elements", "Role": "netlist.elements",
    "FRAME": "netlist.parser", "Element": "netlist.parser", "Netlist": "netlist.parser",
    "parse_netlist": "netlist.parser", "read_netlist": "netlist.parser",
    "check_network": "netlist.topology",
    "simulate": "timedomain.timeresponse", "periodic_response": "timedomain.timeresponse",
    "Response": "timedomain.timeresponse",
    "load_series": "timedomain.timeresponse",
    "energy_balance": "timedomain.energy", "EnergyBalance": "timedomain.energy",
    "Analogy": "analog.analogy", "Analogue": "analog.analogy", "to_electrical": "analog.analogy",
    "to_mechanical": "analog.analogy", "electrical_analogue": "analog.analogy",
    "mechanical_analogue": "analog.analogy",
    "spice_deck": "analog.spice", "run_ngspice": "analog.spice", "cross_check": "analog.spice",
    "Card": "wells.cards", "read_card": "wells.cards",
    "fit_card": "wells.fit", "FitResult": "wells.fit", "compare_models": "wells.fit",
}


__getattr__, __dir__ = lazy_names(__name__, _LAZY, globals())

__all__ = [
    "FRAME",
    "AnalysisError",
    "Comparison",
    "Domain",
    "Element",
    "HandModel",
    "HandModelError",
    "Netlist",
    "NetlistError",
    "NumericStateSpace",
    "Role",
    "StateSpace",
    "TopologyError",
    "TransferFunction",
    "VeCircuitsError",
    "check_network",
    "compare",
    "numeric_state_space",
    "parse_netlist",
    "read_hand_model",
    "read_netlist",
    "s",
    "state_space",
    "transfer_function",
    *_LAZY,
]
