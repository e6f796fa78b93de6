"""``simulate`` of a netlist with Coulomb friction or stops (the exact-event route).

:func:`ve_circuits.cli.simulate.cmd_simulate` hands a netlist with ``Y`` or ``G``
elements here; the engine is :mod:`ve_circuits.timedomain.netfriction`.  This
module only parses, prints and writes.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from ve_circuits.cli.common import initial_numbers
from ve_circuits.errors import AnalysisError

__all__ = ["simulate_nonlinear_cli"]


def simulate_nonlinear_cli(args: argparse.Namespace, netlist, inputs: dict, values: dict):
    """Run the event engine; returns the response for ``simulate`` to write as CSV.

    It says on stderr which engine ran and, with ``--energy``, the energy into each
    friction and stop; both flags are then marked done (the LTI reports do not apply).
    ``--periodic``: the periodic steady state over one period ``--t-end``, reached from
    the initial state (:func:`~ve_circuits.timedomain.netfriction.periodic_nonlinear`);
    ``--repeat``: the run from the initial state with the CSV inputs repeated (``inputs``
    holds them so, as for every engine).
    """
    from ve_circuits.timedomain.netfriction import periodic_nonlinear, simulate_nonlinear

    if args.t_end is None:
        raise AnalysisError("--t-end is needed (the simulated time in s; with --periodic, the "
                            "period)")
    common = {"outputs": args.to, "dt": args.dt, "inputs": inputs, "values": values,
              "initial": initial_numbers(args.ic) or None, "energy": args.energy}
    with np.errstate(over="ignore", invalid="ignore"):  # an inf term: the balance says it
        if args.periodic:
            more = {} if args.max_periods is None else {"max_periods": args.max_periods}
            r = periodic_nonlinear(netlist, period=args.t_end, **common, **more)
        else:
            r = simulate_nonlinear(netlist, t_end=args.t_end, **common)
        report = r.energy.report() if args.energy else None
    print(f"engine: {r.engine}", file=sys.stderr)
    r = replace(r, netlist=netlist)  # the plot reads the outputs' quantities from it
    if report is not None:
        print(report, file=sys.stderr)
        args.verdict_failed = not r.energy.closes  # simulate exits 1: a negative verdict
    args.energy = args.verbose = False  # said above; the LTI engine's reports do not apply
    return r
