"""docs/engines.md's thresholds and sizes, read from the page (docs/claims.md): the
thresholds against the package's public constants, the memory sizes by hand arithmetic
(8-byte floats, GiB = 2^30 bytes), and the refusal message it quotes against the message
the engine gives.  Its times and measured errors are measurements (dated there), not
asserted."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _flat() -> str:
    return " ".join((ROOT / "docs" / "engines.md").read_text(encoding="utf-8").split())


def _said(pattern: str) -> tuple[str, ...]:
    found = re.search(pattern, _flat())
    assert found, f"docs/engines.md: the sentence /{pattern}/ is gone or changed: update the test"
    return found.groups()


def test_engine_thresholds_are_the_packages():
    from ve_circuits import budget
    from ve_circuits.numerics import banded, kernels
    from ve_circuits.timedomain import lti, timeresponse

    modal, cond = _said(r"`modal` \| up to (\d+) states .*?\(`cond_1\(V\) <= (1e\d)`\)")
    assert (int(modal), float(cond)) == (kernels.MODAL_MAX_STATES, lti.MODAL_COND_LIMIT)
    (sparse,) = _said(r"assemble a netlist with ([\d,]+) or more masses and springs "
                      r"\(`timeresponse\.SPARSE_FROM`\)")
    assert int(sparse.replace(",", "")) == timeresponse.SPARSE_FROM
    (blocked,) = _said(r"from ([\d,]+) modes \(`banded\.BLOCKED_FROM`\)")
    assert int(blocked.replace(",", "")) == banded.BLOCKED_FROM
    (gib,) = _said(r"Beyond `budget\.MEMORY_BUDGET` \((\d+) GiB\)")
    assert int(gib) * 2**30 == budget.MEMORY_BUDGET


def test_memory_sizes_are_the_arithmetic():
    from ve_circuits import budget

    # the dense periodic start: about ten n x n matrices, refused beyond about 5,200 states
    (states,) = _said(r"refused beyond the 2 GiB budget \(about ([\d,]+) states\)")
    largest = math.sqrt(budget.MEMORY_BUDGET / (10 * 8))
    assert round(largest, -2) == int(states.replace(",", ""))
    # the quoted refusal: "the dense engine on an unstructured sparse model (eleven n x n
    # matrices at its peak, ... and the states at every sample time)": 2 numbers a state
    # and sample ... "on 9000 states (...) needs 6.64 GiB ... (11 samples)"
    (peak,) = _said(r"the dense engine on an unstructured sparse model \((\w+) `n x n` "
                    r"matrices at its peak, one more for each further step length, and the "
                    r"states at every sample time\)")
    n, need, samples = _said(r"`the dense time engine on (\d+) states \(\.\.\.\) needs "
                             r"([\d.]+) GiB, more than the memory budget of 2 GiB: .*?` "
                             r"\((\d+) samples\)")
    copies = {"ten": 10, "eleven": 11, "twelve": 12}[peak]
    n, samples = int(n), int(samples)
    assert round(8 * (copies * n**2 + 2 * samples * n) / 2**30, 2) == float(need)
    # "memory n * 400 instead of n^2 / 4" and the 4e6-number block bound are stated sizes
    assert _said(r"memory `n \* (\d+)` instead of `n\^2 / 4`") == ("400",)


@pytest.mark.slow  # builds and refuses a 9000-state sparse model: ~6 CPU-s with the imports
def test_the_quoted_refusal_is_the_engines():
    import scipy.sparse as sps

    from ve_circuits.errors import ResourceError
    from ve_circuits.timedomain.lti import simulate_lti

    n, samples = (int(v) for v in _said(r"`the dense time engine on (\d+) states .*?` "
                                        r"\((\d+) samples\)"))
    (tail,) = _said(r"\(\.\.\.\) (needs [\d.]+ GiB, more than the memory budget of 2 GiB: use a "
                    r"smaller model, or classical damping) \.\.\.`")
    a = (-sps.eye(n) + sps.random(n, n, density=2 / n, random_state=1)).tocsr()  # no structure
    b, c = sps.csr_matrix(np.ones((n, 1))), sps.csr_matrix(np.ones((1, n)))
    with pytest.raises(ResourceError) as err:
        simulate_lti(a, b, c, np.zeros((1, 1)), t=np.linspace(0, 1, samples),
                     u=np.ones((samples, 1)))
    assert str(err.value).startswith(f"the dense time engine on {n} states (")
    assert tail in str(err.value)


def test_minimality_deck_limits_are_the_packages():
    """docs/minimality.md's two limits of long SPICE decks (its agreement figure is read by
    tests/analog/test_spice_size.py, which runs the 600-segment deck through ngspice)."""
    from ve_circuits.analog import analogy, spice

    flat = " ".join((ROOT / "docs" / "minimality.md").read_text(encoding="utf-8").split())
    header = re.search(r"the readings of at most (\d+) outputs \(`HEADER_READINGS`", flat)
    uniform = re.search(r"above (\d+) energy stores \(`UNIFORM_REFERENCE_STATES`\)", flat)
    assert header and uniform, "docs/minimality.md: the deck limits changed: update this test"
    assert int(header.group(1)) == analogy.HEADER_READINGS
    assert int(uniform.group(1)) == spice.UNIFORM_REFERENCE_STATES
