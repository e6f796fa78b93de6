"""Hostile input to the smooth nonlinear kinds (issue 21): the gas chamber of ``predict``
and the netlist's nonlinear springs, dashpots, orifices and gas springs.  Bad values are
exit 2 naming what is wrong, never a traceback."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize(("args", "says"), [
    (["--gas", "0.2", "--gas-n", "0.9"], ["gas_exponent", "[1, 1.67]"]),
    (["--gas", "0.2", "--gas-n", "1.8"], ["gas_exponent"]),
    (["--gas", "0.2", "--gas-n", "nan"], ["gas_exponent"]),
    (["--gas", "nan"], ["gas_fraction"]),
    (["--gas", "-0.1"], ["gas_fraction"]),
])
def test_predict_refuses_a_gas_no_chamber_has(args, says, cli, h):
    h.refused(cli("predict", "--steps", "100", *args), *says)
