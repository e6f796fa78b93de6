"""The median helper against numpy's own median (an independent implementation)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from ve_circuits.numerics.stats import median

finite = st.floats(min_value=-1e300, max_value=1e300, allow_nan=False)


def test_odd_even_and_edges_by_hand() -> None:
    assert median([7.0]) == 7.0
    assert median([9.0, 1.0, 5.0]) == 5.0  # sorted 1 5 9
    assert median([4.0, -2.0, 10.0, 0.0]) == 2.0  # sorted -2 0 4 10: (0 + 4) / 2
    assert median([math.inf, 1.0, 2.0]) == 2.0
    assert math.isnan(median([]))
    assert math.isnan(median([1.0, math.nan, 3.0]))


@given(st.lists(finite, min_size=1, max_size=60))
def test_equals_numpy_median(values: list[float]) -> None:
    assert median(values) == float(np.median(np.array(values)))


@given(st.lists(finite, min_size=1, max_size=30), st.randoms())
def test_order_does_not_matter(values: list[float], rnd) -> None:
    shuffled = values[:]
    rnd.shuffle(shuffled)
    assert median(shuffled) == median(values)
