"""The cyclic garbage collector paused around bulk building of acyclic data.

Parsing a 6,000-element netlist or assembling its equations creates hundreds of
thousands of small objects that all survive (elements, graph dicts, linear
combinations); each survivor counts towards the next collection, so the
collector keeps walking the whole growing heap and finds nothing to free: a
quarter of the time at 4,000 states.  The work inside makes no reference
cycles that must be freed early; the collector runs again as soon as it ends
(whatever it raised), and a pause inside a pause leaves the outer one in charge.

>>> import gc
>>> @paused_gc
... def busy():
...     return gc.isenabled()
>>> busy(), gc.isenabled()
(False, True)
"""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable
from typing import ParamSpec, TypeVar

__all__ = ["paused_gc"]

P = ParamSpec("P")
R = TypeVar("R")


def paused_gc(fn: Callable[P, R]) -> Callable[P, R]:
    """Run ``fn`` with the cyclic garbage collector disabled (restored after)."""

    @functools.wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        if not gc.isenabled():
            return fn(*args, **kwargs)
        gc.disable()
        try:
            return fn(*args, **kwargs)
        finally:
            gc.enable()

    return wrapper
