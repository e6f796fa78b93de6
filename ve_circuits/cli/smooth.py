"""``simulate`` of a netlist with smooth nonlinear elements (the implicit-integrator route).

:func:`ve_circuits.cli.simulate.cmd_simulate` hands a netlist with nonlinear springs,
dashpots, orifices or gas chambers here; the engine is
:mod:`ve_circuits.timedomain.netsmooth`.  This module only parses and prints.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from ve_circuits.cli.common import initial_numbers
from ve_circuits.errors import AnalysisError

__all__ = ["simulate_smooth_cli"]


def simulate_smooth_cli(args: argparse.Namespace, netlist, inputs: dict, values: dict):
    """Run the smooth engine; returns the response for ``simulate`` to write as CSV.

    ``inputs``: the ``--input`` and ``--input-csv`` waveforms (with ``--repeat``, the CSV
    ones and the netlist's own ``CSV(...)`` sources read repeated), as for every engine.

    It says on stderr which engine ran, with its tolerances (``--periodic``: how the
    periodic state was found), and with ``--energy`` the energy balance
    (:mod:`ve_circuits.timedomain.smoothenergy`); a balance that does not close sets
    ``args.verdict_failed`` (``simulate`` then exits 1).
    """
    from ve_circuits.timedomain.netsmooth import simulate_smooth

    if args.periodic and args.ic:
        raise AnalysisError("--ic with --periodic: not available for a netlist with smooth "
                            "nonlinear elements (its periodic state is found by shooting, "
                            "which no start changes; without --periodic --ic sets the start)")
    if args.t_end is None:
        raise AnalysisError("--t-end is needed (the simulated time in s; with --periodic, the "
                            "period)")
    numbers = initial_numbers(args.ic)
    start = None
    if args.periodic:
        from ve_circuits.timedomain.smoothperiodic import periodic_smooth

        r = periodic_smooth(netlist, outputs=args.to, period=args.t_end, dt=args.dt,
                            values=values, inputs=inputs)
        start = r.z[0]
    if args.energy:
        from ve_circuits.timedomain.smoothenergy import simulate_smooth_energy

        again, balance = simulate_smooth_energy(netlist, outputs=args.to, t_end=args.t_end,
                                                dt=args.dt, values=values,
                                                initial=numbers or None, z0=start,
                                                inputs=inputs)
        r = again if start is None else r
    elif start is None:
        r = simulate_smooth(netlist, outputs=args.to, t_end=args.t_end, dt=args.dt,
                            values=values, initial=numbers or None, inputs=inputs)
    print(f"engine: {r.engine}", file=sys.stderr)
    r = replace(r, netlist=netlist)  # the plot reads the outputs' quantities from it
    if args.energy:
        print(balance.report(), file=sys.stderr)
        args.verdict_failed = not balance.closes  # simulate exits 1: a negative verdict
    args.energy = args.verbose = False  # said above; the LTI engine's reports do not apply
    return r
