"""Numerics: the floor under the engines -- numbers in, numbers out, no netlist.

* :mod:`~ve_circuits.numerics.kernels` -- the exact first-order-hold kernels
  (``phi1``/``phi2``, one step's matrices, the periodic modal solution);
* :mod:`~ve_circuits.numerics.banded` -- modes of classically damped chains and
  banded networks without an ``O(n^3)`` eigen-decomposition;
* :mod:`~ve_circuits.numerics.blocksolve` -- small linear systems solved block by block in
  their pattern's order, so that the assembly's structural zeros stay exactly 0;
* :mod:`~ve_circuits.numerics.expm_small` -- the exponential of a small matrix on numpy
  products (the friction engine's thousands of them);
* :mod:`~ve_circuits.numerics.graphs` -- connected components of a pattern on numpy alone
  (the friction engine's blocks of every stick mode, without importing ``scipy.sparse``);
* :mod:`~ve_circuits.numerics.flowintegrals` -- exact integrals of quadratic forms along a
  linear flow (the energy of viscous parts over a piece, stiff or not);
* :mod:`~ve_circuits.numerics.stats` -- the median of sampled data without ``numpy.ma``.

:mod:`ve_circuits.timedomain`, :mod:`ve_circuits.analysis` and
:mod:`ve_circuits.wells` build on these; nothing here imports above
:mod:`ve_circuits.budget`.  The names below load their module on first use, so a
command that needs only one of them does not pay for the others.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ve_circuits._lazy import lazy_names

if TYPE_CHECKING:
    from ve_circuits.numerics.banded import ClassicalModes, classical_modes
    from ve_circuits.numerics.blocksolve import block_triangular_solve
    from ve_circuits.numerics.expm_small import expm_small
    from ve_circuits.numerics.flowintegrals import quadratic_integrals
    from ve_circuits.numerics.graphs import component_labels, components
    from ve_circuits.numerics.kernels import (
        FohMatrices,
        eigen_form,
        foh_step,
        modal_factors,
        periodic_modal,
        periodic_modal_start,
        phi12,
    )
    from ve_circuits.numerics.stats import median

_LAZY = {
    "ClassicalModes": "banded", "classical_modes": "banded", "expm_small": "expm_small",
    "block_triangular_solve": "blocksolve",
    "FohMatrices": "kernels", "eigen_form": "kernels", "foh_step": "kernels",
    "modal_factors": "kernels", "periodic_modal": "kernels",
    "periodic_modal_start": "kernels", "phi12": "kernels", "median": "stats",
    "quadratic_integrals": "flowintegrals", "component_labels": "graphs",
    "components": "graphs",
}

__all__ = ["ClassicalModes", "FohMatrices", "block_triangular_solve", "classical_modes",
           "component_labels", "components", "eigen_form", "expm_small", "foh_step",
           "median", "modal_factors", "periodic_modal", "periodic_modal_start", "phi12",
           "quadratic_integrals"]


__getattr__, __dir__ = lazy_names(__name__, _LAZY, globals())
