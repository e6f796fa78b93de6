"""The dense time engine is priced whole before it allocates (issue 19): a free chain of
3,001 masses and 3,000 springs (6,001 states, no spring to the frame, so not the sparse
classical engine) reached 2.3 GB against the documented 2 GiB budget, because the check
counted 6 n x n matrices where the engine holds 10.1 (measured with tracemalloc).  Run in a
child under a 1 GiB address-space cap: it must refuse with the figure, not allocate."""

from __future__ import annotations

import subprocess
import sys

CHILD = """
import numpy as np, scipy.sparse as sps
from ve_circuits.errors import ResourceError
from ve_circuits.timedomain.lti import simulate_lti
masses = 3001
n = 2 * masses - 1  # velocities, then spring forces f_i = k (x_i - x_{i+1})
rows, cols, vals = [], [], []
for i in range(masses - 1):
    j = masses + i
    rows += [i, i + 1, j, j]; cols += [j, j, i, i + 1]; vals += [-1.0, 1.0, 1e3, -1e3]
rows.append(0); cols.append(0); vals.append(-0.1)  # a dashpot on the first mass only
A = sps.csr_matrix((vals, (rows, cols)), shape=(n, n))
B = np.zeros((n, 1)); B[0, 0] = 1.0
C = np.zeros((1, n)); C[0, masses - 1] = 1.0
t = np.linspace(0.0, 0.1, 11)
try:
    simulate_lti(A, B, C, np.zeros((1, 1)), t, np.ones((11, 1)))
except ResourceError as err:
    print("refused:", err)
"""


def test_a_free_chain_on_the_dense_engine_is_refused_with_its_figure(h):
    done = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                          timeout=60, env=h.ENV, preexec_fn=h.cap_memory, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "MemoryError" not in done.stderr
    # 8 bytes x (11 n^2 + 2 N n), n = 6,001, N = 11: 2.95 GiB, by hand
    n, samples = 6001, 11
    figure = 8 * (11 * n * n + 2 * samples * n) / 2**30
    assert f"{figure:.3g} GiB" == "2.95 GiB"
    assert done.stdout.startswith("refused: the dense time engine on 6001 states"), done.stdout
    assert "needs 2.95 GiB, more than the memory budget of 2 GiB" in done.stdout
