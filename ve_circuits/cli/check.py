"""The ``check`` subcommand of ``ve-circuits``: read a netlist, say what it is.

``cli/app.py`` calls :func:`register` on its subparsers.  Bad input raises
:mod:`ve_circuits.errors` exceptions, which ``cli.app.main`` reports with exit 2.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from ve_circuits.cli.analogy import load_checked
from ve_circuits.cli.common import EXIT_OK, add_param_option
from ve_circuits.errors import VeCircuitsError

if TYPE_CHECKING:  # the parser needs sympy: not imported for --help
    from ve_circuits.netlist.parser import Netlist

__all__ = ["cmd_check", "register"]


def _plural(count: int, noun: str) -> str:
    if count == 1:
        return f"1 {noun}"
    return f"{count} {noun}es" if noun.endswith(("s", "x")) else f"{count} {noun}s"


def _listed(names: Sequence[str], most: int = 8) -> str:
    shown = ", ".join(names[:most])
    return shown + (f", ... ({len(names) - most} more)" if len(names) > most else "") \
        if names else "none"


# Above this many elements 'check' counts states from the normal tree instead of
# assembling the state space (dense n x n matrices: 1e4 elements took 200 s and 2.9 GB).
_CHECK_ASSEMBLE_MAX = 2000


def _check_states(netlist: Netlist) -> argparse.Namespace:
    """The states and inputs 'check' reports, in memory linear in the netlist's size."""
    from ve_circuits.analysis.statespace import state_space
    from ve_circuits.netlist.elements import NONLINEAR_ROLES, Role
    from ve_circuits.netlist.topology import normal_tree

    # smooth kinds first, as simulate takes them: beside friction or stops they are
    # refused there with the reason (the two engines are not joined)
    if any(e.role is Role.SMOOTH for e in netlist.elements):
        from ve_circuits.timedomain.netsmooth import check_smooth

        counted = check_smooth(netlist)
        for note in counted.notes:
            print(note, file=sys.stderr)
        return counted
    if any(e.role in NONLINEAR_ROLES for e in netlist.elements):
        from ve_circuits.timedomain.netfriction import check_nonlinear

        counted = check_nonlinear(netlist)
        for note in counted.notes:
            print(note, file=sys.stderr)
        return counted
    if any(e.role is Role.SWITCH for e in netlist.elements):
        from ve_circuits.timedomain.netswitches import check_states

        counted = check_states(netlist)
        for note in counted.notes:
            print(note, file=sys.stderr)
        return counted
    if len(netlist.elements) <= _CHECK_ASSEMBLE_MAX:
        # The states do not depend on the values: parameters with a number are numbers here
        # (a .param chain p5 = (p4+q)*(p4+r) ... is arithmetic, not 96 s of algebra).
        if netlist.defaults:  # exact values past the digit limit: stay symbolic
            with contextlib.suppress(VeCircuitsError):
                netlist = netlist.with_values({str(s): v for s, v in netlist.defaults.items()})
        ss = state_space(netlist, outputs=[])
        return argparse.Namespace(order=ss.order, states=ss.states, inputs=ss.inputs)
    tree = normal_tree(netlist)
    mech = netlist.domain.value == "mechanical"
    states = [e.kind.across_state(e.name, e.a, e.b) for e in tree.tree
              if e.role is Role.A_STORE]
    states += [f"f({e.name})" if mech else f"i({e.name})" for e in tree.links
               if e.role is Role.T_STORE]
    inputs = [e.name for e in netlist.elements if e.kind.is_source]
    print(f"{netlist.source}: note: {len(netlist.elements)} elements: states counted from the "
          "normal tree, state space not assembled (use 'ss' for the matrices)", file=sys.stderr)
    return argparse.Namespace(order=len(states), states=tuple(states), inputs=tuple(inputs))


def cmd_check(args: argparse.Namespace) -> int:
    from ve_circuits.netlist.topology import check_network

    netlist = load_checked(args)  # an analogue deck of plungers and valves: read back
    for warning in check_network(netlist):
        print(warning, file=sys.stderr)
    ss = _check_states(netlist)
    start = ""
    if netlist.initial and not netlist.free_symbols:  # read as simulate reads them
        if len(netlist.elements) > _CHECK_ASSEMBLE_MAX:  # (bounded as the states are)
            start = (f" Start: {_plural(len(netlist.initial), '.ic value')}, not read here "
                     f"(over {_CHECK_ASSEMBLE_MAX} elements: simulate reads them).")
        else:
            from ve_circuits.timedomain.engines import check_start

            check_start(netlist)
            start = (f" Start: {_plural(len(netlist.initial), '.ic value')}, as simulate "
                     "reads them.")
    kinds: dict[str, int] = {}
    for e in netlist.elements:
        kinds[e.kind.noun] = kinds.get(e.kind.noun, 0) + 1
    counted = ", ".join(_plural(n, k) for k, n in kinds.items())
    nodes = list(netlist.nodes[1:])
    free = sorted(str(x) for x in netlist.free_symbols)
    title = "" if netlist.title == netlist.source else f" {netlist.title}"
    params = ", ".join(f"{k}={v}" for k, v in netlist.defaults.items())
    print(f"{netlist.source}:{title} ({netlist.domain.value}). "
          f"{_plural(len(netlist.elements), 'element')} ({counted}) on "
          f"{_plural(len(nodes), 'node')} besides the frame ({_listed(nodes)}). "
          f"{_plural(ss.order, 'state')} ({_listed(list(ss.states))}), "
          f"{_plural(len(ss.inputs), 'input')} ({_listed(list(ss.inputs))}). "
          f"Parameters: {params or 'none'}"
          + (f"; without a value: {', '.join(free)}" if free else "") + "." + start)
    return EXIT_OK


def register(sub) -> None:
    """Add the ``check`` subcommand."""
    p = sub.add_parser("check", help="parse and check a netlist; print a summary")
    p.add_argument("file")
    add_param_option(p)
    p.add_argument("--domain", choices=["mechanical", "electrical"],
                   help="read FILE in this domain (default: its .domain card or its header)")
    p.set_defaults(run=cmd_check)
