"""Time budgets for computations whose cost cannot be known in advance.

Exact symbolic algebra grows combinatorially (the transfer function of an
N-segment rod ladder with symbolic parameters has ~4^N terms: N = 8 takes 3 s,
N = 10 minutes and gigabytes).  :func:`time_budget` stops such a computation
after a number of seconds with a :class:`~ve_circuits.errors.ResourceError`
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
sleeping did not finish within 0.05 s (too large to do exactly in the time budget): sleep less
>>> with time_budget(None, what="nothing", advice=""):
...     pass
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from ve_circuits.errors import ResourceError

__all__ = ["SYMBOLIC_BUDGET", "time_budget"]

#: Seconds the command line gives a symbolic ``ss`` or ``tf`` (``--time-limit``).
SYMBOLIC_BUDGET = 60.0


class _Expired(BaseException):
    """Raised by the alarm; never escapes :func:`time_budget`."""


@contextmanager
def time_budget(seconds: float | None, *, what: str, advice: str) -> Iterator[None]:
    """Run the ``with`` body for at most ``seconds`` (``None``: no limit)."""
    usable = (seconds is not None and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return

    def expire(signum: int, frame: object) -> None:
        raise _Expired

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))  # type: ignore[arg-type]
    try:
        yield
    except _Expired:
        raise ResourceError(f"{what} did not finish within {seconds:g} s (too large to do "
                            f"exactly in the time budget): {advice}") from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
