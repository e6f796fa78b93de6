"""Plots of material functions: J(t), G(t) on log time; E', E'' and tan delta on log frequency.

Every ``plot_*`` function takes data (arrays in SI: s, rad/s, Pa or N/m) and
an optional matplotlib ``ax``, draws with the units in the labels and returns
the axes.  :func:`material_figure` and :func:`fit_figure` put panels in one
figure and can save it as PNG (no display needed).  No backend is chosen at
import.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ve_circuits.errors import AnalysisError
from ve_circuits.numerics.stats import median

__all__ = ["fit_figure", "material_figure", "plot_creep", "plot_loss_tangent", "plot_moduli",
           "plot_relaxation", "plot_shift_factors", "plot_sweeps"]

FloatArray = NDArray[np.float64]
_PREFIX = ((1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""))


def _scale(values: FloatArray, unit: str) -> tuple[float, str]:
    """A display factor and label: Pa -> MPa etc. by the values' size; N/m kept."""
    if unit != "Pa":
        return 1.0, unit
    finite = np.abs(values[np.isfinite(values) & (values != 0)])
    size = median(finite) if finite.size else 1.0
    for factor, prefix in _PREFIX:
        if size >= factor:
            return factor, f"{prefix}Pa"
    return 1.0, "Pa"


def _axes(ax):
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(6.4, 4.4))
    return ax


def _yscale(ax, values: FloatArray) -> None:
    """Log scale for positive curves; symmetric log when a curve changes sign (inertia
    makes E' negative above a resonance)."""
    finite = values[np.isfinite(values)]
    if finite.size and finite.min() > 0:
        ax.set_yscale("log")
    elif finite.size:
        big = float(np.abs(finite).max()) or 1.0
        ax.set_yscale("symlog", linthresh=big * 1e-3)
        ax.axhline(0, color="gray", lw=0.8)


def _finish(ax, xlabel: str, ylabel: str, title: str | None):
    ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_creep(t: FloatArray, J: FloatArray, *, unit: str = "Pa", ax=None, label: str = "J(t)",
               data: tuple[FloatArray, FloatArray] | None = None, title: str | None = None):
    """Creep compliance ``J(t)`` [1/unit] against log time [s]; ``data`` as markers."""
    ax = _axes(ax)
    inv = 1 / np.asarray(J)
    factor, shown = _scale(inv, unit)
    if data is not None:
        ax.plot(data[0], np.asarray(data[1]) * factor, "o", ms=4, mfc="none", color="black",
                label="data")
    ax.plot(t, np.asarray(J) * factor, color="tab:blue", lw=2, label=label)
    _yscale(ax, np.asarray(J))
    inverse = "m/N" if shown == "N/m" else f"1/{shown}"
    return _finish(ax, "time t [s]", f"creep compliance J [{inverse}]", title)


def plot_relaxation(t: FloatArray, G: FloatArray, *, unit: str = "Pa", ax=None,
                    label: str = "G(t)", data: tuple[FloatArray, FloatArray] | None = None,
                    title: str | None = None):
    """Relaxation modulus ``G(t)`` [unit] against log time [s]; ``data`` as markers."""
    ax = _axes(ax)
    factor, shown = _scale(np.asarray(G), unit)
    if data is not None:
        ax.plot(data[0], np.asarray(data[1]) / factor, "o", ms=4, mfc="none", color="black",
                label="data")
    ax.plot(t, np.asarray(G) / factor, color="tab:red", lw=2, label=label)
    _yscale(ax, np.asarray(G))
    return _finish(ax, "time t [s]", f"relaxation modulus G [{shown}]", title)


def plot_moduli(omega: FloatArray, storage: FloatArray, loss: FloatArray, *, unit: str = "Pa",
                ax=None, data: tuple[FloatArray, FloatArray, FloatArray] | None = None,
                title: str | None = None):
    """Storage ``E'`` and loss ``E''`` moduli [unit] against log angular frequency [rad/s]."""
    ax = _axes(ax)
    factor, shown = _scale(np.asarray(storage), unit)
    if data is not None:
        ax.plot(data[0], np.asarray(data[1]) / factor, "o", ms=4, mfc="none", color="tab:blue",
                label="E' data")
        ax.plot(data[0], np.asarray(data[2]) / factor, "s", ms=4, mfc="none",
                color="tab:orange", label="E'' data")
    ax.plot(omega, np.asarray(storage) / factor, color="tab:blue", lw=2, label="E' storage")
    ax.plot(omega, np.asarray(loss) / factor, color="tab:orange", lw=2, label="E'' loss")
    _yscale(ax, np.concatenate([np.asarray(storage), np.asarray(loss)]) / factor)
    return _finish(ax, "angular frequency omega [rad/s]", f"modulus [{shown}]", title)


