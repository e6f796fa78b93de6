"""Every exception ve_circuits raises on purpose: one hierarchy.

Each class subclasses a builtin, so ``except ValueError`` keeps working for
callers who do not know this package.  A :class:`NetlistError` always carries
where the problem is (source, line, the line's text) and what was expected.
The command line reports every :class:`VeCircuitsError` with exit status 2
and no traceback (``docs/errors.md`` lists them all)::

    VeCircuitsError
    ├── NetlistError (ValueError)        bad netlist text: FILE:LINE: error: ...
    │   ├── TopologyError                a network that cannot determine its motion
    │   ├── HandModelError               a hand-model TOML file
    │   ├── InputFileError               an input file that cannot be read safely
    │   └── wells.cards.CardError        a dynamometer card file
    ├── AnalysisError (ValueError)       a request the analysis cannot answer
    │   ├── NumericalError               a result that floats cannot give reliably
    │   ├── ResourceError                a request over a size, time or memory budget
    │   └── wells.fit.FitError           a fit that cannot be made
    ├── OutputFileError (OSError)        a file that cannot be written
    ├── netlist.expr.ExpressionError (ValueError)   bad ``{expression}`` text
    └── cli.common.UsageError (ValueError)          bad command-line arguments

Arguments of the wrong *type* in the Python API raise the builtin
``TypeError`` naming what was expected; they are programming errors, not
bad input.
"""

from __future__ import annotations

__all__ = [
    "AnalysisError",
    "DroppedImpulseWarning",
    "HandModelError",
    "InputFileError",
    "NetlistError",
    "NumericalError",
    "OutputFileError",
    "ResourceError",
    "TopologyError",
    "VeCircuitsError",
]


class VeCircuitsError(Exception):
    """Base class of all errors raised by ve_circuits."""


#: The most of an offending line an error echoes (a 200,000-character line is shown by its
#: head and its length).
_ECHO = 240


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
            text = self.text.strip()
            if len(text) > _ECHO:  # a line of a file that is not what it claims: its head
                text = f"{text[:_ECHO]} ... ({len(text):,} characters)"
            out += f"\n    {text}"
        return out


class TopologyError(NetlistError):
    """The network cannot determine its motion (floating part, source loop, force cut set...)."""


class AnalysisError(VeCircuitsError, ValueError):
    """A request the analysis cannot answer (unknown output, missing numeric value...)."""


class HandModelError(NetlistError):
    """A hand-derived model file (TOML) that cannot be read."""


class InputFileError(NetlistError):
    """An input file that is missing, not a regular file, too large or unreadable.

    >>> print(InputFileError("is a FIFO (named pipe), not a regular file", source="in.net"))
    in.net: error: is a FIFO (named pipe), not a regular file
    """


class NumericalError(AnalysisError):
    """A result floating point cannot give reliably (NaN or inf, loss of precision)."""


class ResourceError(AnalysisError):
    """A request that would spend more time or memory than its stated budget."""


class OutputFileError(VeCircuitsError, OSError):
    """An output file that cannot be written: names the path and the OS reason.

    >>> err = OutputFileError("cannot write out.csv: No space left on device", source="out.csv")
    >>> print(err), err.source
    cannot write out.csv: No space left on device
    (None, 'out.csv')
    """

    def __init__(self, message: str, *, source: str = "") -> None:
        super().__init__(message)
        self.message = message
        self.source = source

    def __str__(self) -> str:
        return self.message


class DroppedImpulseWarning(UserWarning):
    """A sampled output misses a Dirac impulse (an input jumps into its derivative)."""
