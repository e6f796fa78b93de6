"""Outputs of a nonlinear element (``f(K1)``, ``x(Y1)``) beside the linear network's.

The bridges from a netlist to the friction engine and to the smooth engine
(:mod:`~ve_circuits.timedomain.netfriction`, :mod:`~ve_circuits.timedomain.netsmooth`)
replace each nonlinear element by a source and read its own quantities from the
engine; every other output is the linear network's.  Both split the outputs asked for
the same way and give them back in the order asked.

>>> special, plain = split_outputs(["x(a)", "f(k1)", "v (a)"], {"K1": 0}, "fx")
>>> special, plain
({'f(K1)': ('f', 0)}, ['x(a)', 'v (a)'])
>>> ordered_outputs(["x(a)", "f(k1)", "v (a)"], special, plain, ("x(a)", "v(a)"))
('x(a)', 'f(K1)', 'v(a)')
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

__all__ = ["ordered_outputs", "split_outputs"]


def _own(output: str) -> tuple[str, str, str]:
    """``(head, NAME, short)`` of ``head(name)``: ``short`` as the element's output reads."""
    key = output.replace(" ", "")
    head, _, rest = key.partition("(")
    name = rest[:-1].upper() if rest.endswith(")") else ""
    return head.lower(), name, f"{head.lower()}({name})" if name else key


def split_outputs(wanted: Sequence[str], index: Mapping[str, int], heads: str
                  ) -> tuple[dict[str, tuple[str, int]], list[str]]:
    """The outputs of the elements in ``index`` (by name; quantities ``heads``, e.g.
    ``"fxv"``) as ``{short name: (quantity, element index)}``, and the rest as asked."""
    special: dict[str, tuple[str, int]] = {}
    plain: list[str] = []
    for o in wanted:
        head, name, short = _own(o)
        if head in heads and name in index:
            special[short] = (head, index[name])
        else:
            plain.append(o)
    return special, plain


def ordered_outputs(wanted: Sequence[str], special: Mapping[str, tuple[str, int]],
                    plain: Sequence[str], outputs: Sequence[str]) -> tuple[str, ...]:
    """The output names in the order asked: an element's own by its short name, the
    linear network's as its state space names them (``outputs``, in ``plain``'s order)."""
    out = []
    for o in wanted:
        short = _own(o)[2]
        out.append(short if short in special else outputs[plain.index(o)])
    return tuple(out)
