"""Every exception ve_circuits raises on purpose.

Each class subclasses a builtin, so ``except ValueError`` keeps working for
callers who do not know this package.  A :class:`NetlistError` always carries
where the problem is (source, line, the line's text) and what was expected.
"""

from __future__ import annotations

__all__ = [
    "AnalysisError",
    "DroppedImpulseWarning",
    "HandModelError",
    "NetlistError",
    "TopologyError",
    "VeCircuitsError",
]


class VeCircuitsError(Exception):
    """Base class of all errors raised by ve_circuits."""


class NetlistError(VeCircuitsError, ValueError):
    """Bad netlist text: carries source, line number, the line and what was expected.

    Examples
    --------
    >>> err = NetlistError("unknown element letter 'Q'", source="a.net", line=3,
    ...                    text="Q1 a b 2", expected="one of M K D F V S X")
    >>> print(err)
    a.net:3: error: unknown element letter 'Q' (expected one of M K D F V S X)
        Q1 a b 2
    """

    def __init__(
        self,
        message: str,
        *,
        source: str = "<netlist>",
        line: int | None = None,
        text: str | None = None,
        expected: str | None = None,
    ) -> None:
        self.message = message
        self.source = source
        self.line = line
        self.text = text
        self.expected = expected
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = f"{self.source}:{self.line}" if self.line is not None else self.source
        out = f"{where}: error: {self.message}"
        if self.expected:
            out += f" (expected {self.expected})"
        if self.text:
            out += f"\n    {self.text.strip()}"
        return out


class TopologyError(NetlistError):
    """The network cannot determine its motion (floating part, source loop, force cut set...)."""


class AnalysisError(VeCircuitsError, ValueError):
    """A request the analysis cannot answer (unknown output, missing numeric value...)."""


class HandModelError(NetlistError):
    """A hand-derived model file (TOML) that cannot be read."""


class DroppedImpulseWarning(UserWarning):
    """A sampled output misses a Dirac impulse (an input jumps into its derivative)."""
