"""Numerics: the floor under the engines -- numbers in, numbers out, no netlist.

* :mod:`~ve_circuits.numerics.kernels` -- the exact first-order-hold kernels
  (``phi1``/``phi2``, one step's matrices, the periodic modal solution);
* :mod:`~ve_circuits.numerics.banded` -- modes of classically damped chains and
  banded networks without an ``O(n^3)`` eigen-decomposition;
* :mod:`~ve_circuits.numerics.expm_small` -- the exponential of a small matrix on numpy
  products (the friction engine's thousands of them).

:mod:`ve_circuits.timedomain`, :mod:`ve_circuits.analysis` and
:mod:`ve_circuits.wells` build on these; nothing here imports above
:mod:`ve_circuits.budget`.
"""

from ve_circuits.numerics.banded import ClassicalModes, classical_modes
from ve_circuits.numerics.expm_small import expm_small
from ve_circuits.numerics.kernels import (
    FohMatrices,
    eigen_form,
    foh_step,
    modal_factors,
    periodic_modal,
    periodic_modal_start,
    phi12,
)

__all__ = ["ClassicalModes", "FohMatrices", "classical_modes",
           "eigen_form", "expm_small", "foh_step", "modal_factors", "periodic_modal",
           "periodic_modal_start", "phi12"]
