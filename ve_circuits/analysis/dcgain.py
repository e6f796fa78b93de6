"""The DC gain as a user reads it: a number, or the pole at ``s = 0`` and its order.

:meth:`TransferFunction.dc_gain` is sympy's ``zoo`` (complex infinity) when
the denominator vanishes at ``s = 0``, and :class:`NumericFactors` carries
``inf``; neither tells a user what happened.  ``dc_gain_text`` says
``infinite (pole at s = 0, order 2)`` for a double integrator.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ve_circuits.analysis.laplace import NumericFactors, TransferFunction
from ve_circuits.netlist.expr import expr_text

__all__ = ["dc_gain_text", "pole_order_at_origin"]


def _trailing_zeros(coeffs) -> int:
    """How many of the lowest coefficients are zero (exactly)."""
    count = 0
    for c in reversed(list(coeffs)):
        if sp.sympify(c) != 0:
            break
        count += 1
    return count


def pole_order_at_origin(tf: TransferFunction | NumericFactors) -> int:
    """The order of the pole of ``tf`` at ``s = 0`` (0 when there is none).

    Exact for a :class:`TransferFunction` (lowest coefficients of the
    denominator and the numerator, which share no factor); for
    :class:`NumericFactors`, the poles within ``1e-12`` (relative to the largest)
    of the origin less the zeros there.

    >>> from ve_circuits.analysis.laplace import transfer_function
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> pole_order_at_origin(transfer_function(parse_netlist("M1 a 2\\nF1 a 0 1"), "F1", "x(a)"))
    2
    """
    if isinstance(tf, TransferFunction):
        if all(sp.sympify(c) == 0 for c in tf.num_coeffs):
            return 0
        return max(0, _trailing_zeros(tf.den_coeffs) - _trailing_zeros(tf.num_coeffs))
    return max(0, _numeric_origin(tf))


def _numeric_origin(f: NumericFactors) -> int:
    """Poles less zeros within ``1e-12`` (relative to the largest pole) of ``s = 0``."""
    scale = max(1.0, float(np.max(np.abs(f.poles), initial=0.0)))
    poles = int(np.sum(np.abs(f.poles) <= 1e-12 * scale))
    zeros = 0 if f.zeros is None else int(np.sum(np.abs(f.zeros) <= 1e-12 * scale))
    return poles - zeros


def dc_gain_text(tf: TransferFunction | NumericFactors) -> str:
    """``H(0)`` as text: the exact value, 12 significant digits, or the pole at 0.

    >>> from ve_circuits.analysis.laplace import transfer_function
    >>> from ve_circuits.netlist.parser import parse_netlist
    >>> net = parse_netlist("M1 a 2\\nK1 a 0 4\\nF1 a 0 1")
    >>> dc_gain_text(transfer_function(net, "F1", "x(a)"))
    '1/4'
    >>> dc_gain_text(transfer_function(parse_netlist("M1 a 2\\nF1 a 0 1"), "F1", "x(a)"))
    'infinite (pole at s = 0, order 2)'
    """
    order = pole_order_at_origin(tf)
    if order:
        return f"infinite (pole at s = 0, order {order})"
    if isinstance(tf, TransferFunction):
        return expr_text(tf.dc_gain())
    if not np.isfinite(tf.dc_gain):  # a pole at 0 the tolerance did not call one
        return "infinite (pole at s = 0)"
    if _numeric_origin(tf) < 0:  # a zero at s = 0: exactly 0, not the rounding left over
        return "0"
    return f"{tf.dc_gain:.12g}"
