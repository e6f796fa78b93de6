"""Order statistics of sampled data without ``numpy.ma``.

``np.median`` imports :mod:`numpy.ma` on its first call (about 20 ms, a tenth of a
``downhole`` run's start-up); the card readers and reports only need the median of a
plain float array, which a partition gives.

>>> median([3.0, 1.0, 2.0]), median([4.0, 1.0, 3.0, 2.0])
(2.0, 2.5)
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["median"]


def median(values: ArrayLike) -> float:
    """The median of ``values`` (flattened) as a float, as :func:`numpy.median` gives it.

    Parameters
    ----------
    values : array_like
        Real numbers.

    Returns
    -------
    float
        The middle value of the sorted data, or the mean of the two middle values for
        an even count; NaN when any value is NaN or there is none (``np.median`` warns
        and gives NaN there too).

    Examples
    --------
    >>> median([1.0, float("nan")]), median([])
    (nan, nan)
    >>> median([[5.0, 1.0], [2.0, 9.0]])
    3.5
    """
    a = np.asarray(values, dtype=float).ravel()
    n = a.size
    if n == 0 or bool(np.isnan(a).any()):
        return math.nan
    k = n // 2
    if n % 2:
        return float(np.partition(a, k)[k])
    part = np.partition(a, (k - 1, k))
    return float((part[k - 1] + part[k]) / 2)