def plot_loss_tangent(omega: FloatArray, tan_delta: FloatArray, *, ax=None,
                      data: tuple[FloatArray, FloatArray] | None = None,
                      title: str | None = None):
    """Loss tangent ``tan delta = E''/E'`` (no unit) against log angular frequency [rad/s]."""
    ax = _axes(ax)
    if data is not None:
        ax.plot(data[0], data[1], "o", ms=4, mfc="none", color="black", label="data")
    ax.plot(omega, tan_delta, color="tab:green", lw=2, label="tan delta")
    _yscale(ax, np.asarray(tan_delta))
    return _finish(ax, "angular frequency omega [rad/s]", "loss tangent tan delta [-]", title)


def _save(fig, path: str | Path | None):
    if path is not None:
        from ve_circuits.safeio import save_plot

        save_plot(fig, path, force=True, dpi=110)  # the one writer; an API call replaces
    return fig


def _span(mat) -> tuple[FloatArray, FloatArray]:
    """Time and frequency grids two decades around every time scale of the network:
    1/|r| and 1/|Re r| for the roots r of P and Q."""
    import sympy as sp

    from ve_circuits.analysis.statespace import s

    scales = []
    for poly in (mat.P, mat.Q):
        coeffs = [complex(c) for c in sp.Poly(poly, s).all_coeffs()]
        for r in np.roots(coeffs) if len(coeffs) > 1 else []:
            scales += [1 / abs(x) for x in (r, r.real) if abs(x) > 0]
    scales = scales or [1.0]
    lo, hi = np.log10(min(scales)) - 2, np.log10(max(scales)) + 2
    return np.logspace(lo, hi, 400), np.logspace(-hi, -lo, 400)


def material_figure(mat, *, path: str | Path | None = None, title: str | None = None):
    """Four panels of a numeric network: J(t), G(t), E' and E'', tan delta.  Returns the figure."""
    import matplotlib.pyplot as plt

    G, J, Estar = mat.numeric_functions()
    t, w = _span(mat)
    fig, axs = plt.subplots(2, 2, figsize=(10, 7.5))
    plot_creep(t, J(t), unit=mat.unit, ax=axs[0, 0], title="creep (unit force step)")
    try:
        spec = mat.relaxation_spectrum()
        impulses = spec.linear != 0 or spec.inertia != 0
    except AnalysisError:  # no spectrum: say nothing about impulses
        impulses = False
    plot_relaxation(t, G(t), unit=mat.unit, ax=axs[0, 1],
                    title="relaxation (unit displacement step)"
                    + ("\n+ impulses at t = 0 (dashpot/mass), not drawn" if impulses else ""))
    e = Estar(w)
    plot_moduli(w, e.real, e.imag, unit=mat.unit, ax=axs[1, 0], title="dynamic moduli")
    plot_loss_tangent(w, e.imag / e.real, ax=axs[1, 1], title="loss tangent")
    note = "" if mat.unit == "Pa" else " -- 'modulus' is force/displacement (N/m): give a " \
        "geometry for Pa"
    fig.suptitle((title or f"{mat.source}, port {mat.port[0]},{mat.port[1]}") + note,
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def fit_figure(fit, *, path: str | Path | None = None):
    """Data and fitted model: creep or relaxation and residuals, or DMA moduli and tan delta."""
    import matplotlib.pyplot as plt

    d = fit.data
    lo, hi = np.log10(d.x.min()), np.log10(d.x.max())
    x = np.logspace(lo - 0.3, hi + 0.3, 300)
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.4))
    title = f"{fit.model} fit to {Path(d.source).name} (rms {100 * fit.rms_log:.2g} %)"
    if d.kind == "dma":
        e1, e2 = fit.predict(x)
        plot_moduli(x, e1, e2, ax=axs[0], data=(d.x, d.y, d.y2), title=title)
        plot_loss_tangent(x, e2 / e1, ax=axs[1], data=(d.x, d.y2 / d.y), title="loss tangent")
    else:
        (y,) = fit.predict(x)
        plotter = plot_creep if d.kind == "creep" else plot_relaxation
        plotter(x, y, ax=axs[0], data=(d.x, d.y), label=fit.model, title=title)
        (yd,) = fit.predict(d.x)
        axs[1].plot(d.x, 100 * np.log(d.y / yd), "o-", ms=3, color="black")
        axs[1].axhline(0, color="gray", lw=1)
        _finish(axs[1], "time t [s]", "residual log(data/model) [%]", "residuals")
    fig.tight_layout()
    return _save(fig, path)


