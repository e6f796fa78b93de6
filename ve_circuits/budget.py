"""Time and memory budgets for computations whose cost cannot be known in advance.

:func:`check_memory` refuses a dense array beyond :data:`MEMORY_BUDGET` before it is
allocated (a 20,000-state dense matrix is 3.2 GB), naming its size and the limit.

Exact symbolic algebra grows combinatorially (the transfer function of an
N-segment rod ladder with symbolic parameters has ~4^N terms: N = 10 has 413,403
and takes ~20 s and 0.6 GB even by continuants; a general network grows faster).
:func:`time_budget` stops such a computation after a number of seconds with a
:class:`~ve_circuits.errors.ResourceError`
that says what to do instead (``--numeric``).

It uses ``SIGALRM`` and so works in the main thread on POSIX systems; elsewhere
it does nothing.  The alarm raises a ``BaseException`` subclass inside the
computation, so library code catching ``Exception`` cannot swallow it.

Examples
--------
>>> import time
>>> try:
...     with time_budget(0.05, what="sleeping", advice="sleep less"):
...         time.sleep(1)
... except ResourceError as err:
...     print(err)
sleeping did not finish within 0.05 s (the time budget): sleep less
>>> with time_budget(None, what="nothing", advice=""):
...     pass
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

from ve_circuits.errors import ResourceError

__all__ = ["BUDGETS", "EVENT_BUDGET", "LONG_BUDGET", "MEMORY_BUDGET", "SYMBOLIC_BUDGET",
           "TIME_LIMIT_RANGE",
           "check_count", "check_events", "check_memory", "check_time", "remaining_time",
           "time_budget"]

#: Seconds the command line gives a symbolic ``ss`` or ``tf`` (``--time-limit``).
SYMBOLIC_BUDGET = 60.0

#: Largest dense array (bytes) a numeric step allocates; a larger one is refused before it
#: is allocated (:func:`check_memory`), instead of running the machine out of memory.
MEMORY_BUDGET = 2 * 2**30

#: Seconds the command line gives a long numeric command (``simulate``, ``ss --steps``,
#: ``draw``, ``predict``, ``fit``, ``fit-rods``) unless ``--time-limit S`` says otherwise.
LONG_BUDGET = 60.0

#: The range a time budget may take (seconds): below a millisecond the alarm can fire
#: before the command has started, above a million seconds (11.6 days) it is no budget.
TIME_LIMIT_RANGE = (1e-3, 1e6)

#: Counts a command refuses *before* it spends the work they decide: name -> (limit, what
#: it bounds, what to do instead).  docs/errors.md lists them; :func:`check_count` applies them.
BUDGETS: dict[str, tuple[int, str, str]] = {
    "rod_sections": (100, "sections in a rods file", "merge sections of one size"),
    "rod_cells": (20_000, "lumped rod cells (segments per section x sections)",
                  "use fewer --segments"),
    "harmonics": (2_000, "harmonics of a stroke (downhole, fit-rods)", "use fewer --harmonics"),
    "harmonic_work": (50_000_000, "harmonics x card samples x sections (downhole, fit-rods)",
                      "use fewer --harmonics, or a card with fewer samples"),
    "predict_work": (10_000_000, "grid steps per stroke x rod segments (predict)",
                     "use fewer --steps or --segments"),
    "predict_segments": (400, "rod segments in all (predict)", "use fewer --segments"),
    "starts": (1_000, "starts of a multi-start fit (fit, fit-rods)", "use fewer --starts"),
    "include_files": (1_000, "files read through .include/.lib (counting repeats)",
                      "include each file once"),
    "include_bytes": (64 * 2**20, "bytes read through .include/.lib in all",
                      "include each file once"),
    "draw_symbols": (2_000, "elements to draw in one schematic (draw)",
                     "draw a smaller part of the network"),
}


def check_count(name: str, count: int | float, *, detail: str = "", limit: int | None = None,
                ) -> None:
    """Refuse ``count`` above the budget ``name`` of :data:`BUDGETS` (before the work).

    Raises
    ------
    ResourceError
        ``count`` exceeds the limit; the message gives the figure, the limit and the
        option that lowers the work.

    Examples
    --------
    >>> check_count("starts", 10)
    >>> try:
    ...     check_count("starts", 100_000, detail="fit")
    ... except ResourceError as err:
    ...     print(err)  # doctest: +NORMALIZE_WHITESPACE
    fit: 100,000 starts of a multi-start fit (fit, fit-rods), more than the budget of
    1,000: use fewer --starts
    """
    cap, what, advice = BUDGETS[name]
    cap = cap if limit is None else limit
    if count > cap:
        head = f"{detail}: " if detail else ""
        raise ResourceError(f"{head}{count:,.0f} {what}, more than the budget of {cap:,}: "
                            f"{advice}")


#: Most stick/slip/contact events one simulation may locate (each costs a root search); the
#: next event past it is refused before it is spent (:func:`check_events`).
EVENT_BUDGET = 1_000_000


def check_events(count: int, *, limit: int, what: str, advice: str) -> None:
    """Refuse event number ``count`` when it would exceed ``limit`` (checked before it is spent).

    Raises
    ------
    ResourceError
        ``count > limit``; the message names the limit, what was counted and ``advice``.

    Examples
    --------
    >>> check_events(3, limit=3, what="events", advice="")
    >>> try:
    ...     check_events(4, limit=3, what="the events", advice="simulate less")
    ... except ResourceError as err:
    ...     print(err)
    the events would exceed the event budget of 3: simulate less
    """
    if count > limit:
        raise ResourceError(f"{what} would exceed the event budget of {limit}: {advice}")


def _size(nbytes: float) -> str:
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} B"


def check_memory(nbytes: float, *, what: str, advice: str,
                 limit: float | None = None) -> None:
    """Refuse a dense allocation of ``nbytes`` above ``limit`` (default :data:`MEMORY_BUDGET`).

    Called before the allocation, with what it is for and what to do instead.

    Raises
    ------
    ResourceError
        ``nbytes`` exceeds the limit; the message names the size, the limit and ``advice``.

    Examples
    --------
    >>> check_memory(8 * 1000**2, what="a 1000 x 1000 matrix", advice="")
    >>> try:
    ...     check_memory(8 * 20_000**2, what="a dense A", advice="stay sparse")
    ... except ResourceError as err:
    ...     print(err)
    a dense A needs 2.98 GiB, more than the memory budget of 2 GiB: stay sparse
    """
    cap = MEMORY_BUDGET if limit is None else limit
    if nbytes > cap:
        raise ResourceError(f"{what} needs {_size(nbytes)}, more than the memory budget of "
                            f"{_size(cap)}: {advice}")


#: Deadlines (``time.monotonic()``) of the :func:`time_budget` blocks running, innermost last.
_DEADLINES: list[float] = []


def remaining_time() -> float | None:
    """Seconds left of the innermost :func:`time_budget` running, or None (no budget).

    >>> remaining_time() is None
    True
    >>> with time_budget(30.0, what="x", advice="y"):
    ...     0 < remaining_time() <= 30.0
    True
    """
    return max(0.0, _DEADLINES[-1] - time.monotonic()) if _DEADLINES else None


def check_time(seconds: float, *, what: str, advice: str) -> None:
    """Refuse work priced at ``seconds`` when it is more than the running time budget has
    left (:func:`remaining_time`; nothing is refused without a budget).

    >>> with time_budget(10.0, what="x", advice="y"):
    ...     try:
    ...         check_time(500.0, what="the run", advice="use fewer steps")
    ...     except ResourceError as err:
    ...         print(str(err)[:60])
    the run would take about 500 s, more than the 10 s left of t
    """
    left = remaining_time()
    if left is not None and seconds > left:
        raise ResourceError(f"{what} would take about {seconds:.3g} s, more than the "
                            f"{left:.3g} s left of the time budget: {advice}")


class _Expired(BaseException):
    """Raised by the alarm; never escapes :func:`time_budget`."""


@contextmanager
def time_budget(seconds: float | None, *, what: str, advice: str) -> Iterator[None]:
    """Run the ``with`` body for at most ``seconds`` (``None``: no limit).

    ``seconds`` outside :data:`TIME_LIMIT_RANGE` (or not finite) is refused before the
    alarm is set; an alarm that fires at any moment, the setup included, ends as a
    :class:`~ve_circuits.errors.ResourceError`, never as an escaping signal.

    >>> try:
    ...     with time_budget(1e300, what="x", advice="y"):
    ...         pass
    ... except ResourceError as err:
    ...     print(str(err)[:55])
    a time budget of 1e+300 s is outside 0.001 s to 1e+06 s
    """
    usable = (seconds is not None and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if seconds is not None:
        low, high = TIME_LIMIT_RANGE
        if not (low <= seconds <= high):  # NaN fails too
            raise ResourceError(f"a time budget of {seconds:g} s is outside {low:g} s to "
                                f"{high:g} s (the range a budget may take)")
    if not usable:
        yield
        return

    def expire(signum: int, frame: object) -> None:
        raise _Expired

    previous = signal.signal(signal.SIGALRM, expire)
    armed = False
    try:
        _DEADLINES.append(time.monotonic() + float(seconds))  # type: ignore[arg-type]
        armed = True
        signal.setitimer(signal.ITIMER_REAL, float(seconds))  # type: ignore[arg-type]
        yield
    except _Expired:
        raise ResourceError(f"{what} did not finish within {seconds:g} s (the time budget): "
                            f"{advice}") from None
    finally:
        try:
            signal.setitimer(signal.ITIMER_REAL, 0)
        except _Expired:  # fired as the body ended: the body finished, the alarm is moot
            signal.setitimer(signal.ITIMER_REAL, 0)
        if armed:
            _DEADLINES.pop()
        signal.signal(signal.SIGALRM, previous)
