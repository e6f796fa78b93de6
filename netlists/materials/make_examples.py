"""Make the example material data files in this folder from known models.

Every file is the closed form of a known model (written out here, not taken
from ve_circuits) at log-spaced points, times a seeded multiplicative noise
exp(sigma * N(0, 1)); the true values are in each file's comments.

Run from the repository root:  python netlists/materials/make_examples.py [--force]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ve_circuits.materials.data import write_material_data

HERE = Path(__file__).resolve().parent


def main(force: bool) -> None:
    rng = np.random.default_rng(2026)

    # 1. DMA sweep of a standard linear solid (Zener form), a polymer-like bar:
    #    E0 = 10 MPa rubbery, E1 = 990 MPa arm, tau = eta1/E1 = 0.1 s; 0.01..100 Hz.
    e0, e1, tau = 10.0, 990.0, 0.1
    f = np.logspace(-2, 2, 33)
    u = 2 * np.pi * f * tau
    storage = (e0 + e1 * u**2 / (1 + u**2)) * np.exp(0.02 * rng.standard_normal(f.size))
    loss = (e1 * u / (1 + u**2)) * np.exp(0.02 * rng.standard_normal(f.size))
    write_material_data(HERE / "dma_sls.csv", "f [Hz], E' [MPa], E'' [MPa]", [f, storage, loss],
                        notes=("DMA sweep made by make_examples.py from a Zener standard linear"
                               " solid:", "E0 = 10 MPa, E1 = 990 MPa, eta1 = 99 MPa*s "
                               "(tau = 0.1 s); 2 % noise"), force=force)

    # 2. Creep of a spring and two Kelvin units (generalized Kelvin, 2 units), in minutes
    #    and 1/GPa: E0 = 2 GPa, E1 = 1 GPa (lambda1 = 10 min), E2 = 0.5 GPa (lambda2 = 1000 min).
    t = np.logspace(-1, 4, 41)
    creep = 1 / 2.0 + (1 - np.exp(-t / 10)) / 1.0 + (1 - np.exp(-t / 1000)) / 0.5
    creep *= np.exp(0.01 * rng.standard_normal(t.size))
    write_material_data(HERE / "creep_kelvin2.csv", "t [min], J [1/GPa]", [t, creep],
                        notes=("creep test made by make_examples.py from a spring and two "
                               "Kelvin units:", "E0 = 2 GPa; E1 = 1 GPa, lambda1 = 10 min; "
                               "E2 = 0.5 GPa, lambda2 = 1000 min; 1 % noise"), force=force)

    # 3. Relaxation over six decades, three Maxwell arms two decades apart, in s and MPa.
    t = np.logspace(-3, 3, 61)
    arms = ((1.0, 1e-2), (2.0, 1.0), (1.5, 1e2))
    relax = 0.5 + sum(e * np.exp(-t / ta) for e, ta in arms)
    relax *= np.exp(0.01 * rng.standard_normal(t.size))
    write_material_data(HERE / "relaxation_6decades.csv", "t [s], G [MPa]", [t, relax],
                        notes=("relaxation test made by make_examples.py from a generalized "
                               "Maxwell model:", "Einf = 0.5 MPa; arms (E, tau) = (1 MPa, "
                               "0.01 s), (2 MPa, 1 s), (1.5 MPa, 100 s); 1 % noise"),
                        force=force)


if __name__ == "__main__":
    main("--force" in sys.argv[1:])