def plot_sweeps(sweeps, *, shifts=None, ax=None, title: str | None = None):
    """Sweeps at several temperatures (:class:`~ve_circuits.materials.tts.Sweep`), raw or, with
    ``shifts`` (:class:`~ve_circuits.materials.tts.ShiftFactors`), on the master curve's axis
    at the reference temperature; colour by temperature. Returns the axes."""
    import matplotlib as mpl

    from ve_circuits.materials.tts import master_axis

    ax = _axes(ax)
    temps = [sw.temperature for sw in sweeps]
    norm = mpl.colors.Normalize(min(temps), max(temps))
    cmap = mpl.colormaps["coolwarm"]
    factor, label = _scale(np.concatenate([sw.y for sw in sweeps]), "Pa")
    domain = shifts.domain if shifts is not None else "time"
    for sw in sweeps:
        x = sw.x
        if shifts is not None:
            k = int(np.argmin(np.abs(shifts.temperatures - sw.temperature)))
            x = master_axis(sw, float(shifts.log_at[k]), domain)
        ax.plot(x, sw.y / factor, ".", ms=3, color=cmap(norm(sw.temperature)))
    sm = mpl.cm.ScalarMappable(norm=norm, cmap=cmap)
    ax.figure.colorbar(sm, ax=ax, label="temperature [C]")
    ax.set_yscale("log")
    if shifts is None:
        xlabel = "time t [s]" if domain == "time" else "angular frequency [rad/s]"
    else:
        xlabel = (f"reduced time t/a_T [s] at {shifts.reference:.3g} C" if domain == "time"
                  else f"reduced frequency w a_T [rad/s] at {shifts.reference:.3g} C")
    return _finish(ax, xlabel, f"modulus [{label}]", title)


def plot_shift_factors(shifts, *, fits=(), ax=None, title: str | None = None):
    """``log10 a_T`` against temperature with its standard errors, and fitted shift functions
    (:class:`~ve_circuits.materials.tts.ShiftFit`) as lines. Returns the axes."""
    ax = _axes(ax)
    ax.errorbar(shifts.temperatures, shifts.log_at, yerr=2 * shifts.stderr, fmt="o", ms=4,
                color="black", capsize=2, label="shift factors (±2 s.e.)")
    grid = np.linspace(shifts.temperatures.min(), shifts.temperatures.max(), 200)
    for fit in fits:
        unit = {"C2": " C", "Ea": " J/mol"}
        text = ", ".join(f"{n} {v:.3g} ± {e:.2g}{unit.get(n, '')}" for n, v, e in
                         zip(fit.names, fit.values, fit.stderr, strict=True))
        ax.plot(grid, fit(grid), lw=1.5, label=f"{fit.kind}: {text}")
    ax.set_xlabel("temperature T [C]")
    ax.set_ylabel(f"log10 a_T (reference {shifts.reference:.3g} C)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def master_curve_figure(sweeps, shifts, fit=None, *, path: str | Path | None = None):
    """Three panels: the raw sweeps, the sweeps shifted to the reference temperature, and
    ``log10 a_T(T)`` with the fitted shift function.  Returns the figure (saved to ``path``
    when given)."""
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 3, figsize=(15, 4.4))
    what = "G(t)" if shifts.domain == "time" else "E'(w)"
    plot_sweeps(sweeps, ax=axs[0], title=f"measured {what}, {len(sweeps)} temperatures")
    if shifts.domain == "freq":
        axs[0].set_xlabel("angular frequency w [rad/s]")
    plot_sweeps(sweeps, shifts=shifts, ax=axs[1],
                title=f"master curve at {shifts.reference:.3g} C")
    plot_shift_factors(shifts, fits=[fit] if fit is not None else [], ax=axs[2],
                       title="shift factors" + (f" and {fit.kind} fit" if fit else ""))
    fig.tight_layout()
    return _save(fig, path)
